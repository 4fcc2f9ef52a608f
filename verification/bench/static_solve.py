"""Benchmark: full static Newton solves of case 3b refined, direct back end vs FEniCSx on 1 and 2 MPI ranks.

    python -m verification.bench.static_solve [--quick] [--grids 96x48,192x96,384x192] [--repeat 1]
                                              [--backends direct,fenicsx1,fenicsx2] [--full-newton] [--json FILE]

Every solve runs in its own process (``--worker``; FEniCSx on 2 ranks under ``mpirun -n 2``,
OMP_NUM_THREADS=1) so that its peak memory (ru_maxrss, per rank) is its own.  Printed: wall time
of the whole run (model, set-up, solve), of the solve alone, peak memory, Newton iterations, the
largest relative difference of the point-A displacements over all load steps from the direct
back end's and from the serial FEniCSx run's (parallel = serial to 1e-8), the fitted exponent of
solve time vs elements, and the factorizations of the tangent (the shared modified Newton,
formulation.algorithms.stepping.TangentReuse; ``--full-newton``: one every iteration, as before it,
in both back ends).  The FEniCSx set-up (mesh, per-cell data, DOF map, forms: each rank only its
own cells) is its own column; the direct back end's model build is timed apart.
``--write-fields`` also writes the partitioned XDMF.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from verification.bench import fitted_exponent, header, peak_rss_mb, write_json
from verification.solving import point_paths

SCENE = "verification/paper/scenes/case3b.toml"


def scene_of(nx, ny, load_steps=None):
    from formulation.physics.scene import load_scene

    over = {"mesh": {"nx": nx, "ny": ny}}
    if load_steps:
        over["analysis"] = {"load_steps": load_steps}
    return load_scene(SCENE, over)


def simulation(scene, backend, **options):
    """A Simulation of the scene without progress output (the fenicsx one on every rank of MPI.COMM_WORLD)."""
    from formulation.api import Simulation

    if backend != "direct":
        from mpi4py import MPI

        options["comm"] = MPI.COMM_WORLD
    return Simulation(scene, backend, progress=False, **options)


def warm_up(backend):
    """A 6 x 2 solve first: Numba compilation / loading the forms from the JIT cache stay out of the figures."""
    simulation(scene_of(6, 2, 1), backend).solve(raise_on_failure=False)


def full_newton():
    """Both back ends factor the tangent at every Newton iteration (TangentReuse disabled, this process only)."""
    from formulation.algorithms import stepping
    from formulation.fenicsx import static as fx_static
    from verification.direct import static as d_static

    def full(*args, **kwargs):
        return stepping.TangentReuse(enabled=False)

    d_static.TangentReuse = fx_static.TangentReuse = full


def worker(args):
    """One solve in this process (or on each rank); rank 0 writes the figures to args.result."""
    if args.full_newton:
        full_newton()
    nx, ny = (int(v) for v in args.grid.split("x"))
    scene = scene_of(nx, ny, args.load_steps)
    warm_up(args.worker)
    t0 = time.perf_counter()
    if args.worker == "direct":
        from verification.direct.model import build_model

        build_model(scene)  # time of the model alone (also the first part of every FEniCSx rank's set-up)
        t_model = time.perf_counter() - t0
        t0 = time.perf_counter()
        sol = simulation(scene, "direct").solve(raise_on_failure=False)
        ranks, rss = 1, [peak_rss_mb()]
        setup = 0.0
    else:
        t_model = 0.0  # FEniCSx builds its own problem from the scene (in its set-up time)
        sim = simulation(scene, "fenicsx", petsc_options=args.petsc_options)
        sol = sim.solve(raise_on_failure=False)
        if args.fields:
            sol.write(args.fields)
        ranks, rss = sim.comm.size, sim.comm.gather(peak_rss_mb())
        setup = sol.timing["setup"]
        if sim.rank != 0:
            return
    wall = time.perf_counter() - t0
    result, ok, solve = sol.result, sol.converged, sol.timing["total"]
    disp = point_paths(sol).tolist()
    out = {"backend": args.worker, "grid": [nx, ny], "elements": nx * ny, "ok": ok, "ranks": ranks,
           "wall": wall, "solve": solve, "setup": setup, "model_build": t_model, "peak_rss_mb": rss,
           "newton_iterations": result["solver"]["newton_iterations"], "factorizations": result["solver"].get("factorizations"),
           "load_factors": [s["load_factor"] for s in result["steps"]], "displacements": disp,
           "unknowns": result.get("unknowns"), "timing": result["timing"]}
    Path(args.result).write_text(json.dumps(out, default=float))


def mpirun(n):
    exe = shutil.which("mpirun") or shutil.which("mpiexec")
    if exe is None:
        raise RuntimeError("no mpirun")
    version = subprocess.run([exe, "--version"], capture_output=True, text=True).stdout
    return [exe, "-n", str(n), *(["--oversubscribe"] if "Open MPI" in version else [])]


def run_one(backend, grid, load_steps, petsc_options, fields=None, timeout=3600, full=False):
    """Run one worker process; its JSON figures."""
    env = dict(os.environ, OMP_NUM_THREADS="1", OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    with tempfile.TemporaryDirectory() as tmp:
        res = Path(tmp) / "r.json"
        cmd = [sys.executable, "-m", "verification.bench.static_solve", "--worker",
               "direct" if backend == "direct" else "fenicsx", "--grid", grid, "--result", str(res)]
        if load_steps:
            cmd += ["--load-steps", str(load_steps)]
        if petsc_options:
            cmd += ["--petsc-options=" + petsc_options]
        if fields:
            cmd += ["--fields", str(fields)]
        if full:
            cmd += ["--full-newton"]
        if backend == "fenicsx2":
            cmd = mpirun(2) + cmd
        proc = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=timeout)
        if proc.returncode or not res.exists():
            raise RuntimeError(f"{backend} {grid} failed:\n{proc.stdout[-2000:]}\n{proc.stderr[-4000:]}")
        return json.loads(res.read_text())


def max_rel_diff(a, b):
    """Largest relative difference of the output-point displacements over all steps (inf if the steps differ)."""
    if a["load_factors"] != b["load_factors"]:
        return float("inf")
    A, B = np.array(a["displacements"]), np.array(b["displacements"])
    return float(np.max(np.linalg.norm(A - B, axis=-1) / np.maximum(np.linalg.norm(A, axis=-1), 1e-300)))


def fmt(v):
    return f"{v:9.1e}" if v is not None else f"{'-':>9}"


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m verification.bench.static_solve", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="12 x 6 and 18 x 8, 3 load steps")
    ap.add_argument("--grids", default="96x48,192x96")
    ap.add_argument("--backends", default="direct,fenicsx1,fenicsx2")
    ap.add_argument("--load-steps", type=int, default=None, help="override the scene's 20")
    ap.add_argument("--repeat", type=int, default=1, help="best of N (wall time)")
    ap.add_argument("--petsc-options", default=None)
    ap.add_argument("--write-fields", default=None, help="directory: FEniCSx runs write their XDMF there")
    ap.add_argument("--full-newton", action="store_true", help="a factorization every Newton iteration (no TangentReuse)")
    ap.add_argument("--json", default=None)
    ap.add_argument("--worker", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--grid", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--result", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--fields", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        return worker(args)
    grids = ["12x6", "18x8"] if args.quick else args.grids.split(",")
    load_steps = 3 if args.quick and not args.load_steps else args.load_steps
    backends = args.backends.split(",")
    header(f"static solve, case 3b refined, exact curvature, {load_steps or 20} load steps, OMP_NUM_THREADS=1"
           + (f", PETSc options {args.petsc_options!r}" if args.petsc_options else "")
           + (", full Newton" if args.full_newton else ", modified Newton (TangentReuse)"))
    print(f"{'grid':>8} {'unknowns':>9} {'backend':>9} {'wall s':>8} {'solve s':>8} {'set-up':>7} {'model':>6} "
          f"{'peak MB/rank':>13} {'newton':>6} {'factor':>6} {'vs direct':>9} {'vs serial':>9}", flush=True)
    rows = []
    for grid in grids:
        got = {}
        for b in backends:
            fields = Path(args.write_fields) / f"{b}_{grid}" if args.write_fields and b != "direct" else None
            runs = [run_one(b, grid, load_steps, args.petsc_options, fields, full=args.full_newton) for _ in range(args.repeat)]
            r = min(runs, key=lambda x: x["solve"])
            got[b] = r
            r["vs_direct"] = max_rel_diff(got["direct"], r) if "direct" in got and b != "direct" else None
            r["vs_serial"] = max_rel_diff(got["fenicsx1"], r) if b == "fenicsx2" and "fenicsx1" in got else None
            n = sum((r["unknowns"] or {}).values()) if r["unknowns"] else None
            r["num_unknowns"] = n
            rows.append(r)
            print(f"{grid:>8} {n if n else '':>9} {b:>9} {r['wall']:8.2f} {r['solve']:8.2f} {r['setup']:7.2f} "
                  f"{r['model_build']:6.2f} {'/'.join(f'{m:.0f}' for m in r['peak_rss_mb']):>13} "
                  f"{sum(r['newton_iterations']):6d} {r['factorizations'] or 0:6d} {fmt(r['vs_direct'])} {fmt(r['vs_serial'])}"
                  + ("" if r["ok"] else "  (solve failed)"), flush=True)
        if "fenicsx2" in got and "fenicsx1" in got and got["fenicsx2"]["vs_serial"] is None:  # 2 ranks ran first
            got["fenicsx2"]["vs_serial"] = max_rel_diff(got["fenicsx1"], got["fenicsx2"])
            print(f"{grid:>8} fenicsx2 vs serial: {got['fenicsx2']['vs_serial']:.1e}", flush=True)
    exps, exps_it = {}, {}
    for b in backends:
        rs = [r for r in rows if r["backend"] == ("direct" if b == "direct" else "fenicsx") and
              (b == "direct" or r["ranks"] == int(b[-1]))]
        exps[b] = fitted_exponent([r["elements"] for r in rs], [r["solve"] for r in rs])
        exps_it[b] = fitted_exponent([r["elements"] for r in rs], [r["solve"] / sum(r["newton_iterations"]) for r in rs])
    print("fitted exponent of solve time vs elements: " + ", ".join(f"{b} {p:.2f}" for b, p in exps.items()))
    print("  per Newton iteration: " + ", ".join(f"{b} {p:.2f}" for b, p in exps_it.items()))
    print("(wall: the whole worker run; solve: load stepping + Newton; set-up: FEniCSx model + mesh + spaces + forms "
          "+ DOF map, each rank its own cells only; model: the direct back end's element data alone)")
    write_json(args.json, {"benchmark": "static_solve", "rows": rows, "exponent": exps, "exponent_per_iteration": exps_it})
    return rows


if __name__ == "__main__":
    main()
