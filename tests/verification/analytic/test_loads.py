"""Pressure (dead and follower), gravity, line loads and selective supports (issue 12), in both back ends.

- The two back ends agree to 1e-8 (every coordinate of every node) on scenes with each new load and support,
  at large deflection (|u| of order the plate size).
- Closed forms: square plates under uniform pressure, simply supported (Navier) and clamped (Timoshenko's
  superposition), on quarter models of 4, 8, 16 elements per side: second-order convergence and the Aitken
  limit; a cantilever under its own weight, q L^4 / (8 EI); a cantilever whose tip is moved by a prescribed
  displacement d, w(L/2) = 5 d / 16; an end line force equal to the point-force elastica; the quarter model
  equal to the full plate at large deflection.
- A follower pressure differs from the dead one at large deflection; its tangent (not symmetric) equals the
  central finite difference of the residual, in both back ends.
"""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from formulation.physics.scene import parse_scene
from tests.backends import BACKENDS, PlateProblem, point_uz, problem_difference, run, static_state
from tests.cli_runner import run_cli
from tests.toml_text import dumps
from verification.analytic import load_cases as lc
from verification.analytic.references import elastica_tip
from verification.checks import elastica_scene
from verification.crosscheck import node_index
from verification.direct.loads import follower_kernels
from verification.direct.model import System, build_model

fenicsx_only = pytest.mark.skipif(PlateProblem is None, reason="no dolfinx")


def strip(loads, boundary=None, nx=4, ny=2, steps=4, extra=None):
    """A 1 m x 0.4 m plate (E = 2 GPa, h = 1 cm, nu = 0.3): large deflection under these loads."""
    data = {"title": "issue 12 strip", "plate": {"length": 1.0, "width": 0.4},
            "materials": {"s": {"youngs_modulus": 2e9, "poisson_ratio": 0.3, "density": 7800.0}},
            "laminate": {"base": {"material": "s", "thickness": 0.01}}, "mesh": {"nx": nx, "ny": ny},
            "boundary": boundary or {"clamped": ["x=0"]}, "loads": loads,
            "analysis": {"load_steps": steps, "max_iterations": 40},
            "outputs": {"points": [{"name": "tip", "at": [1.0, 0.2]}]}}
    data.update(extra or {})
    return parse_scene(data)


AGREEMENT = {
    "dead-pressure": strip({"pressure": [{"value": 2000.0, "x": [0.5, 1.0]}]}),
    "follower-pressure": strip({"pressure": [{"value": 2000.0, "follower": True}]}),
    "gravity": strip({"gravity": [0.0, 2.0, -9.81]}),
    "line-loads": strip({"line": [{"edge": "x=L", "force": [0.0, 0.0, 50.0], "span": [0.2, 0.4]},
                                  {"edge": "y=0", "force": [10.0, 0.0, 20.0]}]}),
    "fix-prescribed": strip({}, {"clamped": ["x=0"], "fix": [
        {"edge": "x=L", "components": ["uz", "ux"], "displacement": [0.2, -0.05]},
        {"at": [0.5, 0.4], "components": ["uy"], "displacement": [0.01]}]}),
    "gmsh-graded": strip({"pressure": [{"value": 1500.0, "x": [0.3, 0.7], "follower": True}, {"value": 500.0, "y": [0.2, 0.4]}],
                          "line": [{"edge": "x=L", "force": [0.0, 0.0, 30.0], "span": [0.1, 0.3]}]},
                         {"clamped": ["x=0"], "fix": [{"at": [0.6, 0.1], "components": ["uy"], "displacement": [0.01]}]},
                         extra={"mesh": {"mesher": "gmsh", "size": 0.2, "grading": [0.5, 2.0]}}),
    "symmetry-follower": strip({"pressure": [{"value": 500.0, "follower": True}]},
                               {"fix": [{"edge": "x=0", "components": ["uz"]}], "symmetry": ["x=L", "y=W"]}),
}


