"""Point loads on and off nodes, in both back ends, by work equivalence.

The nodal forces F of a point force f at X are work-equivalent: F . q = f . r(X) for every field r of
the element's span, q its nodal values (r, r_x, r_y).  The field here is a known cubic of that span
(P3 + {x^3 y, x y^3}), so r(X) is evaluated from its formula, independently of the shape functions;
a load on a node is carried by that node's r alone.  Non-square elements (l = 0.075, w = 0.1) tell x
from y; a graded gmsh mesh with unsnapped points has cells of several sizes.
"""

import numpy as np
import pytest

from formulation.physics.scene import parse_scene
from tests.backends import BACKENDS, PlateProblem
from tests.scene_data import piezo_plate
from verification.direct.model import build_model

#: (point, force): a node, a point on an element edge, points inside elements, the far corner, a plate edge
LOADS = [((0.15, 0.1), (1.0, -2.0, 3.0)), ((0.15, 0.04), (0.5, 0.25, -1.5)), ((0.2, 0.13), (-0.7, 1.1, 2.2)),
         ((0.3, 0.2), (0.0, 0.3, -4.0)), ((0.05, 0.0), (2.0, 0.0, 1.0)), ((0.0314, 0.1871), (0.4, -0.9, 0.6))]


def field(x, y):
    """A cubic of the Adini span per component: values, d/dx, d/dy, each (n, 3)."""
    f = [x**3 - 2 * x**2 * y + 3 * x * y**2 - y**3 + 2 * x * y - 3 * x + y + 0.25,
         2 * x**3 * y - x * y + 4 * y**2 - x,
         3 * x * y**3 + x**2 - 5 * y + 1.5]
    fx = [3 * x**2 - 4 * x * y + 3 * y**2 + 2 * y - 3, 6 * x**2 * y - y - 1, 3 * y**3 + 2 * x]
    fy = [-2 * x**2 + 6 * x * y - 3 * y**2 + 2 * x + 1, 2 * x**3 - x + 8 * y, 9 * x * y**2 - 5]
    return [np.stack(v, -1) for v in (f, fx, fy)]


def scene_with(loads, mesh=None):
    data = piezo_plate(patches=[], loads={"point": [{"at": list(at), "force": list(f)} for at, f in loads]})
    data["mesh"] = mesh or {"nx": 4, "ny": 2}
    return parse_scene(data)


def nodal_forces(scene, backend):
    """(node coordinates (N, 2), F per node (N, 9)) at full load."""
    if backend == "direct":
        model = build_model(scene)
        return model.mesh.nodes, model.f_ext.reshape(-1, 9)
    problem = PlateProblem(scene)
    nv = problem.layout.n_vertices
    F = sum(problem.gather(vec) for vec in problem.load_groups.values())
    return problem.V9.tabulate_dof_coordinates()[:nv, :2], F[: 9 * nv].reshape(nv, 9)


def work_error(scene, backend, loads):
    xy, F = nodal_forces(scene, backend)
    q = np.concatenate(field(xy[:, 0], xy[:, 1]), axis=1)  # (N, 9): r, r_x, r_y
    at = np.array([a for a, _ in loads])
    exact = np.sum(np.array([f for _, f in loads]) * field(at[:, 0], at[:, 1])[0])
    return abs(np.sum(F * q) - exact) / abs(exact)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("k", range(len(LOADS)))
def test_each_point_load_does_the_work_of_its_force(k, backend):
    """Measured: at most 2.1e-16 (direct) and 1.4e-15 (FEniCSx) relative: round-off."""
    assert work_error(scene_with([LOADS[k]]), backend, [LOADS[k]]) <= 2e-14


@pytest.mark.parametrize("backend", BACKENDS)
def test_loads_on_a_graded_gmsh_mesh_do_their_work(backend):
    """All the loads at once on a graded gmsh mesh (points not snapped to nodes): measured 3.3e-16 and 1.6e-16."""
    pytest.importorskip("gmsh")
    mesh = {"mesher": "gmsh", "size": 0.05, "grading": [0.4, 2.5], "snap_points": False}
    assert work_error(scene_with(LOADS, mesh), backend, LOADS) <= 2e-14


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_load_on_a_node_acts_on_that_node_alone(backend):
    at, force = LOADS[0]
    xy, F = nodal_forces(scene_with([LOADS[0]]), backend)
    node = np.flatnonzero(np.all(np.abs(xy - at) < 1e-12, axis=1))
    assert len(node) == 1
    assert np.abs(F[node[0], :3] - force).max() <= 1e-14  # measured: exact (direct), 8.9e-16 (FEniCSx)
    others = np.ones(F.shape, dtype=bool)
    others[node[0], :3] = False
    assert np.abs(F[others]).max() <= 1e-14  # measured: 0 and 1.1e-15
