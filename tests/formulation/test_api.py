"""The Python API (formulation.api): key paths, what a change rebuilds, reuse, agreement with the command line.

References: the command line's result.json of a fresh process for each point of a sweep (it builds everything
anew, so a value the API's reuse left stale shows as a difference), the counters of what each solve built, and
the scene parser's own errors.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys

import numpy as np
import pytest

from formulation import SceneError, Simulation, read_scene
from formulation.api import change_level, parse_key, set_key
from tests.backends import BACKENDS
from tests.cli_runner import REPO
from tests.toml_text import dumps

#: a clamped strip with an actuator patch (top, inner half) and a sensor patch (bottom, outer half)
STRIP = {
    "title": "api strip", "plate": {"length": 0.2, "width": 0.02},
    "materials": {"al": {"youngs_modulus": 70e9, "poisson_ratio": 0.3, "density": 2700.0},
                  "pzt": {"youngs_modulus": 60e9, "poisson_ratio": 0.3, "density": 7600.0, "e31": -12.0, "permittivity": 1.5e-8}},
    "laminate": {"base": {"material": "al", "thickness": 1e-3}},
    "patches": [{"name": "act", "x": [0.0, 0.1], "y": [0.0, 0.02],
                 "top": {"material": "pzt", "thickness": 2e-4, "role": "actuator", "voltage": 100.0}},
                {"name": "sens", "x": [0.1, 0.2], "y": [0.0, 0.02],
                 "bottom": {"material": "pzt", "thickness": 2e-4, "role": "sensor", "electrode": "patch"}}],
    "mesh": {"nx": 8, "ny": 1}, "boundary": {"clamped": ["x=0"]},
    "loads": {"point": [{"at": [0.2, 0.01], "force": [0.0, 0.0, -0.5]}]},
    "analysis": {"load_steps": 3},
    "outputs": {"points": [{"name": "tip", "at": [0.2, 0.01]}]},
}
ENV_KEYS = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "PYTHONPATH": str(REPO)}


# --------------------------------------------------------------------------- key paths (no solve)
def test_key_paths_name_tables_by_name_or_index():
    assert parse_key("loads.point[0].force") == ["loads", "point", 0, "force"]
    data = set_key(STRIP, "patches.act.top.voltage", 50.0)
    assert data["patches"][0]["top"]["voltage"] == 50.0 and STRIP["patches"][0]["top"]["voltage"] == 100.0
    assert set_key(STRIP, "patches[1].bottom.thickness", 3e-4)["patches"][1]["bottom"]["thickness"] == 3e-4
    assert set_key(STRIP, "analysis.tolerance", np.float64(1e-14))["analysis"]["tolerance"] == 1e-14
    assert set_key(STRIP, "loads.point[0].force", np.array([0, 0, -1.0]))["loads"]["point"][0]["force"] == [0, 0, -1.0]


@pytest.mark.parametrize("path, words", [
    ("patches.nope.top.voltage", "patches.nope: no item named 'nope'"),
    ("loads.point[3].force", "loads.point[3]: there are 1 item(s)"),
    ("plate[0]", "plate[0]: plate is a table"),
    ("a..b", "not a key path"),
    ("title.x", "title: a value, not a table"),
])
def test_bad_key_paths_name_the_path(path, words):
    with pytest.raises(SceneError, match=re.escape(words)):
        set_key(STRIP, path, 1.0)


def test_a_bad_value_is_refused_by_the_scene_parser_and_leaves_the_simulation_unchanged():
    sim = Simulation(STRIP, backend="direct", progress=False)
    with pytest.raises(SceneError, match="poisson_ratio"):
        sim.set("materials.al.poisson_ratio", 0.7)
    assert sim.scene.materials["al"].poisson_ratio == 0.3 and sim.get("materials.al.poisson_ratio") == 0.3


@pytest.mark.parametrize("path, value, level", [
    ("patches.act.top.voltage", 20.0, "data"), ("loads.point[0].force", [0, 0, 1.0], "data"),
    ("materials.pzt.e31", -5.0, "data"), ("analysis.load_steps", 4, "data"), ("analysis.kind", "modal", "data"),
    ("patches.sens.bottom.thickness", 1e-4, "data"), ("boundary.clamped", ["x=L"], "problem"),
    ("patches.sens.bottom.electrode", "element", "problem"), ("analysis.curvature", "linear", "problem"),
    ("mesh.nx", 10, "mesh"), ("patches.act.x", [0.0, 0.05], "mesh"), ("plate.length", 0.25, "mesh"),
    ("title", "api strip", "none"),
])
def test_what_a_change_rebuilds(path, value, level):
    old = read_scene(STRIP)
    assert change_level(old, read_scene(set_key(STRIP, path, value))) == level


# --------------------------------------------------------------------------- reuse and agreement
def _cli_result(tmp_path, data, backend, name):
    scene = tmp_path / f"{name}.toml"
    scene.write_text(dumps(data))
    out = tmp_path / name
    cmd = [sys.executable, "-m", "formulation.cli", "run", str(scene), "--quiet", "--backend", backend, "--out", str(out)]
    proc = subprocess.run(cmd, cwd=REPO, env={**os.environ, **ENV_KEYS}, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    return json.loads((out / "result.json").read_text())


def _same(a, b):
    """Largest difference between two result dicts' step displacements and sensor voltages."""
    da = np.array([p["displacement"] for s in a["steps"] for p in s["points"]])
    db = np.array([p["displacement"] for s in b["steps"] for p in s["points"]])
    va = np.concatenate([v["voltages"] for v in a["sensor_voltages"].values()])
    vb = np.concatenate([v["voltages"] for v in b["sensor_voltages"].values()])
    assert da.shape == db.shape and va.shape == vb.shape
    return max(np.abs(da - db).max() / np.abs(db).max(), np.abs(va - vb).max() / max(np.abs(vb).max(), 1e-300))


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_sweep_reuses_everything_and_equals_the_command_line(tmp_path, backend):
    sim = Simulation(STRIP, backend=backend, progress=False)
    first = sim.solve()
    assert first.timing["meshes_built"] == 1
    if backend == "fenicsx":
        assert {"residual", "tangent"} <= set(first.timing["compiled_forms"])
    for k, (voltage, force) in enumerate([(-80.0, -0.5), (150.0, 0.3)]):
        sim.set({"patches.act.top.voltage": voltage, "loads.point[0].force": [0.0, 0.0, force]})
        assert sim.rebuilt == ([] if backend == "fenicsx" else ["model"])
        uh = sim.solve()
        assert uh.timing["compiled_forms"] == [] and uh.timing["meshes_built"] == 0
        data = set_key(set_key(STRIP, "patches.act.top.voltage", voltage), "loads.point[0].force", [0.0, 0.0, force])
        ref = _cli_result(tmp_path, data, backend, f"point{k}")
        assert _same(uh.result, ref) < 1e-10  # measured 0 (the same steps, the same numbers)
        assert ref["scene"]["sha256"] == uh.result["scene"]["sha256"]
        assert uh.sensor_voltages["sens"][0] == pytest.approx(ref["sensor_voltages"]["sens/bottom/0"]["voltages"][0], rel=1e-10)
        np.testing.assert_allclose(uh.displacement_at(0.2, 0.01), uh.points["tip"], rtol=1e-12, atol=1e-15)


