"""The paper's examples (DIGEST secs. 3.1-3.4): one module per case, its scene file in ``scenes/``.

    case1   convergence of the curvature forms vs ABAQUS (Fig. 4)
    case2   corner force sweep, linear against exact curvature (Fig. 7)
    case3a  piezo on two elements, Tables 1-2: numbering readings, conventions, stacks
    case3b  two-sided actuators, 0-1000 V (Fig. 10)
    case3c  segmented patches at 500 V, the deformed plate (Fig. 12)
    case4   dynamics under a corner force, sensor voltages (Figs. 13-14)

The cases run the product, the FEniCSx back end (:data:`PRODUCT`); each number they report has the direct
back end's value of the same scene beside it, the cross-check (:data:`CROSS_CHECK`, :func:`with_cross_check`:
both and their largest relative difference, expected at round-off).

Each runs as ``python -m verification.paper.caseN [--out DIR]``; the figures share
:mod:`verification.paper.plotting`, the figure cases 2, 3b and 3c their command line
(:func:`figure_main`).
"""

import argparse
from pathlib import Path

from formulation.api import Simulation
from formulation.results import write_json
from verification.solving import relative_difference, timed_solve

#: the paper's scene files, each with its assumptions written beside the numbers they affect
SCENES = Path(__file__).parent / "scenes"

#: the back end whose numbers the cases report, and the one that cross-checks them
PRODUCT, CROSS_CHECK = "fenicsx", "direct"


def solve(scene, backend=PRODUCT):
    """The Solution of a scene (no progress output), the product's unless ``backend`` says otherwise;
    RuntimeError if it fails."""
    return timed_solve(scene, backend)[0]


def simulations(scene):
    """{back end: Simulation} of one scene, the product first, then the cross-check (set both alike)."""
    return {backend: Simulation(scene, backend, progress=False) for backend in (PRODUCT, CROSS_CHECK)}


def with_cross_check(numbers, reference):
    """The product's ``numbers`` (a dict of numbers and lists) with the cross-check's values of the same keys
    beside them: {**numbers, "direct": reference, "difference": {key: max |product - direct| / max |direct|}}."""
    difference = {key: relative_difference(numbers[key], value) for key, value in reference.items()}
    return {**numbers, CROSS_CHECK: reference, "difference": difference}


def cross_check_line(data, names):
    """One line of a case's table: the largest relative difference of each quantity from the cross-check."""
    parts = [f"{name} {data['difference'][key]:.1e}" for key, name in names.items()]
    return f"cross-check, {PRODUCT} against the {CROSS_CHECK} back end (largest relative difference): " + ", ".join(parts)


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
