"""Paper case 3a (Tables 1-2): which numbering reading, field convention and stack hypothesis fit?

    python -m verification.paper.case3a [--out DIR]

The paper's Fig. 6 numbering is not in its text.  Element k and node k are read either
"width-first" (k runs across the width, then along x) or "length-first" (along x, then across),
independently for elements and nodes: 4 readings.  For each, with both field conventions
(E3 = -V/h, E3 = +V/h), and four hypotheses about the two piezo-laminated elements' stack, the
transverse displacements of nodes 13 and 35 at 100-400 V are computed (the FEniCSx product, the direct
back end's beside them as the cross-check) and set beside ABAQUS and the paper's own values.
"""

from __future__ import annotations

import argparse
import copy
import tomllib
from pathlib import Path

from formulation.physics.scene import parse_scene
from formulation.results import write_json
from verification.paper import CROSS_CHECK, PRODUCT, cross_check_line, solve, with_cross_check

SCENE = Path(__file__).parent / "scenes" / "case3a.toml"
VOLTS = (100.0, 200.0, 300.0, 400.0)
ABAQUS = {"node13": (7.86e-6, 1.55e-5, 2.31e-5, 3.05e-5), "node35": (-6.91e-5, -1.42e-4, -2.17e-4, -2.96e-4)}
PAPER = {"node13": (8.24e-6, 1.65e-5, 2.48e-5, 3.31e-5), "node35": (-7.14e-5, -1.44e-4, -2.19e-4, -2.95e-4)}
NX, NY, DX, DY = 6, 4, 0.1, 0.1

HYPOTHESES = {
    "sensor": "top actuator, bottom open-circuit sensor (the paper's element; default)",
    "shorted": "top actuator, bottom piezo short-circuited (0 V)",
    "top_only": "top actuator only, no bottom layer",
    "half_coupling": "paper's factor 1/2 on the piezo force (emulated: half voltage), bottom shorted",
}


def element_rect(k, order):
    """(x-range, y-range) of element k (1-based) on the 6 x 4 mesh."""
    col, row = ((k - 1) // NY, (k - 1) % NY) if order == "width-first" else ((k - 1) % NX, (k - 1) // NX)
    return [col * DX, (col + 1) * DX], [row * DY, (row + 1) * DY]


def node_xy(k, order):
    """Coordinates of node k (1-based) on the 7 x 5 node grid."""
    col, row = ((k - 1) // (NY + 1), (k - 1) % (NY + 1)) if order == "width-first" else ((k - 1) % (NX + 1), (k - 1) // (NX + 1))
    return [col * DX, row * DY]


def scene_for(elements_order, nodes_order, convention, hypothesis, curvature="exact"):
    data = tomllib.loads(SCENE.read_text())
    base_patch = data["patches"][0]
    patches = []
    for k in (6, 7):
        x, y = element_rect(k, elements_order)
        p = copy.deepcopy(base_patch)
        p.update(name=f"element{k}", x=x, y=y)
        if hypothesis == "shorted":
            p["bottom"] = dict(p["bottom"], role="actuator", voltage=0.0)
        elif hypothesis == "top_only":
            del p["bottom"]
        elif hypothesis == "half_coupling":
            p["top"]["voltage"] *= 0.5
            p["bottom"] = dict(p["bottom"], role="actuator", voltage=0.0)
        patches.append(p)
    if elements_order == "width-first":  # elements 6, 7 are adjacent: one patch of the same stack
        patches[0]["y"] = [min(patches[0]["y"][0], patches[1]["y"][0]), max(patches[0]["y"][1], patches[1]["y"][1])]
        patches[0]["name"] = "elements_6_7"
        patches = patches[:1]
    data["patches"] = patches
    data["analysis"].update(field_convention=convention, curvature=curvature)
    data["outputs"]["points"] = [{"name": "node13", "at": node_xy(13, nodes_order)}, {"name": "node35", "at": node_xy(35, nodes_order)}]
    return parse_scene(data, SCENE)


def displacements(scene, backend=PRODUCT):
    """{node: [u_z at 100, 200, 300, 400 V]} from one load-stepped run (4 steps of 100 V), the product's unless
    ``backend`` says otherwise."""
    solution = solve(scene, backend)
    return {p.name: solution.load_curve(p.name)[1].tolist() for p in scene.outputs}


def study():
    """Every reading, convention and stack hypothesis: the product's u_z with the cross-check's beside it."""
    rows = []
    for el in ("width-first", "length-first"):
        for nd in ("width-first", "length-first"):
            for conv in ("E3=-V/h", "E3=+V/h"):
                for hyp in HYPOTHESES:
                    scene = scene_for(el, nd, conv, hyp)
                    uz, ref = displacements(scene), displacements(scene, CROSS_CHECK)
                    rows.append(with_cross_check({"elements": el, "nodes": nd, "convention": conv, "hypothesis": hyp, "uz": uz,
                                                  "ratio_400V": {n: uz[n][-1] / ABAQUS[n][-1] for n in uz}}, {"uz": ref}))
    return rows


def table(rows):
    out = ["| elements | nodes | convention | stack | node 13 at 400 V (m) | /ABAQUS | node 35 at 400 V (m) | /ABAQUS | signs right "
           f"| vs {CROSS_CHECK} |", "|---|---|---|---|---:|---:|---:|---:|---|---:|"]
    for r in rows:
        n13, n35 = r["uz"]["node13"][-1], r["uz"]["node35"][-1]
        signs = "yes" if n13 > 0 and n35 < 0 else "no"
        out.append(f"| {r['elements']} | {r['nodes']} | {r['convention']} | {r['hypothesis']} | {n13:.3e} | "
                   f"{r['ratio_400V']['node13']:.2f} | {n35:.3e} | {r['ratio_400V']['node35']:.2f} | {signs} | "
                   f"{r['difference']['uz']:.1e} |")
    worst = max(rows, key=lambda r: r["difference"]["uz"])
    return out + ["", cross_check_line(worst, {"uz": "u_z of nodes 13 and 35 at every voltage"})]


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m verification.paper.case3a", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    rows = study()
    lines = table(rows)
    default = next(r for r in rows if r["elements"] == r["nodes"] == "width-first" and r["convention"] == "E3=-V/h"
                   and r["hypothesis"] == "sensor")
    lines += ["", "Default (width-first reading, E3 = -V/h, bottom sensor) against the tables:", "",
              "| V | node 13 this | ABAQUS | paper | node 35 this | ABAQUS | paper |", "|---:|---:|---:|---:|---:|---:|---:|"]
    for i, v in enumerate(VOLTS):
        lines.append(f"| {v:.0f} | {default['uz']['node13'][i]:.3e} | {ABAQUS['node13'][i]:.2e} | {PAPER['node13'][i]:.2e} | "
                     f"{default['uz']['node35'][i]:.3e} | {ABAQUS['node35'][i]:.2e} | {PAPER['node35'][i]:.2e} |")
    print("\n".join(lines))
    if args.out:
        out = Path(args.out)
        write_json(out / "case3a.json", {"abaqus": ABAQUS, "paper": PAPER, "hypotheses": HYPOTHESES, "rows": rows})
        (out / "case3a.md").write_text("\n".join(lines) + "\n")
        print(f"wrote {out}/case3a.json, case3a.md")


if __name__ == "__main__":
    main()