def test_a_mesh_change_rebuilds_and_says_so():
    """A rebuilt simulation equals one built afresh from the changed scene (nothing of the coarse one left)."""
    sim = Simulation(STRIP, backend="fenicsx", progress=False)
    sim.solve()
    sim.set({"mesh.nx": 16, "patches.act.x": [0.0, 0.075]})
    assert sim.rebuilt[0] == "mesh" and "spaces, unknowns and forms" in sim.rebuilt[1]
    fine = sim.solve()
    assert fine.timing["meshes_built"] == 1 and fine.result["mesh"]["elements"] == 16
    fresh = Simulation(set_key(set_key(STRIP, "mesh.nx", 16), "patches.act.x", [0.0, 0.075]), progress=False).solve()
    assert _same(fine.result, fresh.result) < 1e-12  # measured 0


def test_a_failed_solve_raises_with_the_converged_part():
    from formulation import SolveFailed

    sim = Simulation(STRIP, backend="direct", progress=False)
    sim.set({"analysis.max_iterations": 1, "analysis.max_cutbacks": 0, "loads.point[0].force": [0, 0, -500.0]})
    with pytest.raises(SolveFailed) as info:
        sim.solve()
    assert not info.value.solution.converged and "load factor" in str(info.value)
    assert not sim.solve(raise_on_failure=False).converged


