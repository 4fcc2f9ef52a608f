"""Benchmark: a sweep of case 1's tip force, point by point: the Python API against the command line.

    python -m verification.bench.sweep [--quick] [--points 5] [--backend fenicsx] [--cold] [--json FILE]

The command line pays a process per point (interpreter, imports, mesh, spaces, forms from the JIT cache,
solve, files); the API builds once (``Simulation``) and then only solves after ``set``.  Printed per point:
wall time and peak resident memory of each way (the CLI's of its process, ``os.wait4``; the API's process's
peak after the point), and the first point against the later ones.  ``--cold`` gives the API's process a new,
empty FEniCSx JIT cache, as a user's first run has (the forms are compiled: minutes).  A benchmark, not a test:
it prints, it does not fail.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from verification.bench import header, write_json
from verification.paper.case1 import SCENE

REPO = Path(__file__).resolve().parents[2]

API_SWEEP = """
import json, resource, sys, time
from formulation import Simulation
start = float(sys.argv[1])
sim = Simulation(sys.argv[2], backend=sys.argv[3], progress=False)
for k, F in enumerate(json.loads(sys.argv[4])):
    t = time.perf_counter()
    sim.set({"loads.point[0].force": [0, 0, F], "loads.point[1].force": [0, 0, F]})
    uh = sim.solve()
    wall = time.time() - start if k == 0 else time.perf_counter() - t
    print(json.dumps({"force": F, "wall": wall, "rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                      "tip_uz": float(uh.points["tip"][2]), "compiled": uh.timing["compiled_forms"],
                      "meshes": uh.timing["meshes_built"]}), flush=True)
"""


def _env(cold_cache=None):
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "PYTHONPATH": str(REPO)}
    if cold_cache:
        env["XDG_CACHE_HOME"] = cold_cache  # FEniCSx's JIT cache lives under it
    return env


def cli_point(force, backend, tmp):
    """(wall s, peak RSS MB, tip uz) of one command-line run of case 1 with both tip forces at ``force``."""
    text = Path(SCENE).read_text().replace("force = [0.0, 0.0, -15.0]", f"force = [0.0, 0.0, {force!r}]")
    scene = Path(tmp) / f"point{force}.toml"
    scene.write_text(text)
    out = Path(tmp) / f"out{force}"
    t0 = time.time()
    proc = subprocess.Popen([sys.executable, "-m", "formulation.cli", "run", str(scene), "--quiet", "--backend", backend,
                             "--out", str(out)], cwd=REPO, env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.time() - t0
    if os.waitstatus_to_exitcode(status) != 0:
        raise RuntimeError(f"CLI point {force}: {proc.stderr.read().decode()[-500:]}")
    tip = json.loads((out / "result.json").read_text())["steps"][-1]["points"][0]["displacement"][2]
    return wall, usage.ru_maxrss / 1024, tip


def api_points(forces, backend, cold_cache=None):
    """One dict per point of the API's sweep (its own process)."""
    proc = subprocess.run([sys.executable, "-c", API_SWEEP, repr(time.time()), str(SCENE), backend, json.dumps(forces)],
                          cwd=REPO, env=_env(cold_cache), capture_output=True, text=True, timeout=3600)
    if proc.returncode:
        raise RuntimeError(f"API sweep: {proc.stderr[-500:]}")
    return [json.loads(line) for line in proc.stdout.splitlines()]


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m verification.bench.sweep", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="3 points")
    ap.add_argument("--points", type=int, default=5)
    ap.add_argument("--backend", default="fenicsx", choices=("fenicsx", "direct"))
    ap.add_argument("--cold", action="store_true", help="the API process starts with an empty JIT cache")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    n = 3 if args.quick else args.points
    forces = [-15.0 + 4.0 * k for k in range(n)]
    header(f"case 1 sweep of the tip force, {n} points, {args.backend} back end: API (one Simulation) against the CLI")
    with tempfile.TemporaryDirectory() as tmp:
        api = api_points(forces, args.backend, cold_cache=str(Path(tmp) / "cache") if args.cold else None)
        cli = [cli_point(F, args.backend, tmp) for F in forces]
    print(f"  {'force N':>8s} {'CLI s':>7s} {'CLI MB':>7s} {'API s':>7s} {'API MB':>7s}  {'|uz API - CLI|':>14s}  built")
    for (wall, rss, tip), a in zip(cli, api, strict=True):
        built = f"{a['meshes']} mesh, {len(a['compiled'])} form(s)"
        print(f"  {a['force']:8.1f} {wall:7.2f} {rss:7.0f} {a['wall']:7.2f} {a['rss_mb']:7.0f}  {abs(a['tip_uz'] - tip):14.2e}  {built}")
    later = sorted(a["wall"] for a in api[1:])
    median = later[len(later) // 2]
    total_cli, total_api = sum(c[0] for c in cli), sum(a["wall"] for a in api)
    print(f"  sweep: CLI {total_cli:.2f} s, API {total_api:.2f} s ({total_cli / total_api:.1f}x); API first point "
          f"{api[0]['wall']:.2f} s (from process start{', cold JIT cache' if args.cold else ''}), later {min(later):.2f}-"
          f"{max(later):.2f} s: the first is {api[0]['wall'] / median:.1f}x the median later one")
    row = {"benchmark": "sweep", "backend": args.backend, "cold": args.cold, "forces": forces, "cli": cli, "api": api,
           "cli_total": total_cli, "api_total": total_api}
    write_json(args.json, row)
    return row


if __name__ == "__main__":
    main()
