"""Benchmark: element kernels (NumPy reference vs Numba) and the full residual + tangent assembly.

    python -m verification.bench.kernels [--quick] [--repeat 5] [--sizes 48,288,1152,10080]
                                         [--kernels numpy,numba,numba-parallel] [--json FILE]

On the case 4 plate (fully covered piezo laminate, one sensor voltage per element, exact
curvature, 5 x 5 Gauss points) meshed nx x ny for each size, at a random deformed state: prints
the best-of-N time of ``element_kernels`` (residual + tangent) per element and of
``System.residual`` (kernels + sparse assembly) per call, and the largest relative difference of
each kernel's energy, force and tangent from the first kernel's (round-off: the timings compare
the same numbers).  A benchmark, not a test.
"""

from __future__ import annotations

import argparse
import os
from functools import partial

import numpy as np

from formulation.physics.scene import load_scene
from verification.bench import best_of, header, write_json
from verification.direct import kernels_numba
from verification.direct.model import System, build_model, element_kernels

SCENE = "verification/paper/scenes/case4.toml"
GRIDS = {48: (8, 6), 96: (12, 8), 288: (24, 12), 1152: (48, 24), 10080: (120, 84)}


def state(system, model, seed=0):
    """The reference configuration perturbed by 1e-3 (coordinates) and 10 V (sensor voltages)."""
    rng = np.random.default_rng(seed)
    u = system.initial()
    u[: system.nf] += 1e-3 * rng.standard_normal(system.nf)
    u[system.nf:] = 10.0 * rng.standard_normal(model.num_phi)
    return u


def difference(ref, out):
    """Largest relative difference of (energy, force, tangent) from the reference kernel's."""
    return max(float(np.abs(b - a).max() / np.abs(a).max()) for a, b in zip(ref, out, strict=True))


def measure(size, kernels, repeat, curvature):
    """One row per kernel at one mesh size."""
    nx, ny = GRIDS.get(size, (size, 1))
    scene = load_scene(SCENE, {"mesh": {"nx": nx, "ny": ny}, "analysis": {"curvature": curvature}})
    model = build_model(scene)
    system = System(model, reduced=True)
    u = state(system, model)
    qe, phie = system.element_state(u)
    E = model.mesh.num_elements
    rows, ref = [], None
    for kern in kernels:
        os.environ["ANCF_KERNEL"] = kern
        out = element_kernels(model, qe, phie, 1.0)  # compile / warm up, and the numbers compared
        ref = out if ref is None else ref
        tk, _, nk = best_of(partial(element_kernels, model, qe, phie, 1.0), repeat, budget=20.0)
        tr, _, nr = best_of(partial(system.residual, u, 1.0), repeat, budget=20.0)
        rows.append({"elements": E, "kernel": kern, "kernels": tk, "residual": tr, "runs": min(nk, nr),
                     "rel_diff": difference(ref, out)})
    os.environ.pop("ANCF_KERNEL", None)
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m verification.bench.kernels", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="48, 288 and 1152 elements, best of 3")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--sizes", default="48,288,1152,10080")
    ap.add_argument("--kernels", default="numpy,numba" + (",numba-parallel" if os.cpu_count() > 1 else ""))
    ap.add_argument("--curvature", default="exact")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    sizes = [48, 288, 1152] if args.quick else [int(s) for s in args.sizes.split(",")]
    repeat = 3 if args.quick else args.repeat
    header(f"element kernels, case 4 plate, {args.curvature} curvature, 5 x 5 Gauss points (kernels: {', '.join(kernels_numba.CHOICES)})")
    print(f"{'E':>6} {'kernel':>15} {'kernels ms':>11} {'us/elem':>8} {'residual ms':>12} {'us/elem':>8}  runs  {'vs first':>8}",
          flush=True)
    rows = []
    for size in sizes:
        for r in measure(size, args.kernels.split(","), repeat, args.curvature):
            rows.append(r)
            E, tk, tr = r["elements"], r["kernels"], r["residual"]
            print(f"{E:6d} {r['kernel']:>15} {1e3 * tk:11.2f} {1e6 * tk / E:8.1f} {1e3 * tr:12.2f} {1e6 * tr / E:8.1f}  "
                  f"{r['runs']:4d}  {r['rel_diff']:8.1e}", flush=True)
    print("(vs first: largest relative difference of energy, force and tangent from the first kernel's)")
    write_json(args.json, {"benchmark": "kernels", "rows": rows})
    return rows


if __name__ == "__main__":
    main()
