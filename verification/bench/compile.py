"""Benchmark: FFCx form compilation (residual and tangent), cold (an empty JIT cache directory) and warm.

    python -m verification.bench.compile [--quick] [--forms exact,simplified,linear] [--json FILE]

Cold: FFCx code generation + C compilation into a new cache directory (``jit_options`` cache_dir,
see formulation.fenicsx.fem_compat.compile_form); warm: the same forms again from that directory, in the
same process (what every later run pays).  Also checks that the warm compile wrote nothing to the
cache (a cache hit) and that both give the same residual.

Where the kernel cost goes: for each curvature form and form rank (residual, tangent), the generated
C code of the product's forms and of the ufl.derivative forms of before issue 15
(formulation.fenicsx.ufl_plate.residual_and_tangent_ad): its size, the scalar intermediates FFCx
evaluates per quadrature point, the arithmetic operations per cell (a static count of the
tabulate_tensor function: each statement's +, -, *, /, sqrt, pow times the trip counts of its loops), and
the libm ``pow`` calls FFCx writes per quadrature point with their distinct arguments (the exact
curvature's nbar^-3, written at each use: what -fno-math-errno lets gcc evaluate once,
formulation.fenicsx.problem.jit_defaults).
"""

from __future__ import annotations

import argparse
import re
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


_FOR = re.compile(r"for \(int \w+ = 0; \w+ < (\d+); \+\+\w+\)")
_OPS = re.compile(r"(?<![eE])[-+*/]|\bsqrt\b|\bpow\b")


def _statement_ops(line):
    """Arithmetic operations of one C statement (right-hand side; += counts one more)."""
    if "=" not in line or re.match(r"^(const )?double \w+ = 0\.0;$", line):
        return 0
    rhs = re.sub(r"\[[^\]]*\]", "", line.split("=", 1)[1])  # no index arithmetic
    return len(_OPS.findall(rhs)) + ("+=" in line)


def _block_end(source, opening):
    """The index just past the brace that closes the one at ``opening``."""
    depth = 0
    for k in range(opening, len(source)):
        depth += {"{": 1, "}": -1}.get(source[k], 0)
        if depth == 0:
            return k + 1
    return len(source)


def kernel_stats(source):
    """Static counts of the tabulate_tensor function of an FFCx C file: bytes, scalar intermediates per
    quadrature point (the sv arrays) and arithmetic operations per cell."""
    start = source.index("void tabulate_tensor_")
    body = source[start:_block_end(source, source.index("{", start))]
    flops, depth, loops, pending = 0, 0, [], []  # loops: (trips, brace depth); pending: loops awaiting their body
    for line in (ln.strip() for ln in body.splitlines()[1:]):
        m = _FOR.match(line)
        if m:
            pending.append(int(m.group(1)))
        elif line == "{":
            depth += 1
            if pending:
                loops.append((int(np.prod(pending)), depth))
                pending = []
        elif line == "}":
            if loops and loops[-1][1] == depth:
                loops.pop()
            depth -= 1
        elif not line.startswith(("static const", "//", "{")):
            flops += _statement_ops(line) * int(np.prod([t for t, _ in loops] + pending))
            if line.endswith(";"):
                pending = []
    # FFCx 0.5: sv arrays per point; FFCx 0.9: one scalar declaration per intermediate
    sv = sum(int(n) for n in re.findall(r"double sv_\w+\[(\d+)\]", body)) + len(re.findall(r"double sv_\w+ =", body))
    # libm pow calls as written (per quadrature point: they sit in the point loop) and their distinct
    # arguments: with errno, gcc must make every call (formulation.fenicsx.problem.jit_defaults)
    pows = re.findall(r"\bpow\(([^()]*(?:\([^()]*\))?[^()]*)\)", body)
    return {"c_kb": len(source) / 1024.0, "intermediates_per_point": sv, "flops_per_cell": flops,
            "pow_calls_per_point": len(pows), "pow_distinct": len(set(pows))}


def code_stats(form):
    """{(set, rank): kernel_stats} for one curvature form on case 3b's plate, each form compiled alone:
    "before", ufl.derivative twice with every term and a sensor slot (the forms of before issue 15);
    "all", the written-out variations with every term; "now", what the product compiles for case 3b
    (no sensor slot, B = 0)."""
    from formulation.fenicsx import fem_compat as fc
    from formulation.fenicsx import ufl_plate as up
    from formulation.fenicsx.problem import PlateProblem
    from formulation.physics.scene import load_scene

    scene = load_scene("verification/paper/scenes/case3b.toml", {"mesh": {"nx": 6, "ny": 1}, "analysis": {"curvature": form}})
    full, now = PlateProblem(scene, contents=up.FormContents.full(form)), PlateProblem(scene)
    sets = {"before": up.residual_and_tangent_ad(full.Pi, full.u),
            "all": up.residual_and_tangent(full.u, full.data, form, full.n_gauss, full.slots),
            "now": up.residual_and_tangent(now.u, now.data, form, now.n_gauss, now.slots, now.contents.actuators,
                                           now.contents.coupling)}
    out = {}
    for label, pair in sets.items():
        for rank, ufl_form in zip(("residual", "tangent"), pair, strict=True):
            with tempfile.TemporaryDirectory() as cache:
                fc.compile_form(ufl_form, {"cache_dir": cache})
                (src,) = Path(cache).glob("libffcx_forms_*.c")
                out[label, rank] = kernel_stats(src.read_text())
    return out


def print_code_stats(form, stats):
    for rank in ("residual", "tangent"):
        b, a, n = (stats[k, rank] for k in ("before", "all", "now"))
        print(f"  {form:10s} {rank:8s}  C {b['c_kb']:4.0f} {a['c_kb']:4.0f} {n['c_kb']:4.0f} kB   intermediates/point "
              f"{b['intermediates_per_point']:6d} {a['intermediates_per_point']:5d} {n['intermediates_per_point']:5d}"
              f"   flops/cell {b['flops_per_cell']:7d} {a['flops_per_cell']:7d} {n['flops_per_cell']:7d}"
              f"   pow/point {b['pow_calls_per_point']:3d} {a['pow_calls_per_point']:3d} {n['pow_calls_per_point']:3d}"
              f" ({n['pow_distinct']} distinct)", flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m verification.bench.compile", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the linear form only")
    ap.add_argument("--forms", default="exact,simplified,linear")
    ap.add_argument("--no-code", action="store_true", help="skip the generated-code counts")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    forms = ["linear"] if args.quick else args.forms.split(",")
    code = {}
    if not args.no_code:
        header("generated code per curvature form and rank: before issue 15 (ufl.derivative twice, every term), "
               "written out with every term, now (case 3b's contents)")
        for form in forms:
            code[form] = code_stats(form)
            print_code_stats(form, code[form])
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
    write_json(args.json, {"benchmark": "compile", "rows": rows,
                           "code": {f: {f"{k[0]} {k[1]}": v for k, v in c.items()} for f, c in code.items()}})
    return rows


if __name__ == "__main__":
    main()
