"""The Python API in fresh processes: the same script under ``mpirun -n 2`` and a plain venv without Debian's
FEniCSx.  (What a sweep's points cost, API against CLI, is a benchmark: verification/bench/sweep.py.)

References: the serial run of the same script (MPI), the one-line error contract of the command line (exit 2,
one ``error:`` line, no traceback).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import pytest

from tests.cli_runner import REPO
from tests.formulation.fenicsx.test_fenicsx_mpi import mpirun_command

pytest.importorskip("dolfinx")

ENV = {**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1", "OMP_NUM_THREADS": "1",
       "OPENBLAS_NUM_THREADS": "1", "PYTHONPATH": str(REPO)}

SWEEP = textwrap.dedent("""
    import json, sys
    from formulation import Simulation
    from tests.formulation.test_api import STRIP
    sim = Simulation(STRIP, progress=False)
    rows = []
    for voltage in (0.0, 120.0, -60.0):
        sim.set("patches.act.top.voltage", voltage)
        uh = sim.solve()
        rows.append([voltage, *uh.displacement_at(0.15, 0.005), *uh.points["tip"], float(uh.sensor_voltages["sens"][0])])
    if sim.rank == 0:
        print(json.dumps({"rows": rows, "ranks": uh.result["mpi"]["ranks"]}))
""")


def _python(script, prefix=()):
    cmd = [*prefix, sys.executable, "-c", script]
    return subprocess.run(cmd, cwd=REPO, env=ENV, capture_output=True, text=True, timeout=900)


def test_the_same_script_under_mpirun_gives_the_same_numbers():
    serial, parallel = _python(SWEEP), _python(SWEEP, mpirun_command(2))
    assert serial.returncode == 0 and parallel.returncode == 0, serial.stderr[-2000:] + parallel.stderr[-2000:]
    assert len(parallel.stdout.strip().splitlines()) == 1  # only rank 0 prints
    one, two = json.loads(serial.stdout), json.loads(parallel.stdout)
    assert (one["ranks"], two["ranks"]) == (1, 2)
    for a, b in zip(one["rows"], two["rows"], strict=True):
        scale = max(abs(v) for v in a[1:])
        assert max(abs(x - y) for x, y in zip(a, b, strict=True)) <= 1e-8 * scale  # measured 3e-13 relative


#: a plain venv: Debian's FEniCSx (mpi4py, petsc4py, dolfinx, ...) not importable
PLAIN = textwrap.dedent("""
    import importlib.abc, sys
    class Plain(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] in ("mpi4py", "petsc4py", "dolfinx", "ufl", "basix", "ffcx", "slepc4py"):
                raise ModuleNotFoundError(f"No module named {name!r}", name=name)
    sys.meta_path.insert(0, Plain())
    from formulation.cli import main
    sys.exit(main(sys.argv[1:]))
""")


def test_without_debians_fenicsx_the_default_back_end_is_one_line_and_exit_2():
    scene = str(REPO / "verification/paper/scenes/case1.toml")
    proc = subprocess.run([sys.executable, "-c", PLAIN, "run", scene], cwd=REPO, env=ENV, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2 and proc.stdout == "", proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: backend fenicsx:") and "python3-dolfinx" in lines[0]
    direct = subprocess.run([sys.executable, "-c", PLAIN, "run", scene, "--backend", "direct", "--quiet"], cwd=REPO, env=ENV,
                            capture_output=True, text=True, timeout=300)
    assert direct.returncode == 0 and "tip" in direct.stdout, direct.stderr  # the reference needs none of them
