"""The weak-form extension point: a simply supported square plate on a Winkler foundation against Navier's series.

    .venv/bin/python demos/demo_winkler.py
"""

import math

from formulation.api import SceneError, Simulation
from verification.analytic.plates import aitken, navier_winkler, plate_rigidity

# ## The problem
# A steel plate a x a (a = 1 m, h = 10 mm) rests on a Winkler foundation: a bed of independent springs, k (N/m^3)
# per unit area, pushing back on the deflection w.  A uniform pressure q loads it; all four edges are simply
# supported (w = 0, the normal slope free).  Small load: w / h <= 1e-3, so the plate stays linear (the membrane
# stiffening of large deflection is of order (w / h)^2 ~ 1e-6) and Kirchhoff's equation holds:
#     D lap^2 w + k w = q,   D = E h^3 / (12 (1 - nu^2)).
E, NU, H, A, Q = 200e9, 0.3, 0.01, 1.0, 45.0
D = plate_rigidity(E, NU, H)
K_FOUNDATION = 4.0 * math.pi**4 * D / A**4  # as stiff as the plate in its first mode: the foundation halves w


def scene(n):
    """The plate on n x n elements: [[boundary.fix]] u_z on each edge (w = 0 and its slope along the edge), the
    in-plane rigid-body motion held at two corners (u_x, u_y at (0, 0), u_y at (a, 0)); nothing else is held."""
    edges = [{"edge": e, "components": ["uz"]} for e in ("x=0", "x=L", "y=0", "y=W")]
    corners = [{"at": [0.0, 0.0], "components": ["ux", "uy"]}, {"at": [A, 0.0], "components": ["uy"]}]
    return {"title": "simply supported plate on a Winkler foundation", "plate": {"length": A, "width": A},
            "materials": {"steel": {"youngs_modulus": E, "poisson_ratio": NU}},
            "laminate": {"base": {"material": "steel", "thickness": H}}, "mesh": {"nx": n, "ny": n},
            "boundary": {"fix": edges + corners}, "loads": {"pressure": [{"value": Q}]},
            "analysis": {"load_steps": 1, "curvature": "exact"},
            "outputs": {"points": [{"name": "centre", "at": [A / 2, A / 2]}]}}


# ## The extra energy
# The product's total potential Pi(u) gains
#     Pi_k(u) = int 1/2 k w^2 dA,   w = u_z = r_z (the reference surface is z = 0),
# and UFL differentiates it: R_k(v) = int k w v_z dA, K_k(du, v) = int k du_z v_z dA.  ctx.constant makes k a named
# dolfinx Constant: sim.set("extra.k", value) changes it in the compiled forms, compiling nothing.
def winkler(ctx):
    k = ctx.constant("k", K_FOUNDATION)
    return 0.5 * k * ctx.u[2] ** 2 * ctx.dA


# ## The reference: Navier's double series with the foundation
# Each sin(m pi x / a) sin(n pi y / b) meets w = 0 and M_n = 0 (w_nn = 0) on the edges, lap^2 of it is
# pi^4 ((m/a)^2 + (n/b)^2)^2 times it, and the pressure's coefficients are q_mn = 16 q / (pi^2 m n) (m, n odd),
# so term by term
#     w_mn = q_mn / (D pi^4 ((m/a)^2 + (n/b)^2)^2 + k)      (verification.analytic.plates.navier_winkler).
def reference(k):
    return navier_winkler(A, A, D, k, Q, A / 2, A / 2)


def main(meshes=(8, 16, 32)):
    sim = Simulation(scene(meshes[0]), extra_energy=winkler, progress=False)
    w_ref = reference(K_FOUNDATION)
    errors = {}
    for n in meshes:
        sim.set({"mesh.nx": n, "mesh.ny": n})  # a new mesh: built, the forms taken from the JIT cache
        w = sim.solve().points["centre"][2]
        errors[n] = w / w_ref - 1.0
        print(f"{n:3d} x {n:<3d} elements: centre w = {w:.8e} m, Navier {w_ref:.8e} m, error {errors[n]:+.3e}")
    # second order: the error falls 4x per halving of h (the element's cubic w, as without the foundation)
    orders = [math.log2(errors[a] / errors[b]) for a, b in zip(meshes, meshes[1:], strict=False)]
    limit, _ = aitken([w_ref * (1 + errors[n]) for n in meshes]) if len(meshes) >= 3 else (float("nan"), None)
    print(f"observed orders {[round(p, 2) for p in orders]}; Richardson limit {limit:.8e} m ({limit / w_ref - 1:+.1e})")

    # k is a Constant: vary it on the finest mesh without compiling (k = 0: the plate alone, Navier's alpha q a^4 / D).
    # (A value set so is kept when a later set rebuilds the mesh or the forms.)
    by_k = {}
    for k in (0.0, K_FOUNDATION, 4 * K_FOUNDATION):
        sim.set("extra.k", k)
        uh = sim.solve()
        by_k[k] = (uh.points["centre"][2], reference(k))
        assert uh.timing["compiled_forms"] == [] and uh.timing["meshes_built"] == 0
        print(f"k = {k:.4e} N/m^3: centre w = {by_k[k][0]:.8e} m, Navier {by_k[k][1]:.8e} m ({by_k[k][0] / by_k[k][1] - 1:+.2e})")

    # The direct back end has no UFL forms: it refuses an extra energy before building anything (one line).
    try:
        Simulation(scene(4), backend="direct", extra_energy=winkler)
        refused = None
    except SceneError as exc:
        refused = str(exc)
    print(f"direct back end: SceneError: {refused}")
    return {"errors": errors, "orders": orders, "limit": limit, "reference": w_ref, "by_k": by_k, "refused": refused}


if __name__ == "__main__":
    main()
