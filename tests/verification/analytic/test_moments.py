"""Dead moments ([[loads.line]] and [[loads.point]] ``moment``) in both back ends.

- A strip rolled into a closed ring by an end moment M = 2 pi EI / L (large rotation through theta = pi and
  2 pi): its tip returns to the clamp to the discretisation error.
- A node moment against the force couple it stands for, and both against beam theory (sign included):
  a cantilever with the moment at mid-span, w_tip = 3 M L^2 / (8 EI).
- The moments' tangent against the central difference of their residual (direct: the kernel; FEniCSx: the
  problem with the moments minus its twin without them).
"""

import math

import numpy as np
import pytest

from formulation.physics.scene import parse_scene
from tests.backends import BACKENDS, PlateProblem, point_uz, problem_difference, run
from verification.direct.model import System, build_model

fenicsx_only = pytest.mark.skipif(PlateProblem is None, reason="no dolfinx")

L, W, E = 0.5, 0.05, 200e9


def strip(nx, h, loads, steps=1, ny=1, outputs=(("tip", (L, W / 2)),), E_s=E):
    """A nu = 0 strip L x W, clamped at x = 0, nx x ny elements."""
    return parse_scene({
        "title": "strip with moments", "plate": {"length": L, "width": W},
        "materials": {"s": {"youngs_modulus": E_s, "poisson_ratio": 0.0}}, "laminate": {"base": {"material": "s", "thickness": h}},
        "mesh": {"nx": nx, "ny": ny}, "boundary": {"clamped": ["x=0"]}, "loads": loads,
        "analysis": {"load_steps": steps, "max_iterations": 40},
        "outputs": {"points": [{"name": n, "at": list(at)} for n, at in outputs]},
    })


@pytest.mark.parametrize("backend", BACKENDS)
def test_an_end_moment_rolls_a_strip_into_a_closed_ring(backend):
    """my = -2 pi EI / (L W) per width on x = L (h = L / 2000), 16 load steps: the tip's distance from the clamp
    1.03e-3 L on 16 elements, 6.4e-6 L on 32 (both back ends to 1e-12; a model term of about 65 (h / L)^2, 1.6e-5 L
    here, appears on finer meshes: the extensible plate's stretch under the moment's work); within 10x on 32 and
    falling more than 20-fold from 16."""
    h = L / 2000
    m = -2 * math.pi * E * W * h**3 / 12 / L / W
    gaps = []
    for nx in (16, 32):
        d = run(strip(nx, h, {"line": [{"edge": "x=L", "moment": [0.0, m]}]}, steps=16), backend)["steps"][-1]["points"][0]["displacement"]
        gaps.append(math.hypot(L + d[0], d[2]) / L)
    assert gaps[1] < 6.4e-5 and gaps[0] > 20 * gaps[1]


def cantilever_with_a_mid_moment(M, delta=None, nx=4):
    """The strip with a moment my = M at mid-span: on the node pair at x = L / 2 (delta None), or as two force couples
    F = M / (2 delta) at x = L / 2 -+ delta (+F and -F along z)."""
    if delta is None:
        loads = {"point": [{"at": [L / 2, y], "moment": [0.0, M / 2]} for y in (0.0, W)]}
    else:
        F = M / 2 / (2 * delta)
        loads = {"point": [{"at": [L / 2 + s * delta, y], "force": [0.0, 0.0, -s * F]} for s in (-1, 1) for y in (0.0, W)]}
    return strip(nx, 2e-3, loads)


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_node_moment_is_the_force_couple_it_stands_for(backend):
    """M = 1e-3 N m (linear): w_tip = -3 M L^2 / (8 EI) (my > 0 bends the plate down; measured 2.0e-10 relative for
    the moment, both back ends), the couple with delta = L / 1000 the same to its O(delta^2) (measured 4.5e-7)."""
    M, EI = 1e-3, E * W * (2e-3) ** 3 / 12
    expect = -3.0 * M * L**2 / (8.0 * EI)
    w_moment = point_uz(run(cantilever_with_a_mid_moment(M), backend), "tip")
    w_couple = point_uz(run(cantilever_with_a_mid_moment(M, delta=L / 1000), backend), "tip")
    assert w_moment == pytest.approx(expect, rel=2e-9)
    assert w_couple == pytest.approx(w_moment, rel=4e-6)


MOMENTS = {"line": [{"edge": "x=L", "moment": [0.3, -1.0]}], "point": [{"at": [0.25, W], "moment": [0.5, 0.2]},
                                                                       {"at": [0.5, 0.0], "force": [0.0, 0.0, 1.0]}]}


def _fd_error(residual, tangent, u, du, eps):
    K = tangent(u)
    fd = (residual(u + eps * du) - residual(u - eps * du)) / (2 * eps)
    return np.abs(K @ du - fd).max() / np.abs(K @ du).max()


def test_moment_tangent_is_the_derivative_of_the_residual_direct():
    """The moments' part alone (verification.direct.moments) at a random state of a 2 x 2 strip: K du against the
    central difference (eps = 1e-6; measured 4.7e-11)."""
    model = build_model(strip(2, 2e-3, MOMENTS, ny=2))
    system = System(model, reduced=True)
    rng = np.random.default_rng(5)
    u, du = system.initial() + 0.1 * rng.standard_normal(system.size), rng.standard_normal(system.size)
    E_count = model.mesh.num_elements

    def part(x, tangent):
        _, f, K = model.moments.kernels(system.element_state(x)[0], 1.0, E_count)
        return system.assembler.matrix(K) if tangent else system.assembler.vector(f)

    assert _fd_error(lambda x: part(x, False), lambda x: part(x, True), u, du, 1e-6) < 5e-10


@fenicsx_only
def test_moment_tangent_is_the_derivative_of_the_residual_fenicsx():
    """FEniCSx (UFL's derivatives of theta at the vertices): the problem with the moments minus its twin without them
    on a soft plate (E = 100 Pa, so the elastic parts cancel to round-off), the same test (measured 2.3e-10)."""
    soft = {"E_s": 100.0}
    with_m = PlateProblem(strip(2, 2e-3, MOMENTS, ny=2, **soft))
    without = PlateProblem(strip(2, 2e-3, {"point": [MOMENTS["point"][1]]}, ny=2, **soft))
    rng = np.random.default_rng(5)
    free = np.ones(with_m.n_local, dtype=bool)
    free[with_m.fixed_local] = False
    u = with_m.initial().getArray() + 0.1 * rng.standard_normal(with_m.n_local) * free
    du = rng.standard_normal(with_m.n_local) * free

    residual, tangent = problem_difference(with_m, without)
    assert _fd_error(residual, tangent, u, du, 1e-6) < 2e-9
