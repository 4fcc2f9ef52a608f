"""What a user reads besides the numbers: plausibility warnings (each on its case, none on the paper scenes),
``check`` on a dynamic scene (time stepping, histories with their units, slenderness), steps.csv of a static
run (the same numbers as result.json), and a failed run's summary from result.json's own counters."""

from __future__ import annotations

import copy
import csv
import json
import re

import pytest

from formulation.physics.plausibility import plausibility_warnings
from formulation.physics.scene import parse_scene
from tests.cli_runner import REPO, run_cli
from tests.formulation.test_api import STRIP
from tests.formulation.test_failed_runs import ROLL_UP
from tests.toml_text import dumps

PAPER = sorted((REPO / "verification/paper/scenes").glob("case*.toml"))
BASE = STRIP  # 0.2 m x 0.02 m, al base 1 mm, pzt actuator and sensor patches
#: (key path, value, the key the warning names): one step past each bound
CASES = [
    (("laminate", "base", "thickness"), 0.021, "laminate.base.thickness"),  # 0.021 / 0.2 > 1/10
    (("patches", 0, "top", "thickness"), 0.02, "patches[0] (act)"),  # base + layer = 0.021 m
    (("materials", "al", "youngs_modulus"), 0.99e6, "materials.al.youngs_modulus"),
    (("materials", "al", "youngs_modulus"), 1.01e13, "materials.al.youngs_modulus"),
    (("materials", "al", "density"), 9.9, "materials.al.density"),
    (("materials", "al", "density"), 1.01e5, "materials.al.density"),
    (("materials", "pzt", "e31"), -50.5, "materials.pzt.e31"),
    (("materials", "pzt", "permittivity"), 0.99e-12, "materials.pzt.permittivity"),
    (("materials", "pzt", "permittivity"), 1.01e-6, "materials.pzt.permittivity"),
]


def _with(path, value):
    data = copy.deepcopy(BASE)
    node = data
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return data


def test_the_base_scene_is_plausible():
    assert plausibility_warnings(parse_scene(copy.deepcopy(BASE))) == []
    assert plausibility_warnings(parse_scene(_with(("laminate", "base", "thickness"), 0.0195))) == []  # 0.0197 m stacks


@pytest.mark.parametrize("path,value,key", CASES)
def test_each_warning_names_its_key(path, value, key):
    (line,) = plausibility_warnings(parse_scene(_with(path, value)))
    assert line.startswith(f"{key}: ")


@pytest.mark.parametrize("scene", PAPER, ids=[p.stem for p in PAPER])
def test_no_warning_on_the_paper_scenes(scene):
    done = run_cli(["check", scene], cpu_seconds=60)
    assert done.code == 0 and "warning" not in done.stderr, done.stderr
    assert re.search(r"slenderness: span / thickness = (200|300|250|500)\b", done.stdout), done.stdout


def test_run_and_check_print_the_warnings_on_stderr(tmp_path):
    path = tmp_path / "soft.toml"
    path.write_text(dumps(_with(("materials", "al", "youngs_modulus"), 70.0)))
    for args in (["check", path], ["run", path, "--backend", "direct", "--quiet"]):
        done = run_cli(args, cpu_seconds=60)
        assert done.code == 0, done.stderr
        assert done.error_lines() == ["warning: materials.al.youngs_modulus: 70 Pa is below 1e+06 Pa, outside the "
                                      "engineering materials the model is meant for"]


def test_check_shows_the_time_stepping_and_every_history(tmp_path):
    data = _with(("patches", 0, "top", "history"), "drive")
    data["histories"] = {"drive": {"kind": "harmonic", "frequency": 5.0, "phase": 0.5}, "on": {"kind": "step", "t0": 0.01}}
    data["loads"]["point"][0]["history"] = "on"
    data["analysis"] = {"kind": "dynamic", "end_time": 0.25, "time_step": 1e-3, "rho_inf": 0.8, "output_interval": 0.01}
    path = tmp_path / "dyn.toml"
    path.write_text(dumps(data))
    out = run_cli(["check", path], cpu_seconds=60).stdout
    assert "time integration: generalized-alpha, rho_inf = 0.8; time step 0.001 s, end time 0.25 s = 250 steps; " \
           "recorded every 0.01 s" in out
    assert "history drive: harmonic: f = 0 + 1 sin(2 pi 5 Hz t + 0.5 rad), period 0.2 s" in out
    assert "history on: step: f = 0 before t0 = 0.01 s, then 1" in out
    assert "each times its history" in out and "load steps" not in out and "load factor" not in out


def test_static_runs_write_steps_csv_with_result_json_numbers(tmp_path):
    path, out = tmp_path / "s.toml", tmp_path / "out"
    path.write_text(dumps(BASE))  # 3 load steps
    done = run_cli(["run", path, "--backend", "direct", "--out", out, "--quiet"], cpu_seconds=60)
    assert done.code == 0 and "steps.csv" in done.stdout, done.stderr
    result = json.loads((out / "result.json").read_text())
    rows = list(csv.reader((out / "steps.csv").open()))
    assert rows[0] == ["step", "load_factor", "newton_iterations", "tip_ux", "tip_uy", "tip_uz"]
    assert len(rows) == 4
    for row, step in zip(rows[1:], result["steps"], strict=True):
        assert float(row[1]) == step["load_factor"] and float(row[2]) == step["newton_iterations"]
        assert [float(v) for v in row[3:]] == step["points"][0]["displacement"]


def test_a_failed_runs_summary_uses_result_jsons_counters(tmp_path):
    """Newton limited to 1 iteration, one cut-back allowed: the first step fails, is halved once and fails again.
    result.json, the message and the summary all say 1 cut-back; no sensor voltages are printed for the state
    that never converged."""
    data = copy.deepcopy(ROLL_UP)
    data["patches"][0]["bottom"] = {"material": "pzt", "thickness": 0.25e-3, "role": "sensor"}
    data["analysis"] = {"max_iterations": 1, "max_cutbacks": 1}
    path, out = tmp_path / "f.toml", tmp_path / "out"
    path.write_text(dumps(data))
    done = run_cli(["run", path, "--backend", "direct", "--out", out, "--quiet"], cpu_seconds=60)
    assert done.code == 1, done.stderr
    solver = json.loads((out / "result.json").read_text())["solver"]
    assert solver["cutbacks"] == 1 and "after 1 cut-backs in a row" in solver["message"]
    assert "0 load steps, 1 cut-backs" in done.stdout and "min +0 V" not in done.stdout
    assert "sensor voltages: none (no converged state" in done.stdout
