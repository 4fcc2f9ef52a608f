"""Scenes of the distributed loads and selective supports (issue 12) with their closed-form references.

- ``square_plate``: a square plate a x a under uniform pressure q, simply supported (w = 0 on the edges,
  [[boundary.fix]] uz, which also fixes w along the edge; in-plane free but for two corner nodes) or
  clamped; small deflection (w / h ~ 1e-3: the membrane stiffening, of order (w / h)^2, stays below
  1e-6).  References: w = alpha q a^4 / D, alpha from verification.analytic.plates (Navier; Timoshenko's
  superposition).  ``quarter = True`` models [0, a/2]^2 with symmetry planes at x = a/2, y = a/2.
- ``weight_cantilever``: a nu = 0 strip clamped at x = 0 under its own weight, q = rho h b g per length:
  w_tip = q L^4 / (8 EI) (Euler-Bernoulli; w / L ~ 1e-4).
- ``pressure_strip``: a clamped plate under a dead or follower pressure at large deflection.
- ``line_elastica``: the elastica strip of verification.checks with its tip force as a line force
  P / b on the edge x = L instead of two point forces P / 2 at the corners.
"""

from __future__ import annotations

from formulation.physics.scene import parse_scene
from verification.analytic import plates

E_PLATE, NU_PLATE, H_PLATE, A_PLATE, RHO = 200e9, 0.3, 0.01, 1.0, 7800.0
#: the pressure (Pa) of the small-deflection square plates: w_max / h ~ 1e-3 simply supported
Q_SMALL = 45.0


def rigidity():
    return plates.plate_rigidity(E_PLATE, NU_PLATE, H_PLATE)


def reference_alpha(support):
    """alpha in w_max = alpha q a^4 / D of the square plate (Navier; Timoshenko's superposition)."""
    return plates.navier_uniform() if support == "simply" else plates.clamped_centre(load="uniform")


def _supports(support, quarter, a):
    """[boundary] of the square plate: simply supported or clamped on x = 0, y = 0 (and x = a, y = a unless a
    quarter, whose far edges are symmetry planes)."""
    edges = ["x=0", "y=0"] if quarter else ["x=0", "x=L", "y=0", "y=W"]
    if support == "clamped":
        out = {"clamped": edges}
    else:
        out = {"fix": [{"edge": e, "components": ["uz"]} for e in edges]}
        if not quarter:  # in-plane rigid-body modes: u_x, u_y at (0, 0), u_y at (a, 0)
            out["fix"] += [{"at": [0.0, 0.0], "components": ["ux", "uy"]}, {"at": [a, 0.0], "components": ["uy"]}]
    if quarter:
        out["symmetry"] = ["x=L", "y=W"]
    return out


def square_plate(support, n, q=Q_SMALL, quarter=False, follower=False, steps=1, curvature="exact"):
    """The a x a plate (or its quarter) on n x n elements (n per quarter side when ``quarter``) under q."""
    a = A_PLATE / 2 if quarter else A_PLATE
    return parse_scene({
        "title": f"{support} square plate, uniform pressure {q:g} Pa{' (quarter)' if quarter else ''}",
        "plate": {"length": a, "width": a},
        "materials": {"steel": {"youngs_modulus": E_PLATE, "poisson_ratio": NU_PLATE, "density": RHO}},
        "laminate": {"base": {"material": "steel", "thickness": H_PLATE}},
        "mesh": {"nx": n, "ny": n}, "boundary": _supports(support, quarter, a),
        "loads": {"pressure": [{"value": q, "follower": follower}]},
        "analysis": {"load_steps": steps, "curvature": curvature, "max_iterations": 40},
        "outputs": {"points": [{"name": "centre", "at": [a if quarter else a / 2] * 2}]},
    })


def square_plate_reference(support, q=Q_SMALL):
    """w_max = alpha q a^4 / D of the square plate."""
    return reference_alpha(support) * q * A_PLATE**4 / rigidity()


E_STRIP, H_STRIP, L_STRIP, B_STRIP, G = 200e9, 0.02, 1.0, 0.05, 9.81


def weight_cantilever(nx):
    """The nu = 0 strip clamped at x = 0 under its own weight (gravity -z)."""
    return parse_scene({
        "title": "cantilever under its own weight", "plate": {"length": L_STRIP, "width": B_STRIP},
        "materials": {"steel": {"youngs_modulus": E_STRIP, "poisson_ratio": 0.0, "density": RHO}},
        "laminate": {"base": {"material": "steel", "thickness": H_STRIP}},
        "mesh": {"nx": nx, "ny": 1}, "boundary": {"clamped": ["x=0"]},
        "loads": {"gravity": [0.0, 0.0, -G]}, "analysis": {"load_steps": 1},
        "outputs": {"points": [{"name": "tip", "at": [L_STRIP, B_STRIP / 2]}]},
    })


def weight_cantilever_reference():
    """w_tip = -q L^4 / (8 EI), q = rho h b g."""
    EI = E_STRIP * B_STRIP * H_STRIP**3 / 12.0
    return -plates.cantilever_uniform_tip(RHO * H_STRIP * B_STRIP * G, L_STRIP, EI)


def line_elastica(scene):
    """The elastica scene of verification.checks.elastica_scene with its corner point forces as one line force."""
    force = sum(ld.force[2] for ld in scene.point_loads)
    raw = dict(scene.raw, loads={"line": [{"edge": "x=L", "force": [0.0, 0.0, force / scene.width]}]},
               title=scene.title + " (line force)")
    return parse_scene(raw)


def pressure_strip(follower, q=2000.0):
    """A 1 m x 0.4 m plate (E = 2 GPa, h = 1 cm) clamped at x = 0 under a uniform dead or follower pressure of
    2 kPa on 4 x 2 elements: the tip deflects by about 0.8 m (the back ends' agreement at large deflection)."""
    return parse_scene({
        "title": f"strip under a {'follower' if follower else 'dead'} pressure", "plate": {"length": 1.0, "width": 0.4},
        "materials": {"s": {"youngs_modulus": 2e9, "poisson_ratio": 0.3}},
        "laminate": {"base": {"material": "s", "thickness": 0.01}}, "mesh": {"nx": 4, "ny": 2},
        "boundary": {"clamped": ["x=0"]}, "loads": {"pressure": [{"value": q, "follower": follower}]},
        "analysis": {"load_steps": 4, "max_iterations": 40},
        "outputs": {"points": [{"name": "tip", "at": [1.0, 0.2]}]},
    })
