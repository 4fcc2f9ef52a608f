"""Runs that fail cleanly (issue 14), through the command line, both back ends: a stalled roll-up ends at the
load-step floor with exit 1, the converged steps and the field files saved, and a message naming the load
factor; a dynamic run whose initial static state fails exits 1 with a result.json that says so."""

from __future__ import annotations

import json
import math
import re

import pytest

from tests.cli_runner import run_cli
from tests.formulation.test_hostile_inputs import scene
from tests.toml_text import dumps

#: a bimorph strip (nu = 0, top +V, bottom -V: a pure moment, curvature 0.048 1/m per volt) driven to 1000 full
#: turns on 8 elements: the load steps shrink to the floor 1 / (10 2^12) near lam = 0.19 (measured: 37 converged
#: steps, 50 cut-backs, in both back ends; without the floor the increment shrank to 1e-17 and the secant
#: predictor divided by zero)
TURNS = 1000.0
VOLTAGE = 2 * math.pi * TURNS / (0.5 * 0.048)
ACTUATOR = {"material": "pzt", "thickness": 0.25e-3, "role": "actuator"}
ROLL_UP = {
    "title": "stalled roll-up", "plate": {"length": 0.5, "width": 1e-3},
    "materials": {"base": {"youngs_modulus": 1e9, "poisson_ratio": 0.0, "density": 1200.0},
                  "pzt": {"youngs_modulus": 2e9, "poisson_ratio": 0.0, "density": 1800.0, "e31": -10.0, "permittivity": 1e-8}},
    "laminate": {"base": {"material": "base", "thickness": 0.5e-3}},
    "patches": [{"name": "piezo", "x": [0.0, 0.5], "y": [0.0, 1e-3],
                 "top": {**ACTUATOR, "voltage": VOLTAGE}, "bottom": {**ACTUATOR, "voltage": -VOLTAGE}}],
    "mesh": {"nx": 8, "ny": 1}, "boundary": {"encastre": ["x=0"]},
    "outputs": {"points": [{"name": "tip", "at": [0.5, 0.5e-3]}]},
}
FIELDS = {"direct": {"plate.vtu"}, "fenicsx": {"plate.vtu"}}


def run_failing(data, backend, tmp_path):
    """``ancf-plate run`` of a scene that must fail: exit 1, one error line, no traceback; (done, line, result.json)."""
    path, out = tmp_path / "scene.toml", tmp_path / "out"
    path.write_text(dumps(data))
    done = run_cli(["run", path, "--backend", backend, "--out", out, "--quiet"], cpu_seconds=120)
    assert done.code == 1, done.stderr[-2000:]
    assert "Traceback" not in done.stderr
    (line,) = done.error_lines()
    return done, line, json.loads((out / "result.json").read_text())


@pytest.mark.parametrize("backend", ["direct", "fenicsx"])
def test_stalled_roll_up_ends_at_the_floor_with_its_converged_steps(backend, tmp_path):
    _, line, result = run_failing(ROLL_UP, backend, tmp_path)
    failed = float(re.search(r"failed at load factor (\d\.\d+)", line).group(1))
    last = float(re.search(r"last converged load factor (\d\.\d+)", line).group(1))
    floor = 1.0 / (10 * 2**12)
    assert "floor" in line and failed == pytest.approx(last + floor, abs=2e-6)
    solver, steps = result["solver"], result["steps"]
    assert not solver["converged"] and solver["message"] == line[len("error: "):]
    assert len(steps) == solver["load_steps"] > 10
    lams = [s["load_factor"] for s in steps]
    assert lams == sorted(lams) and lams[-1] == pytest.approx(last, abs=1e-6) and lams[-1] < 0.5
    assert min(b - a for a, b in zip(lams[:-1], lams[1:], strict=True)) >= floor * (1 - 1e-9)  # never below the floor
    assert FIELDS[backend] <= {p.name for p in (tmp_path / "out").iterdir()}  # the last converged state's fields are saved


DYNAMIC = {
    "title": "dynamic, failing initial state", "plate": {"length": 0.3, "width": 0.05},
    "materials": {"steel": {"youngs_modulus": 2e11, "poisson_ratio": 0.3, "density": 7800.0}},
    "laminate": {"base": {"material": "steel", "thickness": 1e-3}},
    "mesh": {"nx": 4, "ny": 1}, "boundary": {"encastre": ["x=0"]},
    # a tip load of ~40 EI / L^2 in one load step, 2 Newton iterations, no cut-back: the static solve must fail
    "loads": {"point": [{"at": [0.3, 0.0], "force": [0.0, 0.0, 2000.0], "history": "release"},
                        {"at": [0.3, 0.05], "force": [0.0, 0.0, 2000.0], "history": "release"}]},
    "histories": {"release": {"kind": "release"}},
    "analysis": {"kind": "dynamic", "initial": "static", "end_time": 1e-3, "time_step": 1e-4, "load_steps": 1,
                 "max_iterations": 2, "max_cutbacks": 0, "rho_inf": 0.8},
    "outputs": {"points": [{"name": "tip", "at": [0.3, 0.025]}]},
}


@pytest.mark.parametrize("backend", ["direct", "fenicsx"])
def test_dynamic_run_whose_initial_static_state_fails_writes_result_json(backend, tmp_path):
    done, line, result = run_failing(DYNAMIC, backend, tmp_path)
    out = tmp_path / "out"
    assert line.startswith("error: initial static state: static solve: Newton failed at load factor 1.000000")
    assert not result["solver"]["converged"] and result["solver"]["message"].startswith("initial static state:")
    assert result["history"] == [] and result["solver"]["time_steps"] == 0
    assert {p.name for p in out.iterdir()} == {"result.json"}  # no time step, no field file
    assert f"wrote result.json in {out}" in done.stdout  # the files this run wrote, no other


@pytest.mark.parametrize("backend", ["direct", "fenicsx"])
@pytest.mark.parametrize("key", ["force", "voltage"])
def test_absurd_but_finite_loads_end_with_a_clean_failure(key, backend, tmp_path):
    """1e30 N or 1e30 V (the largest magnitude a scene takes) on a 0.3 m strip: the arithmetic stays finite
    or Newton reports a non-finite value; the run ends with exit 1 and result.json, not a traceback."""
    path = ("loads", "point", 0, "force") if key == "force" else ("patches", 0, "top", "voltage")
    data = scene(at=[(path, [0.0, 0.0, 1e30] if key == "force" else 1e30)])
    _, line, result = run_failing(data, backend, tmp_path)
    assert line.startswith("error: static solve: Newton failed at load factor")
    assert not result["solver"]["converged"]
