"""``python -m tests.kill_harness K OUT ARGS...``: ``ancf-plate ARGS`` that SIGKILLs itself at the K-th step of
writing its outputs (tests/formulation/test_atomic_outputs.py); K = 0 counts the steps and exits normally.

A step is each file-system operation under OUT made from Python (open for writing, rename, unlink,
rmtree, rmdir, chmod) and, for the FEniCSx back end, each function written into dolfinx's XDMF file
(C++: the .xdmf and .h5 are half written there).  The K-th step is killed just before it runs.
"""

from __future__ import annotations

import builtins
import os
import shutil
import signal
import sys


def main():
    k, out, args = int(sys.argv[1]), os.path.abspath(sys.argv[2]), sys.argv[3:]
    count = [0]

    def step(*paths):
        if any(os.path.abspath(str(p)).startswith(out) for p in paths if isinstance(p, (str, os.PathLike))):
            count[0] += 1
            if count[0] == k:
                os.kill(os.getpid(), signal.SIGKILL)

    def wrap(module, name, writes=None):
        original = getattr(module, name)

        def patched(*a, **kw):
            if writes is None or writes(a, kw):
                step(*a[:2])
            return original(*a, **kw)
        setattr(module, name, patched)

    wrap(builtins, "open", lambda a, kw: any(c in str(a[1] if len(a) > 1 else kw.get("mode", "r")) for c in "wax+"))
    for name in ("replace", "rename", "unlink", "rmdir", "chmod"):
        wrap(os, name)
    wrap(shutil, "rmtree")
    if "fenicsx" in args or "--backend" not in args:
        import dolfinx.io

        original = dolfinx.io.XDMFFile.write_function

        def write_function(self, *a, **kw):
            count[0] += 1
            if count[0] == k:
                os.kill(os.getpid(), signal.SIGKILL)
            return original(self, *a, **kw)
        dolfinx.io.XDMFFile.write_function = write_function

    from formulation.cli import main as cli_main

    code = cli_main(args)
    if k == 0:
        print(f"steps: {count[0]}", file=sys.stderr)
    return code


if __name__ == "__main__":
    sys.exit(main())
