"""The paper's examples (DIGEST secs. 3.1-3.4): one module per case, its scene file in ``scenes/``.

    case1   convergence of the curvature forms vs ABAQUS (Fig. 4)
    case2   corner force sweep, linear against exact curvature (Fig. 7)
    case3a  piezo on two elements, Tables 1-2: numbering readings, conventions, stacks
    case3b  two-sided actuators, 0-1000 V (Fig. 10)
    case3c  segmented patches at 500 V, the deformed plate (Fig. 12)
    case4   dynamics under a corner force, sensor voltages (Figs. 13-14)

Each runs as ``python -m verification.paper.caseN [--out DIR]``; the figures share
:mod:`verification.paper.plotting`, the figure cases 2, 3b and 3c their command line
(:func:`figure_main`).
"""

import argparse
from pathlib import Path

import numpy as np

from formulation.results import write_json
from verification.direct.run import run_direct

#: the paper's scene files, each with its assumptions written beside the numbers they affect
SCENES = Path(__file__).parent / "scenes"


def solve(scene):
    """The direct back end's result dict of a scene (no progress output); RuntimeError if it fails."""
    result, ok = run_direct(scene, progress=False)
    if not ok:
        raise RuntimeError(f"{scene.title}: {result['solver']['message']}")
    return result


def load_curve(result, point=0, component=2):
    """(load factors, displacement component of output point ``point``) over the converged load steps."""
    lam = np.array([s["load_factor"] for s in result["steps"]])
    u = np.array([s["points"][point]["displacement"][component] for s in result["steps"]])
    return lam, u


def mesh_arg(text):
    """"NXxNY" -> (nx, ny)."""
    nx, ny = (int(v) for v in text.lower().split("x"))
    return nx, ny


def figure_main(argv, name, doc, run, plot, png, lines, saved=None):
    """The command line of a figure case, ``python -m verification.paper.NAME [--mesh NXxNY] [--out DIR]``:
    ``data = run(mesh=...)``, prints ``lines(data)``; with --out writes ``plot(data, DIR/png)`` and
    DIR/NAME.json (``saved(data)``, default all of it).  Returns data."""
    ap = argparse.ArgumentParser(prog=f"python -m verification.paper.{name}", description=doc.splitlines()[0])
    ap.add_argument("--mesh", type=mesh_arg, default=None, help="NXxNY (default: the scene's)")
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    data = run(mesh=args.mesh)
    print("\n".join(lines(data)))
    if args.out:
        out = Path(args.out)
        plot(data, out / png)
        write_json(out / f"{name}.json", saved(data) if saved else data)
        print(f"wrote {out}/{png}, {name}.json")
    return data
