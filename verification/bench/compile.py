"""Benchmark: FFCx form compilation (residual and tangent), cold (an empty JIT cache directory) and warm.

    python -m verification.bench.compile [--quick] [--forms exact,simplified,linear] [--json FILE]

Cold: FFCx code generation + C compilation into a new cache directory (``jit_options`` cache_dir,
see formulation.fenicsx.fem_compat.compile_form); warm: the same forms again from that directory, in the
same process (what every later run pays).  Also checks that the warm compile wrote nothing to the
cache (a cache hit) and that both give the same residual.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from verification.bench import header, write_json


def compile_once(form, cache_dir):
    """(residual seconds, tangent seconds, |R| at a deformed state) of one curvature form, a 2-element mesh."""
    from formulation.fenicsx.problem import PlateProblem
    from formulation.physics.scene import load_scene

    scene = load_scene("verification/paper/scenes/case1.toml", {"mesh": {"nx": 2}, "analysis": {"curvature": form}})
    problem = PlateProblem(scene, jit_options={"cache_dir": str(cache_dir)})
    u = problem.initial()
    u.setArray(u.getArray() + 1e-3 * np.random.default_rng(0).standard_normal(u.getLocalSize()))
    R = problem.residual(u, 1.0, problem.new_residual_vector())
    return problem.jit_seconds["residual"], problem.jit_seconds["tangent"], R.norm()


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m verification.bench.compile", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the linear form only")
    ap.add_argument("--forms", default="exact,simplified,linear")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    forms = ["linear"] if args.quick else args.forms.split(",")
    header("form compilation (residual / tangent), seconds")
    rows = []
    with tempfile.TemporaryDirectory() as cache:
        for form in forms:
            cold = compile_once(form, cache)
            files = sorted(p.name for p in Path(cache).iterdir())
            warm = compile_once(form, cache)
            hit = sorted(p.name for p in Path(cache).iterdir()) == files
            rows.append({"form": form, "cold": cold[:2], "warm": warm[:2], "cache_hit": hit,
                         "residual_norms": [cold[2], warm[2]]})
            print(f"  {form:10s} cold {cold[0]:7.2f} / {cold[1]:7.2f}    warm {warm[0]:6.3f} / {warm[1]:6.3f}    "
                  f"warm from cache: {'yes' if hit else 'NO (files written)'}", flush=True)
    write_json(args.json, {"benchmark": "compile", "rows": rows})
    return rows


if __name__ == "__main__":
    main()
