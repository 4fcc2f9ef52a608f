"""Benchmark: Exudyn's ANCF thin plate (ObjectANCFThinPlate, static solver) vs the direct back end, same meshes.

    python -m verification.bench.exudyn_peer [--quick] [--grids 48x1,64x16] [--load-steps 10] [--repeat 1] [--json FILE]

Case 1 (steel cantilever, two 15 N tip forces, Gauss 5 x 5) meshed nx x ny, the same number of load
steps in both; Exudyn's Newton tolerance as in verification.peers.exudyn (relative 1e-10), the direct
back end's the scene's (energy norm 1e-16, i.e. to round-off).  Wall time of the static solves
(model set-up included in both, the direct back end's Numba compilation excluded by a warm-up), the
ratio, and the relative difference of the tip displacement (discretisation level: the curvature
measures differ).
"""

from __future__ import annotations

import argparse

import numpy as np

from verification.bench import best_of, header, write_json

SCENE = "verification/paper/scenes/case1.toml"


def scene_of(nx, ny, load_steps):
    from formulation.physics.scene import load_scene

    return load_scene(SCENE, {"mesh": {"nx": nx, "ny": ny}, "analysis": {"load_steps": load_steps}})


def direct_tip(scene):
    """(tip displacement (3,), Newton iterations) of the direct back end."""
    from verification.solving import newton_iterations, timed_solve

    sol, _ = timed_solve(scene)
    return sol.points["tip"], newton_iterations(sol)


def main(argv=None):
    from verification.peers import exudyn as peer_exudyn

    ap = argparse.ArgumentParser(prog="python -m verification.bench.exudyn_peer", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="8 x 1 and 8 x 2, 2 load steps")
    ap.add_argument("--grids", default="48x1,64x16")
    ap.add_argument("--load-steps", type=int, default=10)
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    if not peer_exudyn.available():
        print("exudyn is not installed (pip install exudyn)")
        return []
    grids = ["8x1", "8x2"] if args.quick else args.grids.split(",")
    steps = 2 if args.quick else args.load_steps
    header(f"Exudyn ObjectANCFThinPlate vs direct back end, case 1, {steps} load steps")
    direct_tip(scene_of(2, 1, 1))  # Numba warm-up
    print(f"{'grid':>7} {'exudyn s':>9} {'direct s':>9} {'ratio':>7} {'direct newton':>13} {'tip u_z exudyn':>14} "
          f"{'direct':>10} {'rel diff':>9}", flush=True)
    rows = []
    for grid in grids:
        nx, ny = (int(v) for v in grid.split("x"))
        scene = scene_of(nx, ny, steps)
        t_ex, (out, _), n1 = best_of(lambda s=scene: peer_exudyn.solve_static_exudyn(s), args.repeat, budget=1.0)
        t_d, (tip, its), n2 = best_of(lambda s=scene: direct_tip(s), args.repeat)
        tip_ex = np.asarray(out[scene.outputs[0].name])
        rel = float(np.linalg.norm(tip_ex - tip) / np.linalg.norm(tip))
        rows.append({"grid": [nx, ny], "elements": nx * ny, "load_steps": steps, "exudyn": t_ex, "direct": t_d,
                     "ratio": t_ex / t_d, "direct_newton": its, "tip_exudyn": tip_ex.tolist(), "tip_direct": tip.tolist(),
                     "tip_rel_diff": rel, "runs": min(n1, n2)})
        print(f"{grid:>7} {t_ex:9.3f} {t_d:9.3f} {t_ex / t_d:7.1f} {its:13d} {tip_ex[2]:14.6f} {tip[2]:10.6f} {rel:9.1e}",
              flush=True)
    print("(ratio = Exudyn / direct wall time; goal: >= 10)")
    write_json(args.json, {"benchmark": "exudyn_peer", "rows": rows})
    return rows


if __name__ == "__main__":
    main()
