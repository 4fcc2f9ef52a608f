"""Every support kind on every edge, in both back ends, against beam and plate theory (linear, small loads).

- Clamped (classical: r, its derivative along the edge, w's normal slope) and encastre (every coordinate) on
  each edge: a nu = 0 strip (one element across) clamped there and loaded across the opposite end is a
  cantilever, tip deflection P L^3 / (3 EI) (the cubic is in the element span); pulled along its span, a
  clamped strip stretches uniformly (the clamp leaves the normal stretch free).
- Pinned on each pair of opposite edges: a simply supported strip under a midspan line load,
  P L^3 / (48 EI) (pinned on one edge alone leaves a hinge mode).
- Square plates, all edges pinned (simply supported) or clamped, under a central point load: the
  series of verification.analytic.plates, with the mesh convergence on 8, 16, 32 elements per side
  (the limit by Aitken extrapolation, the observed order; reports/mutations.md has the tables).
- On the supported edges the fixed coordinates keep their reference values exactly (HELD, by the keys' meaning).
"""

import numpy as np
import pytest

from formulation.physics.scene import parse_scene
from tests.backends import BACKENDS, point_uz, run, static_state
from verification.analytic import plates

E, H = 70e9, 2e-3
L, W = 0.4, 0.04  # strip: length along the span, width across (one element)
EI = E * W * H**3 / 12.0  # nu = 0
P = 1e-3  # N: w/h ~ 6e-3 (cantilever), 4e-4 (simply supported)
EDGES = ("x=0", "x=L", "y=0", "y=W")


def scene(length, width, nx, ny, supports, loads, out, nu=0.0, h=H):
    return parse_scene(scene_data(length, width, nx, ny, supports, loads, out, nu, h))


def scene_data(length, width, nx, ny, supports, loads, out, nu=0.0, h=H):
    return ({
        "title": "support test", "plate": {"length": length, "width": width},
        "materials": {"m": {"youngs_modulus": E, "poisson_ratio": nu}},
        "laminate": {"base": {"material": "m", "thickness": h}},
        "mesh": {"nx": nx, "ny": ny}, "boundary": supports,
        "loads": {"point": [{"at": list(at), "force": [0.0, 0.0, f]} for at, f in loads]},
        "analysis": {"load_steps": 1},
        "outputs": {"points": [{"name": "probe", "at": list(out)}]},
    })


def strip_along(edge, stations, n=4):
    """A strip spanning from ``edge`` across the plate: scene pieces (length, width, nx, ny) and a map
    from (s along the span from the edge, t across) to plate coordinates."""
    if edge in ("x=0", "x=L"):
        origin = 0.0 if edge == "x=0" else L
        sign = 1.0 if edge == "x=0" else -1.0
        return (L, W, n, 1), [(origin + sign * s, t) for s, t in stations]
    origin = 0.0 if edge == "y=0" else L
    sign = 1.0 if edge == "y=0" else -1.0
    return (W, L, 1, n), [(t, origin + sign * s) for s, t in stations]


def on_edge(xy, edge, length, width):
    axis, value = {"x=0": (0, 0.0), "x=L": (0, length), "y=0": (1, 0.0), "y=W": (1, width)}[edge]
    return np.abs(xy[:, axis] - value) < 1e-12


#: the node coordinates (r, r_x, r_y: 3 kind + component) each support holds on an edge x = const ("x") and
#: y = const ("y"), written out here from the meaning of the keys: encastre all nine; clamped r, the derivative of
#: r along the edge and the z component of the normal slope; pinned r and its derivative along the edge
HELD = {"encastre": {"x": range(9), "y": range(9)}, "clamped": {"x": (0, 1, 2, 6, 7, 8, 5), "y": (0, 1, 2, 3, 4, 5, 8)},
        "pinned": {"x": (0, 1, 2, 6, 7, 8), "y": (0, 1, 2, 3, 4, 5)}}


def assert_supported(xy, dq, supports, length, width):
    """Fixed components exactly at their reference values on every supported edge; every other one moved
    somewhere on the supported edges (a clamp's normal stretch and shear, a pin's normal slope)."""
    fixed = np.zeros(dq.shape, dtype=bool)
    edges = np.zeros(len(xy), dtype=bool)
    for kind, names in supports.items():
        for edge in names:
            fixed[np.ix_(on_edge(xy, edge, length, width), HELD[kind][edge[0]])] = True
            edges |= on_edge(xy, edge, length, width)
    assert fixed.any() and np.all(dq[fixed] == 0.0)
    assert np.abs(dq[~fixed]).max() > 0.0
    return fixed, edges


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("kind", ["clamped", "encastre"])
@pytest.mark.parametrize("edge", EDGES)
def test_clamped_on_each_edge_is_a_cantilever(edge, kind, backend):
    """Tip deflection against P L^3 / (3 EI) (measured 1.32e-9 relative on every edge, both back ends, clamped
    and encastre)."""
    size, (a, b, tip) = strip_along(edge, [(L, 0.0), (L, W), (L, W / 2)])
    sc = scene(*size, {kind: [edge]}, [(a, -P / 2), (b, -P / 2)], tip)
    w = point_uz(run(sc, backend), "probe")
    assert w == pytest.approx(-plates.cantilever_tip(P, L, EI), rel=1e-8)
    xy, dq, _ = static_state(sc, backend)
    assert_supported(xy, dq, {kind: [edge]}, sc.length, sc.width)


