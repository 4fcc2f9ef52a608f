"""Benchmark: case 1 (48 elements, exact curvature, full load) with the direct back end.

    python -m verification.bench.case1 [--quick] [--repeat 3] [--curvature exact] [--json FILE]

Prints the wall time of the static solve (best of --repeat runs, after a 2-element warm-up that
keeps the Numba compilation or cache load out), split into assembly and linear solves, the Newton
iterations, the cost of one residual + tangent assembly (best of 10), the goal (0.5 s for the
solve on the 2-core reference machine) and the tip deflection beside ABAQUS's.  A benchmark, not
a test: it prints, it does not fail.
"""

from __future__ import annotations

import argparse

from formulation.physics.scene import load_scene
from verification.bench import best_of, header, write_json
from verification.direct.model import System, build_model
from verification.direct.static import solve_static
from verification.paper.case1 import ABAQUS_TIP, SCENE

GOAL_S = 0.5


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m verification.bench.case1", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="one solve")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--curvature", default="exact")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    repeat = 1 if args.quick else args.repeat
    scene = load_scene(SCENE, {"analysis": {"curvature": args.curvature}})
    header(f"case 1, {scene.mesh.nx} x {scene.mesh.ny} elements, {args.curvature} curvature, {scene.analysis.load_steps} "
           f"load steps, {scene.analysis.quadrature}x{scene.analysis.quadrature} Gauss points")
    solve_static(load_scene(SCENE, {"mesh": {"nx": 2}, "analysis": {"curvature": args.curvature, "load_steps": 1}}),
                 progress=False)  # warm-up
    wall, res, runs = best_of(lambda: solve_static(scene, progress=False), repeat)
    system = System(build_model(scene))
    u = res.u
    per_assembly, _, _ = best_of(lambda: system.residual(u, 1.0), 10)
    E = scene.mesh.nx * scene.mesh.ny
    uz = system.split(u)[0].reshape(-1, 9)[-1, 2]
    print(f"  solve wall time (best of {runs}): {wall:.3f} s   goal: {GOAL_S} s   {'met' if wall <= GOAL_S else 'NOT met'}")
    print(f"  assembly {res.timing['assembly']:.3f} s, linear solves {res.timing['linear_solve']:.3f} s, "
          f"Newton iterations {sum(res.iterations)}")
    print(f"  one residual + tangent assembly: {1e3 * per_assembly:.2f} ms ({1e6 * per_assembly / E:.0f} us per element)")
    print(f"  tip u_z = {uz:.6f} m (ABAQUS {ABAQUS_TIP} m)")
    row = {"benchmark": "case1", "elements": E, "curvature": args.curvature, "solve": wall, "runs": runs,
           "assembly": res.timing["assembly"], "linear_solve": res.timing["linear_solve"], "newton_iterations": sum(res.iterations),
           "residual_tangent": per_assembly, "tip_uz": float(uz), "abaqus_tip": ABAQUS_TIP}
    write_json(args.json, row)
    return row


if __name__ == "__main__":
    main()
