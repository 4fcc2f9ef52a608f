"""Modal and buckling runs of the FEniCSx back end under ``mpirun -n 2`` against serial, and the mode shapes written
to modes.pvd by both back ends (through the command line) against the Euler-Bernoulli cantilever's first mode."""

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("dolfinx")

from formulation.fenicsx.run import run_fenicsx  # noqa: E402
from formulation.fields import read_frames  # noqa: E402
from tests.formulation.fenicsx.test_fenicsx_mpi import mpirun_command  # noqa: E402
from tests.toml_text import dumps  # noqa: E402
from verification.analytic.references import BETA1  # noqa: E402
from verification.studies import modal as st  # noqa: E402

ENV = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1", OMP_NUM_THREADS="1")

CASES = {
    "bimorph-open": "st.strip_scene(8, modes=4, patches=[st.bimorph_patch()])",
    "patch-electrode-short": "st.strip_scene(8, modes=4, patches=[st.bimorph_patch(electrode='patch')], electrodes='short')",
    "patch-electrode-open": "st.strip_scene(8, modes=4, patches=[st.bimorph_patch(electrode='patch')])",
    "tension-static": "st.strip_scene(8, modes=3, about='static', tip_force=50.0, load_steps=2)",
    "plate-buckling": "st.plate_scene(6, 'SS', kind='buckling', modes=2, voltage=100.0)",
}


@pytest.mark.parametrize("name", list(CASES))
def test_two_ranks_give_the_serial_modes(name, tmp_path):
    """Frequencies and factors on 2 ranks equal serial to 1e-9 (measured <= 1e-12 on Debian 12; 1.03e-10 on
    Debian 13's SLEPc 3.22 / MUMPS for the first mode of patch-electrode-short); both ranks hold cells."""
    code = ("import json, sys; from verification.studies import modal as st; from formulation.fenicsx.run import run_fenicsx; "
            f"r, ok = run_fenicsx({CASES[name]}, progress=False); "
            "import mpi4py.MPI as M; M.COMM_WORLD.rank or open(sys.argv[1], 'w').write(json.dumps(r)); sys.exit(0 if ok else 1)")
    out = tmp_path / "par.json"
    proc = subprocess.run(mpirun_command(2) + [sys.executable, "-c", code, str(out)], capture_output=True, text=True,
                          env=ENV, timeout=900)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    par = json.loads(out.read_text())
    ser, ok = run_fenicsx(eval(CASES[name]), progress=False)  # noqa: S307 (the scene expressions above)
    assert ok and min(par["mpi"]["cells_per_rank"]) > 0
    key = "frequency" if "frequency" in ser["modes"][0] else "load_factor"
    a, b = (np.array([m[key] for m in r["modes"]]) for r in (ser, par))
    assert len(a) == len(b) and np.all(np.abs(b - a) <= 1e-9 * np.abs(a))


def euler_bernoulli_mode(x):
    """First cantilever mode shape, phi(L) = 1 (L = 1)."""
    b = BETA1
    s = (math.cos(b) + math.cosh(b)) / (math.sin(b) + math.sinh(b))

    def phi(t):
        return np.cosh(b * t) - np.cos(b * t) - s * (np.sinh(b * t) - np.sin(b * t))
    return phi(x) / phi(1.0)


@pytest.mark.parametrize("backend", ["direct", "fenicsx"])
def test_mode_shapes_in_modes_pvd(backend, tmp_path):
    """ancf-plate run of a modal scene: result.json lists the modes, modes.pvd one grid per mode (largest
    displacement component +1); mode 1's u_z along the strip against the Euler-Bernoulli shape (measured 2e-7)."""
    scene = st.strip_scene(16, modes=3)
    path = tmp_path / "strip.toml"
    path.write_text(dumps(scene.raw))
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "formulation.cli", "run", str(path), "--backend", backend, "--out", str(out), "--quiet"]
    proc = subprocess.run(cmd, capture_output=True, text=True, env=ENV, timeout=900)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "mode   1: f = " in proc.stdout and "modes.pvd" in proc.stdout
    result = json.loads((out / "result.json").read_text())
    assert [m["index"] for m in result["modes"]] == [1, 2, 3]
    assert all(math.isclose(m["omega"], 2 * math.pi * m["frequency"]) for m in result["modes"])
    frames = read_frames(out / "modes.pvd")
    assert [t for t, _, _ in frames] == [1.0, 2.0, 3.0]
    points, _, fields, _ = frames[0][2]
    disp = fields["displacement"]
    assert math.isclose(np.abs(disp).max(), 1.0) and disp.flat[np.argmax(np.abs(disp))] == pytest.approx(1.0)
    on_node = np.isclose(points[:, 0] * 16 / st.L_STRIP, np.round(points[:, 0] * 16 / st.L_STRIP), rtol=0, atol=1e-9)
    edge = (np.abs(points[:, 1]) < 1e-12) & on_node  # at the nodes (16 elements), where it was measured
    x = points[edge, 0]
    assert np.abs(disp[edge, 2] - euler_bernoulli_mode(x)).max() < 2e-6
