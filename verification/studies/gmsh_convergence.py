"""Mesh convergence on gmsh meshes: case 3a with the patch moved off every uniform grid.

The case 3a plate (verification/paper/scenes/case3a.toml) with its piezo patch moved to
x in [0.13, 0.27], y in [0.11, 0.29], meshed by gmsh at target size h and refined by
splitting every element 2^k x 2^k (nested meshes), solved by the direct back end.  Prints the
transverse deflection of the free corner (0.6, 0.4) per mesh, the differences between
successive meshes, the observed order p = log2(d_k-1 / d_k) (Richardson) and the
extrapolated value.

    .venv/bin/python -m verification.studies.stability.gmsh_convergence [--size 0.05] [--levels 3] [--load-steps 1]
"""

from __future__ import annotations

import argparse
import copy
import math
import time
import tomllib

from formulation.physics.scene import parse_scene
from meshes.gmsh_mesh import gmsh_mesh
from verification.direct.model import build_model
from verification.direct.post import point_displacement
from verification.direct.static import solve_static
from verification.paper import SCENES

SCENE = SCENES / "case3a.toml"
PATCH_X, PATCH_Y = [0.13, 0.27], [0.11, 0.29]
CORNER = (0.6, 0.4)


def moved_patch_scene(size, load_steps=1, tolerance=1e-12, **mesh):
    """Case 3a with the patch at x in [0.13, 0.27], y in [0.11, 0.29] on a gmsh mesh of target size."""
    with open(SCENE, "rb") as fh:
        data = tomllib.load(fh)
    data = copy.deepcopy(data)
    data["patches"][0].update(x=PATCH_X, y=PATCH_Y)
    data["mesh"] = {"mesher": "gmsh", "size": size, **mesh}
    data["analysis"].update(load_steps=load_steps, tolerance=tolerance)
    return parse_scene(data, SCENE)


def corner_deflections(size=0.05, levels=3, load_steps=1, progress=False):
    """[(refine, elements, nodes, largest element side, w at the corner, seconds)] for refine = 1, 2, 4, ..."""
    scene = moved_patch_scene(size, load_steps)
    rows = []
    for k in range(levels):
        refine = 2**k
        t0 = time.perf_counter()
        mesh = gmsh_mesh(scene, refine=refine)
        model = build_model(scene, mesh=mesh)
        res = solve_static(scene, model, progress=progress)
        q, _ = res.system.split(res.u)
        w = float(point_displacement(model, q, CORNER)[2])
        rows.append((refine, mesh.num_elements, mesh.num_nodes, float(max(mesh.l.max(), mesh.w.max())), w,
                     time.perf_counter() - t0))
    return rows


def richardson(values, ratio=2.0):
    """Observed order from the last three values and the extrapolated limit."""
    d1, d2 = values[-2] - values[-3], values[-1] - values[-2]
    p = math.log(abs(d1 / d2)) / math.log(ratio)
    return p, values[-1] + d2 / (ratio**p - 1.0)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=float, default=0.05, help="target element size of the coarsest mesh (m)")
    ap.add_argument("--levels", type=int, default=3, help="number of meshes (refine 1, 2, 4, ...)")
    ap.add_argument("--load-steps", type=int, default=1, help="load steps to 400 V (the result does not depend on it)")
    args = ap.parse_args(argv)
    rows = corner_deflections(args.size, args.levels, args.load_steps)
    print(f"case 3a, patch x in {PATCH_X}, y in {PATCH_Y}, 400 V; gmsh target size {args.size:g} m, nested refinement")
    print(f"{'refine':>6s} {'elements':>8s} {'nodes':>6s} {'max side/m':>10s} {'w(0.6,0.4)/m':>16s} {'difference/m':>13s} "
          f"{'ratio':>6s} {'seconds':>8s}")
    prev = prev_d = None
    for refine, ne, nn, h, w, t in rows:
        d = None if prev is None else w - prev
        ratio = "" if prev_d is None else f"{prev_d / d:6.3f}"
        print(f"{refine:6d} {ne:8d} {nn:6d} {h:10.4f} {w:16.9e} {'' if d is None else f'{d:13.3e}':>13s} {ratio:>6s} {t:8.2f}")
        prev, prev_d = w, d
    if len(rows) >= 3:
        p, w_inf = richardson([r[4] for r in rows])
        print(f"observed order (Richardson, last three meshes): p = {p:.3f}; extrapolated w = {w_inf:.9e} m")


if __name__ == "__main__":
    main()
