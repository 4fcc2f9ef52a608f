"""Paper case 1: three-layer elastic cantilever, convergence of the three curvature forms vs ABAQUS.

    python -m verification.paper.case1 [--meshes 48 | 1-48 | 1,2,4,8] [--forms exact,simplified,linear] [--out DIR]

Prints a table (elements, form, the product's tip deflection, its error against ABAQUS -0.2868 m, the
direct back end's tip deflection and the relative difference (the cross-check), wall times, Newton
iterations) and writes DIR/case1.json, DIR/case1.md and DIR/case1.png (Fig. 4 counterpart).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from formulation.physics.scene import load_scene
from formulation.results import write_json
from verification.paper import CROSS_CHECK, PRODUCT, cross_check_line, with_cross_check
from verification.paper.plotting import axes, save
from verification.solving import newton_iterations, timed_solve

SCENE = Path(__file__).parent / "scenes" / "case1.toml"
ABAQUS_TIP = -0.2868  # m, paper sec. 3.1 (ABAQUS, mesh size 0.005 m)
PAPER_TIME = {"exact": 67.54, "simplified": 65.23}  # s at 48 elements, the paper's own code
FORMS = ("exact", "simplified", "linear")


def tip_deflection(form, nx, backend=PRODUCT, scene_path=SCENE):
    """Transverse tip displacement (m), wall time (s) and Newton iterations of one run (the product's unless
    ``backend`` says otherwise)."""
    scene = load_scene(scene_path, {"mesh": {"nx": nx}, "analysis": {"curvature": form}})
    solution, wall = timed_solve(scene, backend)
    return solution.points["tip"][2], wall, newton_iterations(solution)


def run(form, nx):
    """One row: the product's tip deflection and its error against ABAQUS, the direct back end's beside it."""
    uz, wall, its = tip_deflection(form, nx)
    ref, ref_wall, ref_its = tip_deflection(form, nx, CROSS_CHECK)
    row = {"form": form, "elements": nx, "tip_uz": uz, "error_vs_abaqus": (uz - ABAQUS_TIP) / ABAQUS_TIP,
           "wall_s": wall, "newton_iterations": its}
    return {**with_cross_check(row, {"tip_uz": ref}), f"{CROSS_CHECK}_wall_s": ref_wall, f"{CROSS_CHECK}_newton_iterations": ref_its}


def convergence(meshes, forms=FORMS):
    return [run(form, nx) for form in forms for nx in meshes]


def table(rows):
    lines = [f"| elements | curvature | tip u_z (m) | error vs ABAQUS | {CROSS_CHECK} tip u_z (m) | vs {CROSS_CHECK} | wall (s) "
             f"{PRODUCT} / {CROSS_CHECK} | Newton its |", "|---:|---|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['elements']} | {r['form']} | {r['tip_uz']:.5f} | {100 * r['error_vs_abaqus']:+.2f}% | "
                     f"{r[CROSS_CHECK]['tip_uz']:.5f} | {r['difference']['tip_uz']:.1e} | "
                     f"{r['wall_s']:.2f} / {r[f'{CROSS_CHECK}_wall_s']:.2f} | {r['newton_iterations']} |")
    worst = max(rows, key=lambda r: r["difference"]["tip_uz"])
    return lines + ["", cross_check_line(worst, {"tip_uz": "tip u_z"})]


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
