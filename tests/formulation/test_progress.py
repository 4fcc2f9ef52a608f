"""Progress lines (formulation.progress) and the compile notice: percent done, elapsed time and the linear estimate
of the time left, t_left = t_elapsed (1 - f) / f, on a simulated clock; the rate of plain lines in a log and the
single updating line on a terminal; the levels of ``--progress``; the lines of real solves in both back ends
(load steps and time steps) and their absence with ``none``; the notice before an uncached FFCx compilation,
present exactly when FFCx's cache misses."""

from __future__ import annotations

import io
import re

import pytest

from formulation.physics.scene import SceneError
from formulation.progress import Progress, clock, progress_level
from tests.cli_runner import REPO, run_cli

STARTER = REPO / "demos/starter.toml"
CASE4 = REPO / "verification/paper/scenes/case4.toml"


class Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


class Terminal(io.StringIO):
    def isatty(self):
        return True


def _lines(stream):
    return [ln for ln in stream.getvalue().splitlines() if ln]


def test_levels_and_durations():
    assert [progress_level(v) for v in (True, False, None, "newton", "steps", "none")] == \
        ["steps", "none", "none", "newton", "steps", "none"]
    with pytest.raises(SceneError, match="progress: 'loud' is not one of newton, steps, none"):
        progress_level("loud")
    assert [clock(s) for s in (4.24, 42.0, 185.0, 7620.0)] == ["4.2 s", "42 s", "3 min 05 s", "2 h 07 min"]


def test_plain_lines_give_percent_elapsed_and_eta():
    """10 load steps of 1 s each: step k at t = k s is k/10 done, elapsed k s, left (10 - k) s."""
    now, out = Clock(), io.StringIO()
    task = Progress("steps", out, now=now).task("load step")
    for k in range(1, 11):
        now.t = float(k)
        task.update(k / 10, f" {k}", final=k == 10)
    lines = _lines(out)
    assert len(lines) == 10  # a tenth of the way each: every step
    for k, line in enumerate(lines, start=1):
        m = re.search(r"load step (\d+)\s+([\d.]+) %  elapsed (.*), ETA (.*)$", line)
        assert int(m.group(1)) == k and float(m.group(2)) == pytest.approx(10.0 * k)
        assert m.group(3) == clock(k) and m.group(4) == clock(10.0 - k)


def test_plain_lines_come_at_a_tenth_of_the_way_or_every_log_interval():
    """1000 time steps of 0.01 s: the first, then one per tenth (steps 101, 201, ... 901) and the last: 11 lines;
    the same run at 1 s a step (1000 s) has one every LOG_INTERVAL = 10 s instead (steps 1, 11, ... 991) and the last."""
    for dt, expected in ((0.01, 11), (1.0, 101)):
        now, out = Clock(), io.StringIO()
        task = Progress("steps", out, now=now).task("time step", 1.0)
        for k in range(1, 1001):
            now.t = k * dt
            task.update(k / 1000, final=k == 1000)
        assert len(_lines(out)) == expected, dt


def test_a_terminal_gets_one_updating_line_and_notes_above_it():
    now, out = Clock(), Terminal()
    progress = Progress("steps", out, now=now)
    task = progress.task("load step")
    for k in range(1, 101):
        now.t = 0.01 * k  # 100 steps in 1 s: redrawn at most every 0.1 s
        task.update(k / 100, f" {k}", final=k == 100)
        if k == 50:
            progress.note("  step to lam = 0.51 failed; halving the increment")
    text = out.getvalue()
    assert text.count("\n") == 2 and text.endswith("100.0 %  elapsed 1.0 s, ETA 0.0 s\n")  # the note, the last line
    assert 10 <= text.count("\r\x1b[K") <= 14  # ~10 redraws, the note and the line drawn again below it
    assert "\r\x1b[K  step to lam = 0.51 failed; halving the increment\nload step" in text


def test_none_and_other_ranks_write_nothing():
    for progress in (Progress("none", io.StringIO()), Progress("steps", io.StringIO(), rank=1)):
        task = progress.task("load step")
        task.update(1.0, final=True)
        progress.note("compiling")
        assert progress.stream.getvalue() == "" and progress.newton_log is None


def test_run_lines_per_load_step_and_time_step_and_none_silences_them(tmp_path):
    done = run_cli(["run", STARTER, "--backend", "direct"], cpu_seconds=120)
    assert done.code == 0, done.stderr[-2000:]
    assert re.search(r"load step   2: lam = 1\.0000, \d+ Newton iterations, .* 100\.0 %  elapsed .*, ETA 0\.0 s", done.stderr)
    assert "newton  1" not in done.stderr  # the default is "steps"
    newton = run_cli(["run", STARTER, "--backend", "direct", "--progress", "newton"], cpu_seconds=120)
    assert "    newton  1  |R| = " in newton.stderr and " 50.0 %" in newton.stderr
    for quiet in (["--progress", "none"], ["--quiet"]):
        silent = run_cli(["run", STARTER, "--backend", "direct", *quiet], cpu_seconds=120)
        assert silent.code == 0 and silent.stderr == "" and "tip" in silent.stdout
    scene = tmp_path / "case4.toml"
    scene.write_text(CASE4.read_text().replace("end_time = 1.0", "end_time = 0.006").replace("nx = 12", "nx = 4")
                     .replace("ny = 8", "ny = 2"))
    dyn = run_cli(["run", scene, "--backend", "direct"], cpu_seconds=120)
    assert dyn.code == 0, dyn.stderr[-2000:]
    assert re.search(r"time step 6: t = 0\.006 s of 0\.006 s, h = 0\.001 s, \d+ Newton its\s+100\.0 %", dyn.stderr)


def test_compile_notice_exactly_when_the_jit_cache_misses(tmp_path, capsys):
    """A fresh FFCx cache: one notice per compiled form, before it is compiled (the residual and tangent of the
    starter scene, linear curvature); the same scene again on that cache: none."""
    pytest.importorskip("dolfinx")
    from formulation.api import Simulation, read_scene

    scene = read_scene(STARTER, {"analysis": {"curvature": "linear"}})
    jit = {"cache_dir": str(tmp_path / "cache")}
    first = Simulation(scene, progress="steps", jit_options=jit).solve()
    notes = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("compiling the ")]
    assert [ln.split(" form ")[0] for ln in notes] == ["compiling the residual", "compiling the tangent"]
    assert first.timing["compiled_forms"] == ["residual", "tangent"] and "not in the JIT cache" in notes[0]
    Simulation(scene, progress="steps", jit_options=jit).solve()
    again = capsys.readouterr().err
    assert "compiling the " not in again and "load step" in again
    Simulation(read_scene(STARTER, {"analysis": {"curvature": "linear", "load_steps": 3}}), progress="none",
               jit_options={"cache_dir": str(tmp_path / "other")}).solve()
    assert capsys.readouterr().err == ""  # "none": no notice either