# --------------------------------------------------------------------------- the extension point
PLATE = {
    "title": "pressure plate", "plate": {"length": 0.4, "width": 0.2},
    "materials": {"al": {"youngs_modulus": 70e9, "poisson_ratio": 0.3}},
    "laminate": {"base": {"material": "al", "thickness": 2e-3}},
    "mesh": {"nx": 6, "ny": 3}, "boundary": {"clamped": ["x=0"]},
    "analysis": {"load_steps": 3},
    "outputs": {"points": [{"name": "tip", "at": [0.4, 0.1]}, {"name": "side", "at": [0.2, 0.0]}]},
}


@pytest.mark.skipif(BACKENDS[1].marks and BACKENDS[1].marks[0].args[0], reason="no dolfinx")
def test_an_extra_energy_of_a_pressure_equals_the_scenes_pressure_load():
    """Pi_extra = -int p w dA is the dead pressure's potential: the same deflections as [[loads.pressure]] (its own
    code path, formulation/fenicsx/loads.py), at large deflection (w/L ~ 0.2)."""
    p = 4000.0
    ref = Simulation({**PLATE, "loads": {"pressure": [{"value": p}]}}, progress=False).solve()
    # the scene needs a load: a point force of 0 N at the tip
    data = {**PLATE, "loads": {"point": [{"at": [0.4, 0.1], "force": [0.0, 0.0, 0.0]}]}}
    uh = Simulation(data, progress=False, extra_energy=lambda ctx: -ctx.constant("p", p) * ctx.u[2] * ctx.dA).solve()
    assert ref.points["tip"][2] > 0.05
    for name in ("tip", "side"):
        np.testing.assert_allclose(uh.points[name], ref.points[name], rtol=1e-9, atol=1e-12)  # measured 2e-15


@pytest.mark.skipif(BACKENDS[1].marks and BACKENDS[1].marks[0].args[0], reason="no dolfinx")
def test_the_extra_energys_tangent_is_the_derivative_of_its_residual():
    """K of a Winkler-plus-cubic foundation 1/2 k w^2 + 1/4 c w^4 against central differences of R."""
    data = {**PLATE, "loads": {"point": [{"at": [0.4, 0.1], "force": [0.0, 0.0, 50.0]}]}}
    sim = Simulation(data, progress=False,
                     extra_energy=lambda ctx: (0.5 * 1e6 * ctx.u[2] ** 2 + 0.25 * 1e9 * ctx.u[2] ** 4) * ctx.dA)
    uh = sim.solve()
    problem = sim._session.problem
    u = uh._outcome.state.u
    K = problem.tangent(u, 1.0)
    rng = np.random.default_rng(1)
    for _ in range(3):
        d = u.duplicate()
        d.setArray(rng.standard_normal(d.getLocalSize()) * 1e-6)
        d.array[problem.fixed_local] = 0.0
        plus, minus = u.copy(), u.copy()
        plus.axpy(1.0, d)
        minus.axpy(-1.0, d)
        fd = problem.residual(plus, 1.0, problem.new_residual_vector()) - problem.residual(minus, 1.0, problem.new_residual_vector())
        Kd = K.createVecLeft()
        K.mult(d, Kd)
        fd.scale(0.5)
        Kd.array[problem.fixed_local] = 0.0
        assert (fd - Kd).norm() <= 1e-6 * Kd.norm()  # measured 1e-9 (central differences, h = 1e-6)
    with pytest.raises(SceneError, match="extra_energy: the direct back end"):
        Simulation(data, backend="direct", extra_energy=lambda ctx: 0 * ctx.dA)


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_change_the_mesh_refuses_leaves_the_simulation_as_it_was(backend):
    """A patch edge off the 8-element grid is refused by the mesher (after the scene parser accepted it): the
    simulation keeps its mesh, problem and scene, and solves as before."""
    sim = Simulation(STRIP, backend=backend, progress=False)
    before = sim.solve().points["tip"]
    with pytest.raises(SceneError, match=r"patches\[0\]\.x"):
        sim.set("patches.act.x", [0.0, 0.033])
    assert sim.scene.patches[0].x == (0.0, 0.1)
    again = sim.solve()
    assert again.timing["meshes_built"] == 0
    np.testing.assert_array_equal(again.points["tip"], before)


