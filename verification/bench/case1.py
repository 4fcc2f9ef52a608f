"""Benchmark: case 1 (48 elements, exact curvature, full load) with the direct back end.

    python -m verification.bench.case1 [--repeat 3]

Prints the wall time of the static solve (best of --repeat runs), split into assembly and linear
solves, the Newton iterations, the cost of one residual + tangent assembly, and the goal (0.5 s
for the solve on the 2-core reference machine).  A benchmark, not a test: it prints, it does not fail.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

from formulation.physics.scene import load_scene
from verification.direct.model import System, build_model
from verification.direct.static import solve_static
from verification.paper.case1 import SCENE

GOAL_S = 0.5


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m verification.bench.case1")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--curvature", default="exact")
    args = ap.parse_args(argv)
    scene = load_scene(SCENE, {"analysis": {"curvature": args.curvature}})
    runs = []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        res = solve_static(scene, progress=False)
        runs.append((time.perf_counter() - t0, res))
    wall, res = min(runs, key=lambda r: r[0])
    system = System(build_model(scene))
    u = res.u
    t0 = time.perf_counter()
    n = 10
    for _ in range(n):
        system.residual(u, 1.0)
    per_assembly = (time.perf_counter() - t0) / n
    uz = system.split(u)[0].reshape(-1, 9)[-1, 2]
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    print(f"case 1, 48 x 1 elements, {args.curvature} curvature, {scene.analysis.load_steps} load steps, "
          f"{scene.analysis.quadrature}x{scene.analysis.quadrature} Gauss points")
    print(f"  solve wall time (best of {args.repeat}): {wall:.3f} s   goal: {GOAL_S} s   "
          f"{'met' if wall <= GOAL_S else 'NOT met'}")
    print(f"  assembly {res.timing['assembly']:.3f} s, linear solves {res.timing['linear_solve']:.3f} s, "
          f"Newton iterations {sum(res.iterations)}")
    print(f"  one residual + tangent assembly: {1e3 * per_assembly:.2f} ms ({1e6 * per_assembly / 48:.0f} us per element)")
    print(f"  tip u_z = {uz:.6f} m (ABAQUS -0.2868 m)")


if __name__ == "__main__":
    main()
