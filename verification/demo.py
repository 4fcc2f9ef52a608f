"""``make demo``: paper case 1 on the product (FEniCSx) with the cross-check beside it.

    python -m verification.demo [--elements 48] [--out results/demo]

Case 1 (DIGEST sec. 3.1: a three-layer cantilever under a tip force, the three curvature forms) is
solved by the FEniCSx back end and by the direct back end, which build their problems independently
(tests/test_independence.py); the table puts the tip deflections side by side with their relative
difference (the cross-check, expected at round-off: <= 1e-8), the error against ABAQUS (-0.2868 m)
and the wall times.  Exit status 1 if the back ends disagree beyond 1e-8 or a solve fails.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from formulation.results import write_json
from verification.paper import CROSS_CHECK
from verification.paper.case1 import ABAQUS_TIP, FORMS, run

AGREE = 1e-8  # relative: the back ends solve the same discrete problem to the Newton tolerance


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m verification.demo", description=__doc__.splitlines()[0])
    ap.add_argument("--elements", type=int, default=48)
    ap.add_argument("--out", default=None, help="directory for demo.json")
    args = ap.parse_args(argv)
    print(f"paper case 1, {args.elements} elements, full load: tip u_z (m); ABAQUS {ABAQUS_TIP} m")
    print(f"{'curvature':>10} | {'FEniCSx':>12} {'s':>6} | {'direct':>12} {'s':>6} | {'|rel diff|':>10} | {'vs ABAQUS':>9} | Newton its")
    rows, ok = [], True
    for form in FORMS:
        r = run(form, args.elements)
        uf, ud, diff = r["tip_uz"], r[CROSS_CHECK]["tip_uz"], r["difference"]["tip_uz"]
        tf, td = r["wall_s"], r[f"{CROSS_CHECK}_wall_s"]
        itf, itd = r["newton_iterations"], r[f"{CROSS_CHECK}_newton_iterations"]
        ok &= diff <= AGREE
        rows.append({"form": form, "fenicsx": uf, "direct": ud, "rel_diff": diff, "wall": [tf, td], "newton": [itf, itd]})
        print(f"{form:>10} | {uf:12.6f} {tf:6.2f} | {ud:12.6f} {td:6.2f} | {diff:10.1e} | {100 * (uf - ABAQUS_TIP) / ABAQUS_TIP:+8.2f}% | "
              f"{itf} / {itd}", flush=True)
    print(f"cross-check: {'PASS' if ok else 'FAIL'} (the two back ends within {AGREE:g}); the linear form deflects "
          "24% more, as the paper says (verification/paper/case1.py)")
    if args.out:
        write_json(Path(args.out) / "demo.json", {"case": "case1", "elements": args.elements, "rows": rows, "agree": ok})
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