@fenicsx_only
@pytest.mark.parametrize("case", sorted(AGREEMENT))
def test_backends_agree_on_each_new_load_and_support(case):
    """Every nodal coordinate q - q0 of the two back ends, relative to its largest: measured 2e-14 to 2.1e-13."""
    sc = AGREEMENT[case]
    xd, dd, _ = static_state(sc, "direct")
    xf, df, _ = static_state(sc, "fenicsx")
    d = dd[node_index(build_model(sc), xf)]
    assert np.abs(d).max() > 0.05  # large deflection (0.08 to 1.1 m)
    assert np.abs(d - df).max() <= 1e-8 * np.abs(d).max()


@fenicsx_only
def test_backends_agree_on_a_dynamic_scene_with_histories():
    """Gravity ramped in, a harmonic follower pressure and a line load stepped on: the tip history of the two
    back ends to 1e-8 of its largest value (measured 1.0e-12)."""
    sc = strip({"gravity": [0.0, 0.0, -9.81], "gravity_history": "ramp",
                "pressure": [{"value": 300.0, "follower": True, "history": "wave"}],
                "line": [{"edge": "x=L", "force": [0.0, 0.0, 20.0], "history": "on"}]},
               extra={"histories": {"ramp": {"kind": "ramp", "t_ramp": 0.02}, "wave": {"kind": "harmonic", "frequency": 20.0},
                                    "on": {"kind": "step", "t0": 0.01}},
                      "analysis": {"kind": "dynamic", "end_time": 0.04, "time_step": 0.002}})
    tips = {be: np.array([[p["displacement"] for p in h["points"]] for h in run(sc, be)["history"]]) for be in ("direct", "fenicsx")}
    assert np.abs(tips["direct"]).max() > 1e-3
    assert np.abs(tips["direct"] - tips["fenicsx"]).max() <= 1e-8 * np.abs(tips["direct"]).max()


# --------------------------------------------------------------------------- closed forms
#: (support) -> the measured relative errors of the quarter models at 4, 8, 16 elements per side (both back ends
#: to 1e-9): simply supported 1.648e-2, 4.123e-3, 1.031e-3; clamped 3.053e-2, 7.793e-3, 1.958e-3
FINEST_ERROR = {"simply": 1.031e-3, "clamped": 1.958e-3}
#: the Richardson limit (order 2) against the series: measured 1.1e-7 simply supported, 1.3e-5 clamped
LIMIT_TOLERANCE = {"simply": 1e-6, "clamped": 1e-4}


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("support", ["simply", "clamped"])
def test_square_plate_under_uniform_pressure_converges_to_the_series(support, backend):
    """w_max = alpha q a^4 / D (alpha = 0.00406235 Navier, 0.00126532 Timoshenko's superposition): the errors on
    4, 8, 16 elements per quarter side fall with order 2 (measured 2.00, 2.00; 1.97, 1.99), the finest within
    1.1x of its measured error, and the Richardson limit of order 2 at LIMIT_TOLERANCE of the series."""
    ref = lc.square_plate_reference(support)
    w = [point_uz(run(lc.square_plate(support, n, quarter=True), backend), "centre") for n in (4, 8, 16)]
    err = [abs(v - ref) / ref for v in w]
    orders = [np.log2(err[k] / err[k + 1]) for k in range(2)]
    assert all(1.9 <= p <= 2.1 for p in orders), orders
    assert err[-1] <= 1.1 * FINEST_ERROR[support]
    limit = w[-1] - (w[-2] - w[-1]) / 3.0
    assert limit == pytest.approx(ref, rel=LIMIT_TOLERANCE[support])


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("support", ["simply", "clamped"])
def test_quarter_model_equals_the_full_plate_at_large_deflection(support, backend):
    """The full plate on 8 x 8 elements and its quarter on 4 x 4 with symmetry planes, at q = 1e5 Pa (w / h = 1.6
    simply supported, 0.6 clamped: 0.71 and 0.86 of the linear deflection): the centre deflection to 1e-9
    (measured 1e-13)."""
    q = 1e5
    full = point_uz(run(lc.square_plate(support, 8, q=q, steps=4), backend), "centre")
    quarter = point_uz(run(lc.square_plate(support, 4, q=q, quarter=True, steps=4), backend), "centre")
    assert full > lc.H_PLATE / 2 and quarter == pytest.approx(full, rel=1e-9)
    assert full < 0.9 * lc.square_plate_reference(support, q)  # membrane stiffening: far from linear


