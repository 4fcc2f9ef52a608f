"""Both back ends behind one call, for the tests that hold each of them to an independent reference (serial)."""

import pytest

from verification.direct.model import build_model
from verification.direct.post import sensor_voltages
from verification.direct.run import run_direct
from verification.direct.static import solve_static as direct_static

try:
    from formulation.fenicsx.problem import PlateProblem
    from formulation.fenicsx.run import run_fenicsx
    from formulation.fenicsx.static import solve_static as fenicsx_static
except ImportError:  # no dolfinx: the FEniCSx cases are skipped
    PlateProblem = run_fenicsx = fenicsx_static = None

#: pytest parameters: the direct back end, and the FEniCSx one where dolfinx is importable
BACKENDS = ("direct", pytest.param("fenicsx", marks=pytest.mark.skipif(PlateProblem is None, reason="no dolfinx")))


def run(scene, backend):
    """The result dict of a solve (static or dynamic) that must succeed."""
    result, ok = (run_direct if backend == "direct" else run_fenicsx)(scene, progress=False)
    assert ok, result["solver"]["message"]
    return result


def static_state(scene, backend):
    """(node coordinates (N, 2), q - q0 per node (N, 9: r, r_x, r_y), sensor voltages by layer) of a static solve."""
    if backend == "direct":
        model = build_model(scene)
        res = direct_static(scene, model, progress=False)
        q, phi = res.system.split(res.u)
        return model.mesh.nodes, (q - model.q0).reshape(-1, 9), sensor_voltages(model, phi)
    problem = PlateProblem(scene)
    res = fenicsx_static(problem, scene.analysis, (), progress=False)
    nv = problem.layout.n_vertices
    dq = (problem.gather(res.u) - problem.gather(problem.u0))[: 9 * nv].reshape(nv, 9)
    return problem.V9.tabulate_dof_coordinates()[:nv, :2], dq, problem.sensor_voltages(res.u)


def point_uz(result, name, step=-1):
    """u_z of the named output point at a load step."""
    return next(p["displacement"][2] for p in result["steps"][step]["points"] if p["name"] == name)


def problem_difference(plus, minus):
    """(residual(x), tangent(x)) of the FEniCSx problem ``plus`` less its twin ``minus`` at the unknowns x (a NumPy
    array, serial): the part one has and the other lacks (their elastic parts cancel to round-off on a soft plate)."""
    import scipy.sparse as sp

    def vec(p, x):
        v = p.initial()
        v.setArray(x)
        return v

    def residual(x):
        return sum(s * p.residual(vec(p, x), 1.0, p.new_residual_vector()).getArray() for s, p in ((1, plus), (-1, minus)))

    def tangent(x):
        out = []
        for p in (plus, minus):
            ai, aj, av = p.tangent(vec(p, x), 1.0).getValuesCSR()
            out.append(sp.csr_matrix((av, aj, ai), shape=(p.n_local, p.n_local)))
        return out[0] - out[1]

    return residual, tangent
