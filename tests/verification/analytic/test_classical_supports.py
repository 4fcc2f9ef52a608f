"""The classical supports against references written for them, in both back ends.

- Clamped square plate at large deflection (nu = 0.3, a / h = 5000, Q = q a^4 / (E h^4) = 300; a quarter with
  symmetry planes): the centre deflection converges at second order to the von Karman finite-difference limit
  (verification.analytic.von_karman.CENTRE_Q300); an encastre, which also holds the normal stretch and the in-plane
  shear of the edge, converges at first order.
- Simply supported (immovable) square plate at the same load: pinned on 4 x 4 within 2x of the [[boundary.fix]]
  ux, uy, uz error, and the edge straight between its nodes (w = 0 there, not only at the nodes).
- Sliding clamps ([[boundary.fix]] uz and rotation on every edge, in-plane free but for four nodes): the clamped
  square under uniaxial compression buckles at k = 10.07 (Timoshenko & Gere 1961, sec. 9.9), under equal biaxial
  compression at 5.30 (both by verification.analytic.von_karman.buckling_coefficient: 10.0746, 5.3037).
- A rotation fixed at a node holds both slopes of w: a strip fixed so at its end's two nodes is a cantilever.
"""

import math

import numpy as np
import pytest

from formulation.physics.scene import parse_scene
from tests.backends import BACKENDS, point_uz, run
from verification.analytic import plates
from verification.analytic import von_karman as vk

E, NU, A = 200e9, 0.3, 1.0
SLENDER, Q = 5000.0, 300.0  # a / h (the plate model differs from von Karman's by 4e-7 here, 4e-5 at 500)
H = A / SLENDER


def square_quarter(n, boundary, load=Q, steps=3):
    """The quarter [0, a/2]^2 of the square plate under Q, n x n elements, ``boundary`` on x = 0 and y = 0."""
    return parse_scene({
        "title": "square plate quarter, von Karman load", "plate": {"length": A / 2, "width": A / 2},
        "materials": {"steel": {"youngs_modulus": E, "poisson_ratio": NU}},
        "laminate": {"base": {"material": "steel", "thickness": H}},
        "mesh": {"nx": n, "ny": n}, "boundary": {**boundary, "symmetry": ["x=L", "y=W"]},
        "loads": {"pressure": [{"value": load * E * H**4 / A**4}]}, "analysis": {"load_steps": steps},
        "outputs": {"points": [{"name": "centre", "at": [A / 2, A / 2]}, {"name": "edge", "at": [0.0, A / (8 * n)]}]},
    })


def centre_errors(kind, backend, meshes=(4, 8, 16)):
    """w / h at the centre relative to the von Karman limit, on n x n elements per quarter."""
    support = "clamped" if kind in ("clamped", "encastre") else "simply"
    return np.array([point_uz(run(square_quarter(n, {kind: ["x=0", "y=0"]}), backend), "centre") / H
                     / vk.CENTRE_Q300[support] - 1.0 for n in meshes])


@pytest.mark.parametrize("backend", BACKENDS)
def test_clamped_plate_at_large_deflection_converges_at_second_order(backend):
    """Errors +3.695e-3, +1.163e-3, +3.03e-4 on 4, 8, 16 elements per half side (orders 1.67, 1.94; +7.9e-5 on 32,
    order 1.94), both back ends to 1e-9; each within 1.1x, the last order above 1.8."""
    err = centre_errors("clamped", backend)
    assert np.all(err > 0) and np.all(err <= 1.1 * np.array([3.695e-3, 1.163e-3, 3.03e-4]))
    assert math.log2(err[1] / err[2]) > 1.8


@pytest.mark.parametrize("backend", BACKENDS)
def test_encastre_at_large_deflection_converges_at_first_order(backend):
    """The paper's clamp also fixes the edge's normal stretch: errors -7.67e-3, -3.22e-3, -1.71e-3 (orders 1.25,
    0.91; -9.1e-4 on 32), 5.6x the clamp's on 16 x 16."""
    err = centre_errors("encastre", backend)
    assert np.all(err < 0)
    assert math.log2(err[1] / err[2]) < 1.2
    assert abs(err[2]) > 4.0 * 3.03e-4