@pytest.mark.parametrize("backend", BACKENDS)
def test_cantilever_under_its_own_weight(backend):
    """w_tip = -q L^4 / (8 EI), q = rho h b g (w / L = 1.4e-3): measured -1.13e-6 relative on 8 elements (the
    geometric nonlinearity, of order (w / L)^2; 1.2e-5 on 2 elements)."""
    w = point_uz(run(lc.weight_cantilever(8), backend), "tip")
    assert w == pytest.approx(lc.weight_cantilever_reference(), rel=1e-5)


@pytest.mark.parametrize("backend", BACKENDS)
def test_prescribed_tip_displacement_bends_the_cantilever_cubic(backend):
    """A strip clamped at x = 0 with u_z = d prescribed on x = L (a tip force's cubic, in the element span):
    w(L/2) = 5 d / 16, measured 1.8e-8 relative (d / L = 1e-3: the nonlinearity); u_z = d exactly on the edge."""
    d = 1e-3
    sc = strip({}, {"clamped": ["x=0"], "fix": [{"edge": "x=L", "components": ["uz"], "displacement": [d]}]}, ny=1, steps=1,
               extra={"materials": {"s": {"youngs_modulus": 2e9, "poisson_ratio": 0.0}},
                      "outputs": {"points": [{"name": "mid", "at": [0.5, 0.2]}, {"name": "tip", "at": [1.0, 0.2]}]}})
    res = run(sc, backend)
    assert point_uz(res, "mid") == pytest.approx(5 * d / 16, rel=2e-7)
    assert point_uz(res, "tip") == pytest.approx(d, rel=1e-12)


@pytest.mark.parametrize("backend", BACKENDS)
def test_end_line_force_equals_the_point_force_elastica(backend):
    """PL^2/EI = 5 on 16 elements: the line force P / b on x = L gives the tip of the corner point forces P / 2
    to 6e-6 (measured 6.0e-7: the line force's slope loads, +-f b^2 / 12 on r_y,z, bow the edge a little), and
    the elastica to 4e-3 (measured 5.3e-4)."""
    point = elastica_scene(5.0, 16)
    line = lc.line_elastica(point)
    wp, wl = (point_uz(run(sc, backend), "tip") for sc in (point, line))
    _, z, _ = elastica_tip(5.0)
    assert wl == pytest.approx(wp, rel=6e-6)
    assert wl / point.length == pytest.approx(z, rel=4e-3)


# --------------------------------------------------------------------------- follower pressure
@pytest.mark.parametrize("backend", BACKENDS)
def test_follower_differs_from_dead_at_large_deflection(backend):
    """The clamped strip under 2 kPa: a follower pressure turns with the tip (it also pulls it back, u_x), so
    its tip deflection differs from the dead load's by 17 % (measured); at 2 Pa (small deflection) by 1.1e-6."""
    tips = {}
    for q in (2.0, 2000.0):
        for follower in (False, True):
            tips[q, follower] = point_uz(run(strip({"pressure": [{"value": q, "follower": follower}]}), backend), "tip")
    assert abs(tips[2000.0, True] / tips[2000.0, False] - 1.0) > 0.1
    assert tips[2.0, True] == pytest.approx(tips[2.0, False], rel=1e-5)


