"""The cross-check is worth only what the two back ends do not share: a FEniCSx run loads no direct
back-end module (nor numba, nor anything of verification/), a direct run loads no dolfinx.

Each back end runs paper case 3a (actuator, sensor electrodes, supports, output points) through the
command line in a fresh interpreter, which then lists its loaded modules.
"""

import json
import subprocess
import sys

import pytest

SCENE = "verification/paper/scenes/case3a.toml"
CODE = ("import json, sys; from formulation.cli import main; code = main(['run', sys.argv[1], '--backend', sys.argv[2], '--quiet']); "
        "print('MODULES=' + json.dumps(sorted(sys.modules))); sys.exit(code)")


def loaded_modules(backend):
    proc = subprocess.run([sys.executable, "-c", CODE, SCENE, backend], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    line = next(ln for ln in proc.stdout.splitlines() if ln.startswith("MODULES="))
    return set(json.loads(line[len("MODULES="):]))


def test_fenicsx_run_loads_no_direct_back_end():
    pytest.importorskip("dolfinx")
    mods = loaded_modules("fenicsx")
    assert "dolfinx" in mods and "formulation.fenicsx.problem" in mods  # it did run the product
    assert not {m for m in mods if m == "numba" or m.startswith("numba.")}
    assert not {m for m in mods if m == "verification" or m.startswith("verification.")}


def test_direct_run_loads_no_dolfinx():
    mods = loaded_modules("direct")
    assert "verification.direct.static" in mods  # it did run the reference
    assert not {m for m in mods if m.split(".")[0] in ("dolfinx", "ufl", "ffcx", "basix")}
    assert not {m for m in mods if m.startswith("formulation.fenicsx")}
