"""Under ``mpirun -n 2`` (issue 14): an input error is printed once, every rank exits 2, nothing is written;
the output directory is committed collectively; a stalled solve ends with exit 1 as in serial.

Open MPI's launcher adds its own banner whenever a rank exits non-zero (``Primary job terminated
normally, but 1 process returned a non-zero exit code``); Open MPI 4's ``mpirun -q`` silences it, and then
the one ``error:`` line is all of stderr.  Open MPI 5 (Debian 13) has no quiet option: its prterun banner
stays, the one ``error:`` line is still the program's only output."""

from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest

from formulation.fields import read_vtu
from tests.cli_runner import run_cli
from tests.formulation.fenicsx.test_fenicsx_mpi import mpirun_command
from tests.formulation.test_failed_runs import ROLL_UP
from tests.formulation.test_hostile_inputs import STATIC, scene
from tests.toml_text import dumps

pytest.importorskip("dolfinx")

ENV = {"OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"}


def quiet_flag():
    """["-q"] where mpirun has it (Open MPI 4), else [] (Open MPI 5 refuses -q)."""
    exe = mpirun_command(2)[0]
    version = subprocess.run([exe, "--version"], capture_output=True, text=True).stdout
    return ["-q"] if "Open MPI) 4." in version or "Open MPI) 3." in version else []


def _write(tmp_path, data, name="scene.toml"):
    path = tmp_path / name
    if isinstance(data, bytes):
        path.write_bytes(data)
    else:
        path.write_text(dumps(data) if isinstance(data, dict) else data)
    return path


CASES = {
    "scene-key": (lambda t: ["run", _write(t, scene(**{"at": [(("laminate", "base", "material"), ["base"])]}))],
                  "laminate.base.material: must be a material name"),
    "not-utf8": (lambda t: ["run", _write(t, dumps(STATIC).replace("small", "kleiner Träger").encode("latin-1"))], "not UTF-8 text"),
    "memory": (lambda t: ["run", _write(t, scene(mesh={"nx": 10_000_000, "ny": 1}))], "elements need about"),
    "out-is-a-file": (lambda t: ["run", _write(t, STATIC), "--out", _write(t, "x", "afile")], "exists and is not a directory"),
    "petsc-option": (lambda t: ["run", _write(t, STATIC), "--petsc-options=-ksp_type foo"], "-ksp_type foo: Unable to find"),
    "mesh-on-the-ranks": (lambda t: ["run", _write(t, scene(patches=[{**STATIC["patches"][0], "x": [0.13, 0.2]}]))],
                          "patches[0].x: 0.13 is not on an element edge"),
}


@pytest.mark.parametrize("name", list(CASES))
def test_input_error_is_printed_once_and_every_rank_exits_2(name, tmp_path):
    make, expected = CASES[name]
    args = [*make(tmp_path), "--quiet"]
    if "--out" not in args:
        args += ["--out", tmp_path / "out"]
    quiet = quiet_flag()
    done = run_cli(args, prefix=mpirun_command(2) + quiet, env=ENV)
    assert done.code == 2, done.stderr[-2000:]
    assert "Traceback" not in done.stderr and "Traceback" not in done.stdout
    assert not quiet or "Primary job" not in done.stderr
    errors = [ln for ln in done.error_lines() if ln.startswith("error: ")]
    assert len(errors) == 1 and expected in errors[0]
    assert not quiet or done.error_lines() == errors  # with -q the one error line is all of stderr
    assert not (tmp_path / "out").exists()
    loud = run_cli(args, prefix=mpirun_command(2), env=ENV)  # without -q: the launcher's banner, still one error line
    assert loud.code == 2 and sum(ln.startswith("error: ") for ln in loud.error_lines()) == 1


def test_two_ranks_replace_the_previous_runs_files_collectively(tmp_path):
    """A serial run fills --out; a 2-rank run of another mesh replaces every file (the field file
    is gathered to rank 0 and written once, with every element)."""
    first, second = _write(tmp_path, STATIC, "a.toml"), _write(tmp_path, scene(mesh={"nx": 6, "ny": 2}), "b.toml")
    out = tmp_path / "out"
    assert run_cli(["run", first, "--out", out, "--quiet"], cpu_seconds=120).code == 0
    done = run_cli(["run", second, "--out", out, "--quiet"], prefix=mpirun_command(2), env=ENV, cpu_seconds=120)
    assert done.code == 0, done.stderr[-2000:]
    names = sorted(p.name for p in out.iterdir())
    assert names in (["plate.vtu", "result.json", "steps.csv"], ["plate.bp", "plate.vtu", "result.json", "steps.csv"])
    result = json.loads((out / "result.json").read_text())
    assert result["mesh"]["elements"] == 12 and result["mpi"]["ranks"] == 2
    _, _, fields, _ = read_vtu(out / "plate.vtu")  # gathered to rank 0: every element once, in id order
    assert np.array_equal(np.unique(fields["element"], return_counts=True)[0], np.arange(12))


def test_stalled_roll_up_on_two_ranks_ends_like_serial(tmp_path):
    path = _write(tmp_path, ROLL_UP)
    runs = {}
    for ranks in (1, 2):
        out = tmp_path / f"out{ranks}"
        prefix = mpirun_command(2) if ranks == 2 else ()
        done = run_cli(["run", path, "--out", out, "--quiet"], prefix=prefix, env=ENV, cpu_seconds=300)
        assert done.code == 1, done.stderr[-2000:]
        assert sum(ln.startswith("error: ") for ln in done.error_lines()) == 1 and "floor" in done.stderr
        runs[ranks] = json.loads((out / "result.json").read_text())
    # both end cleanly at the floor with their converged steps; the step sequence itself is round-off
    # sensitive this close to the floor (Debian 13's MUMPS on 2 ranks leaves serial after 5 steps), so
    # only the start is compared
    for r in runs.values():
        assert r["solver"]["converged"] is False and r["steps"] and "load factor" in r["solver"]["message"]
    assert runs[2]["solver"]["newton_iterations"][:3] == runs[1]["solver"]["newton_iterations"][:3]
