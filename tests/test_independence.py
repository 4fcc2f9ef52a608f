"""The cross-check is worth only what the two back ends do not share: a FEniCSx run loads no direct
back-end module (nor anything of verification/, nor numba beyond what dolfinx itself imports: dolfinx
0.9's utils import numba when it is installed, 0.5.2's do not), a direct run loads no dolfinx.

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


BARE = "import json, sys; import dolfinx, dolfinx.fem.petsc; print('MODULES=' + json.dumps(sorted(sys.modules)))"


def _modules(args):
    proc = subprocess.run([sys.executable, "-c", *args], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    line = next(ln for ln in proc.stdout.splitlines() if ln.startswith("MODULES="))
    return set(json.loads(line[len("MODULES="):]))


def loaded_modules(backend):
    return _modules([CODE, SCENE, backend])


def numba_modules(mods):
    return {m for m in mods if m == "numba" or m.startswith("numba.")}


def test_fenicsx_run_loads_no_direct_back_end():
    pytest.importorskip("dolfinx")
    mods = loaded_modules("fenicsx")
    assert "dolfinx" in mods and "formulation.fenicsx.problem" in mods  # it did run the product
    assert not {m for m in mods if m == "verification" or m.startswith("verification.")}
    assert numba_modules(mods) <= numba_modules(_modules([BARE]))  # only what dolfinx imports by itself


def test_direct_run_loads_no_dolfinx():
    mods = loaded_modules("direct")
    assert "verification.direct.static" in mods  # it did run the reference
    assert not {m for m in mods if m.split(".")[0] in ("dolfinx", "ufl", "ffcx", "basix")}
    assert not {m for m in mods if m.startswith("formulation.fenicsx")}
