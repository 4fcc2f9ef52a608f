"""Benchmark: element kernels (NumPy reference vs Numba) and the full residual + tangent assembly.

    python -m verification.bench.kernels [--repeat 5] [--sizes 48,288,1152,10080] [--kernels numpy,numba]

On the case 4 plate (fully covered piezo laminate, one sensor voltage per element, exact
curvature, 5 x 5 Gauss points) meshed nx x ny for each size, at a random deformed state: prints
the best-of-N time of ``element_kernels`` (residual + tangent) per element and of
``System.residual`` (kernels + sparse assembly) per call.  A benchmark, not a test.
"""

from __future__ import annotations

import argparse
import os
import time
from functools import partial

import numpy as np

from formulation.physics.scene import load_scene
from verification.direct import kernels_numba
from verification.direct.model import System, build_model, element_kernels

SCENE = "verification/paper/scenes/case4.toml"
GRIDS = {48: (8, 6), 96: (12, 8), 288: (24, 12), 1152: (48, 24), 10080: (120, 84)}


def best(fn, repeat, budget=20.0):
    """Best wall time of fn() over up to ``repeat`` runs (fewer when they exceed ``budget`` s)."""
    times, spent = [], 0.0
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
        spent += times[-1]
        if spent > budget:
            break
    return min(times), len(times)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m verification.bench.kernels")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--sizes", default="48,288,1152,10080")
    ap.add_argument("--kernels", default="numpy,numba" + (",numba-parallel" if os.cpu_count() > 1 else ""))
    ap.add_argument("--curvature", default="exact")
    args = ap.parse_args(argv)
    print(f"{'E':>6} {'kernel':>15} {'kernels ms':>11} {'us/elem':>8} {'residual ms':>12} {'us/elem':>8}  runs")
    for size in (int(s) for s in args.sizes.split(",")):
        nx, ny = GRIDS.get(size, (size, 1))
        scene = load_scene(SCENE, {"mesh": {"nx": nx, "ny": ny}, "analysis": {"curvature": args.curvature}})
        model = build_model(scene)
        system = System(model, reduced=True)
        rng = np.random.default_rng(0)
        u = system.initial()
        u[: system.nf] += 1e-3 * rng.standard_normal(system.nf)
        u[system.nf:] = 10.0 * rng.standard_normal(model.num_phi)
        qe, phie = system.element_state(u)
        E = model.mesh.num_elements
        for kern in args.kernels.split(","):
            os.environ["ANCF_KERNEL"] = kern
            element_kernels(model, qe, phie, 1.0)  # compile / warm up
            tk, nk = best(partial(element_kernels, model, qe, phie, 1.0), args.repeat)
            tr, nr = best(partial(system.residual, u, 1.0), args.repeat)
            print(f"{E:6d} {kern:>15} {1e3 * tk:11.2f} {1e6 * tk / E:8.1f} {1e3 * tr:12.2f} {1e6 * tr / E:8.1f}  {min(nk, nr)}",
                  flush=True)
    os.environ.pop("ANCF_KERNEL", None)
    print(f"(kernels: {', '.join(kernels_numba.CHOICES)}; load average {os.getloadavg()[0]:.2f})")


if __name__ == "__main__":
    main()