def stretched_tip(force, E_h, length):
    """u of the end of a nu = 0 strip under a dead end force per width f, the other end held only in place: the
    stretch lam = 1 + u' is uniform, with Green-Lagrange strain e = (lam^2 - 1) / 2 and E h e lam = f."""
    lam = 1.0
    for _ in range(50):  # Newton on E h (lam^3 - lam) / 2 - f = 0
        lam -= (E_h * (lam**3 - lam) / 2.0 - force) / (E_h * (3.0 * lam**2 - 1.0) / 2.0)
    return (lam - 1.0) * length


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("edge", EDGES)
def test_a_clamp_leaves_the_normal_stretch_free(edge, backend):
    """A nu = 0 strip clamped on ``edge`` and pulled along its span by a line force on the opposite edge stretches
    uniformly: the end moves by the exact (lam - 1) L (measured 1.9e-12 direct, 4.9e-12 FEniCSx, relative; an
    encastre, which holds the stretch at the clamp, is 2.9e-2 short on 4 elements)."""
    size, (tip,) = strip_along(edge, [(L, W / 2)])
    opposite = {"x=0": "x=L", "x=L": "x=0", "y=0": "y=W", "y=W": "y=0"}[edge]
    f = 2e4  # N/m: strain 1.4e-4
    along = np.zeros(3)
    along[0 if edge.startswith("x") else 1] = f if edge.endswith("0") else -f
    data = dict(scene_data(*size, {"clamped": [edge]}, [], tip), loads={"line": [{"edge": opposite, "force": list(along)}]})
    u = next(p["displacement"] for p in run(parse_scene(data), backend)["steps"][-1]["points"])
    assert np.linalg.norm(u) == pytest.approx(stretched_tip(f, E * H, L), rel=5e-11)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("pair", [("x=0", "x=L"), ("y=0", "y=W")])
def test_pinned_on_opposite_edges_is_a_simply_supported_beam(pair, backend):
    """Midspan deflection against P L^3 / (48 EI) (measured 3.5e-7 on both pairs and back ends:
    the membrane force of the fixed ends);
    the end rotations are free (the normal slope moves) while r stays fixed."""
    size, (a, b, mid) = strip_along(pair[0], [(L / 2, 0.0), (L / 2, W), (L / 2, W / 2)])
    sc = scene(*size, {"pinned": list(pair)}, [(a, -P / 2), (b, -P / 2)], mid)
    w = point_uz(run(sc, backend), "probe")
    assert w == pytest.approx(-plates.simply_supported_midspan(P, L, EI), rel=4e-6)
    xy, dq, _ = static_state(sc, backend)
    assert_supported(xy, dq, {"pinned": list(pair)}, sc.length, sc.width)
    normal_slope_z = 5 if pair[0] == "x=0" else 8  # r_x z on x = const edges, r_y z on y = const edges
    ends = on_edge(xy, pair[0], sc.length, sc.width) | on_edge(xy, pair[1], sc.length, sc.width)
    assert np.all(np.abs(dq[ends, normal_slope_z]) > 1e-3 * abs(w) / L)


A_SQ, H_SQ, NU_SQ, P_SQ = 0.2, 1e-3, 0.3, 0.01  # w ~ 4e-4 h: linear
#: kind -> (series coefficient, measured relative error of the Aitken limit from 8, 16, 32 per side,
#: measured error on 32 x 32); the same in both back ends (to 1e-8)
SQUARE = {"pinned": (plates.navier_centre, -1.0e-4, 1.73e-3), "clamped": (plates.clamped_centre, -3.7e-4, 3.21e-3)}


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("kind", sorted(SQUARE))
def test_square_plate_under_a_central_load_converges_to_the_series(kind, backend):
    """w D / (P a^2) on 8, 16, 32 elements per side: the error falls at every refinement with an order
    near 2 (measured 1.72 pinned, 1.63 clamped), its Aitken limit matches the series to 10x the measured
    difference, and the 32 x 32 value is within 1.25x its measured error."""
    reference, limit_err, err32 = SQUARE[kind]
    D = plates.plate_rigidity(E, NU_SQ, H_SQ)
    edges = {kind: list(EDGES)}
    scenes = [scene(A_SQ, A_SQ, n, n, edges, [((A_SQ / 2, A_SQ / 2), -P_SQ)], (A_SQ / 2, A_SQ / 2), nu=NU_SQ, h=H_SQ)
              for n in (8, 16, 32)]
    coeffs = [-point_uz(run(sc, backend), "probe") * D / (P_SQ * A_SQ**2) for sc in scenes]
    c = reference()
    errors = np.array(coeffs) / c - 1.0
    assert np.all(errors > 0) and np.all(np.diff(errors) < 0)  # the non-conforming element is too flexible
    limit, order = plates.aitken(coeffs)
    assert 1.4 < order < 2.1
    assert abs(limit / c - 1.0) <= 10 * abs(limit_err)
    assert errors[-1] <= 1.25 * err32
    xy, dq, _ = static_state(scenes[0], backend)
    assert_supported(xy, dq, edges, A_SQ, A_SQ)