def _fd_check(residual, tangent, u, du, eps):
    """(|K du - (R(u + eps du) - R(u - eps du)) / (2 eps)| / |K du|, |K - K^T| / |K|)."""
    K = tangent(u)
    fd = (residual(u + eps * du) - residual(u - eps * du)) / (2 * eps)
    Kdu = K @ du
    return np.abs(Kdu - fd).max() / np.abs(Kdu).max(), abs(K - K.T).max() / abs(K).max()


FOLLOWER = {"pressure": [{"value": 2000.0, "follower": True, "x": [0.25, 1.0]}], "point": [{"at": [1.0, 0.0], "force": [0, 0, 1.0]}]}
#: a soft plate (E = 100 Pa) for the FEniCSx difference of two residuals: their elastic parts cancel to round-off
SOFT = {"materials": {"s": {"youngs_modulus": 100.0, "poisson_ratio": 0.3}}}


def _deformed(n, seed=3):
    rng = np.random.default_rng(seed)
    return 0.05 * rng.standard_normal(n), rng.standard_normal(n)


def test_follower_tangent_is_the_derivative_of_the_residual_direct():
    """The follower part alone (verification.direct.loads.follower_kernels) at a random deformed state, assembled:
    K_f du against the central difference of R_f (eps = 1e-4; R_f is quadratic in q, so the difference is exact
    up to round-off: measured 2.8e-13); K_f is not symmetric (|K_f - K_f^T| / |K_f| measured 2)."""
    model = build_model(strip(FOLLOWER))
    system = System(model, reduced=True)
    pert, du = _deformed(system.size)
    u = system.initial() + pert

    def part(x, tangent):
        qe, _ = system.element_state(x)
        f, K = follower_kernels(model, qe, model.p_follow, tangent)
        n = system.assembler.index.shape[1]
        fe, Ke = np.zeros((len(f), n)), np.zeros((len(f), n, n))
        fe[:, :36] = f
        if tangent:
            Ke[:, :36, :36] = K
        return system.assembler.matrix(Ke) if tangent else system.assembler.vector(fe)

    err, asym = _fd_check(lambda x: part(x, False), lambda x: part(x, True), u, du, 1e-4)
    assert err <= 3e-12 and asym > 0.1


@fenicsx_only
def test_follower_tangent_is_the_derivative_of_the_residual_fenicsx():
    """FEniCSx back end (the UFL derivative of the residual form): the follower part as the difference of the
    scene and its dead twin (the dead pressure is constant: it leaves the tangent and the central difference) on
    a soft plate (SOFT), the same test: measured 3.3e-13, asymmetry 2."""
    fol = PlateProblem(strip(FOLLOWER, extra=SOFT))
    dead = PlateProblem(strip(dict(FOLLOWER, pressure=[dict(FOLLOWER["pressure"][0], follower=False)]), extra=SOFT))
    free = np.ones(fol.n_local, dtype=bool)
    free[fol.fixed_local] = False
    pert, du = _deformed(fol.n_local)
    pert[~free], du[~free] = 0.0, 0.0
    base = fol.initial().getArray() + pert

    residual, tangent = problem_difference(fol, dead)
    err, asym = _fd_check(residual, tangent, base, du, 1e-4)
    assert err <= 3e-12 and asym > 0.1


@fenicsx_only
def test_follower_newton_iterations_match_between_back_ends():
    """Both back ends solve the follower scene with its exact (unsymmetric) tangent and LU: the same Newton
    iterations per load step (measured [12, 13, 13, 11] with the modified Newton of
    formulation.algorithms.stepping.TangentReuse, [9, 11, 9, 8] with full Newton; MUMPS LDL^T on that tangent
    fails at lam = 0.41)."""
    sc = AGREEMENT["follower-pressure"]
    its = {be: [s["newton_iterations"] for s in run(sc, be)["steps"]] for be in ("direct", "fenicsx")}
    assert its["direct"] == its["fenicsx"] and max(its["direct"]) <= 14


