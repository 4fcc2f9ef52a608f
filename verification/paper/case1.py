"""Paper case 1: three-layer elastic cantilever, convergence of the three curvature forms vs ABAQUS.

    python -m verification.paper.case1 [--meshes 48 | 1-48 | 1,2,4,8] [--forms exact,simplified,linear] [--out DIR]

Prints a table (elements, form, tip deflection, error against ABAQUS -0.2868 m, wall time,
Newton iterations) and writes DIR/case1.json, DIR/case1.md and DIR/case1.png (Fig. 4 counterpart).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from formulation.physics.scene import load_scene
from formulation.results import write_json
from verification.direct.run import run_direct
from verification.paper.plotting import axes, save

SCENE = Path(__file__).parent / "scenes" / "case1.toml"
ABAQUS_TIP = -0.2868  # m, paper sec. 3.1 (ABAQUS, mesh size 0.005 m)
PAPER_TIME = {"exact": 67.54, "simplified": 65.23}  # s at 48 elements, the paper's own code
FORMS = ("exact", "simplified", "linear")


def tip_deflection(form, nx, scene_path=SCENE):
    """Transverse tip displacement (m), wall time (s) and Newton iterations of one run."""
    scene = load_scene(scene_path, {"mesh": {"nx": nx}, "analysis": {"curvature": form}})
    t0 = time.perf_counter()
    result, ok = run_direct(scene, progress=False)
    wall = time.perf_counter() - t0
    if not ok:
        raise RuntimeError(f"case 1, {form}, {nx} elements: {result['solver']['message']}")
    uz = result["steps"][-1]["points"][0]["displacement"][2]
    return uz, wall, sum(result["solver"]["newton_iterations"])


def convergence(meshes, forms=FORMS):
    rows = []
    for form in forms:
        for nx in meshes:
            uz, wall, its = tip_deflection(form, nx)
            rows.append({"form": form, "elements": nx, "tip_uz": uz, "error_vs_abaqus": (uz - ABAQUS_TIP) / ABAQUS_TIP,
                         "wall_s": wall, "newton_iterations": its})
    return rows


def table(rows):
    lines = ["| elements | curvature | tip u_z (m) | error vs ABAQUS | wall (s) | Newton its |", "|---:|---|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['elements']} | {r['form']} | {r['tip_uz']:.5f} | {100 * r['error_vs_abaqus']:+.2f}% | "
                     f"{r['wall_s']:.2f} | {r['newton_iterations']} |")
    return lines


def plot(rows, path):
    fig, ax = axes("Case 1: convergence of the curvature forms (paper Fig. 4)", "elements along the length",
                   "tip transverse displacement (m)")
    for form in FORMS:
        rs = [r for r in rows if r["form"] == form]
        if rs:
            ax.plot([r["elements"] for r in rs], [r["tip_uz"] for r in rs], "o-", label=form)
    ax.axhline(ABAQUS_TIP, color="k", ls="--", label="ABAQUS -0.2868 m")
    ax.legend()
    save(fig, path)


def parse_meshes(text):
    if "-" in text:
        a, b = (int(v) for v in text.split("-"))
        return list(range(a, b + 1))
    return [int(v) for v in text.split(",")]


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m verification.paper.case1", description=__doc__.splitlines()[0])
    ap.add_argument("--meshes", default="48", help="element counts: 48, 1-48 or 1,2,4")
    ap.add_argument("--forms", default=",".join(FORMS))
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    rows = convergence(parse_meshes(args.meshes), args.forms.split(","))
    lines = table(rows)
    print("\n".join(lines))
    print(f"ABAQUS: {ABAQUS_TIP} m; paper run time at 48 elements: exact {PAPER_TIME['exact']} s, "
          f"simplified {PAPER_TIME['simplified']} s (its own code and machine)")
    if args.out:
        out = Path(args.out)
        write_json(out / "case1.json", {"abaqus_tip": ABAQUS_TIP, "rows": rows})
        (out / "case1.md").write_text("\n".join(lines) + "\n")
        plot(rows, out / "case1.png")
        print(f"wrote {out}/case1.json, case1.md, case1.png")


if __name__ == "__main__":
    main()
