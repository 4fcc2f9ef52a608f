"""Atomic outputs (issue 14): a run SIGKILLed at any step of writing leaves no partially written file under a
final name in --out, and never a mix of two runs' files; both back ends.

Run A (3 elements) fills --out; run B (24 elements) into the same --out is killed at its K-th
file-system step (tests/kill_harness.py), for every K, and at random times.  Afterwards every output
file in --out is complete and all of them belong to one run: A's full set, or a part of B's (B
removes A's files before it moves its own in, result.json last).  The references are complete
runs A and B: byte-identical files (VTU, XDMF), the same size and HDF5 signature (.h5, whose
HDF5 timestamps differ), result.json parsed with B's or A's element count.
"""

from __future__ import annotations

import json
import os
import random
import shutil
import signal
import subprocess
import sys
import time

import pytest

from formulation.results import OUTPUT_FILES, STAGING_PREFIX
from tests.cli_runner import REPO
from tests.toml_text import dumps

SCENE = {"title": "kill test", "plate": {"length": 0.3, "width": 0.1},
         "materials": {"base": {"youngs_modulus": 70e9, "poisson_ratio": 0.3}},
         "laminate": {"base": {"material": "base", "thickness": 1e-3}},
         "mesh": {"nx": 3, "ny": 1}, "boundary": {"clamped": ["x=0"]},
         "loads": {"point": [{"at": [0.3, 0.0], "force": [0.0, 0.0, -1.0]}]}, "analysis": {"load_steps": 2}}
ENV = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "PYTHONPATH": str(REPO)}
HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"


def _scenes(tmp):
    paths = {}
    for name, nx, steps in (("A", 3, 2), ("B", 24, 3)):  # other load steps: steps.csv tells A from B too
        paths[name] = tmp / f"{name}.toml"
        paths[name].write_text(dumps({**SCENE, "title": f"kill test {name}", "mesh": {"nx": nx, "ny": 1},
                                      "analysis": {"load_steps": steps}}))
    return paths


def _harness(k, out, args, timeout=300):
    cmd = [sys.executable, "-m", "tests.kill_harness", str(k), str(out), *map(str, args)]
    return subprocess.run(cmd, cwd=REPO, env=ENV, capture_output=True, text=True, timeout=timeout)


def _files(out):
    return {p.name: p for p in out.iterdir() if not p.name.startswith(STAGING_PREFIX)}


def _owner(name, path, refs):
    """Which complete reference run ("A" or "B") the output file ``path`` is from (AssertionError if none)."""
    if name == "result.json":
        data = json.loads(path.read_text())  # complete: it parses
        return {3: "A", 24: "B"}[data["mesh"]["elements"]]
    if path.is_dir():  # plate.bp (ADIOS2, dolfinx with VTX): the same files of the same sizes as one reference
        for run, ref in refs.items():
            if _listing(path) == _listing(ref / name):
                return run
        raise AssertionError(f"{name}: partially written or foreign ({_listing(path)})")
    data = path.read_bytes()
    for run, ref in refs.items():
        expected = (ref / name).read_bytes()
        if name.endswith(".h5"):
            if data[:8] == HDF5_SIGNATURE and len(data) == len(expected):
                return run
        elif data == expected:
            return run
    raise AssertionError(f"{name}: partially written or foreign ({len(data)} bytes)")


def _listing(directory):
    """Files and sizes of an ADIOS2 directory; profiling.json (ADIOS2's own timings) by name only."""
    return sorted((str(p.relative_to(directory)), None if p.name == "profiling.json" else p.stat().st_size)
                  for p in directory.rglob("*") if p.is_file())


def _size(path):
    return sum(size or 0 for _, size in _listing(path)) if path.is_dir() else path.stat().st_size


def _check_consistent(out, refs):
    files = _files(out)
    owners = {name: _owner(name, p, refs) for name, p in files.items()}
    assert set(files) <= set(OUTPUT_FILES)
    assert len(set(owners.values())) <= 1, owners  # never a mix of two runs
    if "result.json" in files:  # A's result.json goes first, B's comes last: with it the set is whole
        assert set(files) == set(_files(refs[owners["result.json"]])), files


@pytest.mark.parametrize("backend", ["direct", "fenicsx"])
def test_sigkill_at_every_write_step_leaves_one_runs_complete_files(backend, tmp_path):
    scenes = _scenes(tmp_path)
    refs = {}
    for name in ("A", "B"):
        refs[name] = tmp_path / f"ref{name}"
        done = _harness(0, refs[name], ["run", scenes[name], "--backend", backend, "--out", refs[name], "--quiet"])
        assert done.returncode == 0, done.stderr
    fields = [n for n in _files(refs["A"]) if n != "result.json"]  # result.json tells its run by its element count
    assert all(_size(refs["A"] / n) != _size(refs["B"] / n) for n in fields)  # tell A from B
    steps = int(done.stderr.strip().splitlines()[-1].split()[-1])
    assert steps >= 6  # the staged writes, the removal of A's files, the renames
    out = tmp_path / "out"
    for k in range(1, steps + 1):
        shutil.rmtree(out, ignore_errors=True)
        shutil.copytree(refs["A"], out)
        done = _harness(k, out, ["run", scenes["B"], "--backend", backend, "--out", out, "--quiet"])
        assert done.returncode == -signal.SIGKILL, (k, done.returncode, done.stderr[-1000:])
        _check_consistent(out, refs)
    # a rerun after the kills completes, with B's files only, and removes the killed runs' staging directories
    done = _harness(0, out, ["run", scenes["B"], "--backend", backend, "--out", out, "--quiet"])
    assert done.returncode == 0, done.stderr
    assert {_owner(n, p, refs) for n, p in _files(out).items()} == {"B"}
    assert not [p for p in out.iterdir() if p.name.startswith(STAGING_PREFIX)]


def test_sigkill_at_random_times(tmp_path):
    """Kills at random times of whole runs of the FEniCSx back end (C++ writers included)."""
    scenes = _scenes(tmp_path)
    refs = {}
    for name in ("A", "B"):
        refs[name] = tmp_path / f"ref{name}"
        t0 = time.perf_counter()
        assert _harness(0, refs[name], ["run", scenes[name], "--out", refs[name], "--quiet"]).returncode == 0
    wall = time.perf_counter() - t0
    rng = random.Random(14)
    out = tmp_path / "out"
    for _ in range(4):
        shutil.rmtree(out, ignore_errors=True)
        shutil.copytree(refs["A"], out)
        proc = subprocess.Popen([sys.executable, "-m", "formulation.cli", "run", str(scenes["B"]), "--out", str(out), "--quiet"],
                                cwd=REPO, env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(rng.uniform(0.5, 1.0) * wall)
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        _check_consistent(out, refs)