@pytest.mark.parametrize("backend", BACKENDS)
def test_pinned_plate_is_within_twice_the_fix_error(backend):
    """4 x 4, Q = 300, immovable: pinned +5.32e-4 from the von Karman limit, the same as [[boundary.fix]] ux, uy, uz
    to 1e-12 (a pin holding r only at the nodes: +2.77e-3, 5.2x, the edge bowing by 2.6e-3 h between the nodes);
    the edge's midpoint between two nodes stays at w = 0 (measured 0.0)."""
    fix = {"fix": [{"edge": e, "components": ["ux", "uy", "uz"]} for e in ("x=0", "y=0")]}
    runs = {name: run(square_quarter(4, b), backend) for name, b in (("pinned", {"pinned": ["x=0", "y=0"]}), ("fix", fix))}
    err = {name: point_uz(r, "centre") / H / vk.CENTRE_Q300["simply"] - 1.0 for name, r in runs.items()}
    assert 0.0 < err["fix"] < 6e-4
    assert abs(err["pinned"]) <= 2.0 * err["fix"]
    assert abs(point_uz(runs["pinned"], "edge")) <= 1e-12 * H


def sliding_clamps(n, biaxial=False, a=0.5, h=2e-3, E_al=70e9):
    """The square plate compressed by N0 = pi^2 D / a^2 per length on x = 0, L (and y = 0, W when biaxial): w and its
    normal slope fixed on every edge ([[boundary.fix]] uz, rotation), u_x at the midpoints of y = 0, W and u_y at
    those of x = 0, L (no reaction: the membrane state is uniform)."""
    D = plates.plate_rigidity(E_al, NU, h)
    N0, mid = math.pi**2 * D / a**2, a / 2
    fixes = [{"edge": e, "components": ["uz", "rotation"]} for e in ("x=0", "x=L", "y=0", "y=W")]
    fixes += [{"at": [mid, y], "components": ["ux"]} for y in (0.0, a)] + [{"at": [x, mid], "components": ["uy"]} for x in (0.0, a)]
    line = [{"edge": "x=0", "force": [N0, 0.0, 0.0]}, {"edge": "x=L", "force": [-N0, 0.0, 0.0]}]
    if biaxial:
        line += [{"edge": "y=0", "force": [0.0, N0, 0.0]}, {"edge": "y=W", "force": [0.0, -N0, 0.0]}]
    return parse_scene({
        "title": "sliding clamps", "plate": {"length": a, "width": a},
        "materials": {"al": {"youngs_modulus": E_al, "poisson_ratio": NU, "density": 2700.0}},
        "laminate": {"base": {"material": "al", "thickness": h}}, "mesh": {"nx": n, "ny": n},
        "boundary": {"fix": fixes}, "loads": {"line": line}, "analysis": {"kind": "buckling", "modes": 1, "curvature": "linear"},
    })


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("biaxial, k, tol", [(False, 10.0746, 0.015), (True, 5.3037, 0.015)], ids=["uniaxial", "biaxial"])
def test_sliding_clamps_buckle_at_the_classical_coefficient(backend, biaxial, k, tol):
    """16 x 16: k = 9.98984 uniaxial (-0.84 % from 10.0746; -3.0 % on 8 x 8, order 1.85), 5.26107 biaxial (-0.80 %),
    both back ends to 1e-9; within 1.5 %."""
    got = run(sliding_clamps(16, biaxial), backend)["modes"][0]["load_factor"]
    assert abs(got / k - 1.0) < tol


@pytest.mark.parametrize("backend", BACKENDS)
def test_rotation_fixed_at_the_end_nodes_makes_a_cantilever(backend):
    """A nu = 0 strip, one element across, with ux, uy, uz and the rotation fixed at its end's two nodes (not the
    derivative along the edge): the tip deflection P L^3 / (3 EI) (measured 1.3e-9, as a clamp)."""
    L, W, h, E_s, P = 0.4, 0.04, 2e-3, 70e9, 1e-3
    fixes = [{"at": [0.0, y], "components": ["ux", "uy", "uz", "rotation"]} for y in (0.0, W)]
    sc = parse_scene({
        "title": "strip fixed at two nodes", "plate": {"length": L, "width": W},
        "materials": {"m": {"youngs_modulus": E_s, "poisson_ratio": 0.0}}, "laminate": {"base": {"material": "m", "thickness": h}},
        "mesh": {"nx": 4, "ny": 1}, "boundary": {"fix": fixes},
        "loads": {"point": [{"at": [L, y], "force": [0.0, 0.0, -P / 2]} for y in (0.0, W)]}, "analysis": {"load_steps": 1},
        "outputs": {"points": [{"name": "tip", "at": [L, W / 2]}]},
    })
    EI = E_s * W * h**3 / 12.0
    assert point_uz(run(sc, backend), "tip") == pytest.approx(-plates.cantilever_tip(P, L, EI), rel=1e-8)