def test_check_lists_every_load_and_support(tmp_path):
    """``ancf-plate check``: one line per support with the nodal coordinates it fixes by name, per pressure, line
    load and the gravity, with the scene's numbers."""
    data = dict(strip({"gravity": [0.0, 0.0, -9.81]}).raw, boundary={"clamped": ["x=0"], "symmetry": ["y=W"], "fix": [
        {"edge": "x=L", "components": ["uz"], "displacement": [0.05]}, {"at": [0.5, 0.0], "components": ["uy"]}]},
        loads={"gravity": [0.0, 0.0, -9.81], "pressure": [{"value": 500.0, "x": [0.5, 1.0], "follower": True}],
               "line": [{"edge": "y=0", "span": [0.25, 0.75], "force": [0.0, 0.0, 10.0]}]})
    path = tmp_path / "scene.toml"
    path.write_text(dumps(data))
    done = run_cli(["check", path])
    assert done.code == 0, done.stderr
    lines = done.stdout.splitlines()
    supports = [ln.strip() for ln in lines if ln.startswith("  support ")]
    assert supports == ["support clamped on edge x=0: fixes u_x, u_y, u_z, u_x,y, u_y,y, u_z,y, u_z,x at each node",
                        "support symmetry on edge y=W: fixes u_y, u_y,x, u_x,y, u_z,y at each node",
                        "support fix [uz] on edge x=L: fixes u_z, u_z,y at each node",
                        "support fix [uy] on node at [0.5, 0.0]: fixes u_y"]
    assert any("boundary.fix[0] ['uz']: prescribed [0.05] m" in ln for ln in lines)
    assert [ln.split()[:3] for ln in lines if "pressure" in ln and "Pa" in ln] == [["pressure", "500", "Pa"]]
    assert any("line load [0.0, 0.0, 10.0] N/m on edge y=0, span [0.25, 0.75]" in ln for ln in lines)
    assert any("gravity [0.0, 0.0, -9.81] m/s^2" in ln for ln in lines)


def _all_loads_scene():
    """Every new load and support at once on an 8 x 4 mesh (the two ranks both hold loaded and supported cells)."""
    return dict(strip({"gravity": [0.0, 0.0, -9.81]}).raw, mesh={"nx": 8, "ny": 4},
                boundary={"clamped": ["x=0"], "symmetry": ["y=W"], "fix": [
                    {"edge": "x=L", "components": ["uz"], "displacement": [0.1]}, {"at": [0.5, 0.0], "components": ["uy"]}]},
                loads={"gravity": [0.0, 0.0, -9.81], "pressure": [{"value": 500.0, "x": [0.5, 1.0], "follower": True},
                                                                   {"value": -300.0, "y": [0.0, 0.2]}],
                       "line": [{"edge": "y=0", "span": [0.25, 0.75], "force": [0.0, 5.0, 10.0]}]})


@fenicsx_only
def test_two_ranks_give_the_serial_answer_with_every_new_load(tmp_path):
    """``mpirun -n 2 ancf-plate run``: the output point and the Newton iterations of the serial run (to 1e-8;
    measured 1e-15)."""
    from tests.formulation.fenicsx.test_fenicsx_mpi import mpirun_command  # here: that module skips itself without dolfinx

    path = tmp_path / "scene.toml"
    path.write_text(dumps(_all_loads_scene()))
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1", OMP_NUM_THREADS="1")
    proc = subprocess.run(mpirun_command(2) + [sys.executable, "-m", "formulation.cli", "run", str(path), "--quiet", "--out",
                                               str(tmp_path / "out")], capture_output=True, text=True, env=env, timeout=900)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    par = json.loads((tmp_path / "out" / "result.json").read_text())
    ser = run(parse_scene(_all_loads_scene()), "fenicsx")
    assert min(par["mpi"]["cells_per_rank"]) > 0
    assert par["solver"]["newton_iterations"] == ser["solver"]["newton_iterations"]
    a, b = (np.array(r["steps"][-1]["points"][0]["displacement"]) for r in (ser, par))
    assert np.abs(a).max() > 0.05 and np.abs(b - a).max() <= 1e-8 * np.abs(a).max()