def test_the_version_is_the_projects_everywhere(capsys, tmp_path):
    import tomllib

    import formulation
    from formulation.cli import main

    declared = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["version"]
    assert formulation.__version__ == declared
    with pytest.raises(SystemExit) as exit_info:
        main(["--version"])
    assert exit_info.value.code == 0 and capsys.readouterr().out.strip() == f"ancf-plate {declared}"
    uh = Simulation(STRIP, backend="direct", progress=False).solve()
    assert uh.result["version"] == declared and uh.result["scene"]["tables"] == STRIP
    import hashlib

    text = json.dumps(STRIP, sort_keys=True, separators=(",", ":"))
    assert uh.result["scene"]["sha256"] == hashlib.sha256(text.encode()).hexdigest()


@pytest.mark.parametrize("backend", BACKENDS)
def test_dynamic_and_modal_solutions_read_their_states(backend):
    """displacement_at(t=...) of a dynamic run equals the history's output point at that time (two code paths: the
    record's unknowns interpolated now, the result's entry at the end of the run); after a set of the analysis kind
    the same simulation gives its modes, and after a set of the electrodes it rebuilds nothing."""
    data = {**STRIP, "histories": {"drive": {"kind": "harmonic", "frequency": 40.0, "amplitude": 1.0}},
            "analysis": {"kind": "dynamic", "end_time": 0.004, "time_step": 5e-4}}
    data = set_key(data, "patches.act.top.history", "drive")
    sim = Simulation(data, backend=backend, progress=False)
    uh = sim.solve()
    h = uh.history
    assert len(h["t"]) == 9 and h["t"][-1] == pytest.approx(0.004)
    for k in (3, -1):
        np.testing.assert_allclose(uh.displacement_at(0.2, 0.01, t=h["t"][k]), [h[f"tip_u{c}"][k] for c in "xyz"], rtol=1e-12, atol=1e-16)
    np.testing.assert_allclose(uh.displacement_at(0.2, 0.01, step=3), uh.displacement_at(0.2, 0.01, t=h["t"][3]), rtol=0, atol=0)
    with pytest.raises(ValueError, match="not a recorded time"):
        uh.displacement_at(0.2, 0.01, t=1.234e-4)
    sim.set({"analysis.kind": "modal", "analysis.modes": 2, "analysis.end_time": None, "analysis.time_step": None,
             "patches.act.top.history": None, "histories": None})  # None: the key removed (modal has no histories)
    open_modes = sim.solve().modes
    sim.set("analysis.electrodes", "short")
    short = sim.solve()
    assert short.timing["compiled_forms"] == [] and short.timing["meshes_built"] == 0
    assert [m.index for m in short.modes] == [1, 2] and all(m.shape is not None for m in short.modes)
    # open electrodes stiffen the strip (the piezo coupling): each open frequency above the short one
    assert all(o.frequency > s.frequency for o, s in zip(open_modes, short.modes, strict=True))


@pytest.mark.skipif(BACKENDS[1].marks and BACKENDS[1].marks[0].args[0], reason="no dolfinx")
def test_an_extra_constant_set_by_name_survives_a_rebuild():
    """k set to 0 and then a mesh change: the rebuilt problem keeps k = 0, so the plate deflects as one without the
    foundation (the same simulation with no extra energy at all, built afresh)."""
    data = {**PLATE, "loads": {"point": [{"at": [0.4, 0.1], "force": [0.0, 0.0, 0.5]}]}}
    sim = Simulation(data, progress=False, extra_energy=lambda ctx: 0.5 * ctx.constant("k", 1e9) * ctx.u[2] ** 2 * ctx.dA)
    with pytest.raises(SceneError, match=r"extra\.c: no such constant .*\['k'\]"):
        sim.set({"extra.c": 1.0, "mesh.nx": 8})
    assert sim.scene.mesh.nx == 6  # refused before anything changed
    sim.set({"extra.k": 0.0, "mesh.nx": 8})
    sim.set("mesh.ny", 4)
    free = Simulation(set_key(set_key(data, "mesh.nx", 8), "mesh.ny", 4), progress=False).solve()
    np.testing.assert_allclose(sim.solve().points["tip"], free.points["tip"], rtol=1e-10)  # measured 1e-15
