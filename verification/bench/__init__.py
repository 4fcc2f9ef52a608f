"""Benchmarks: each prints its figures (and writes a JSON with ``--json``); none is a test.

    python -m verification.bench.case1             case 1 static solve with the direct back end, against the 0.5 s goal
    python -m verification.bench.kernels           element kernels (NumPy reference, Numba, Numba parallel) and assembly
    python -m verification.bench.assembly          residual + tangent assembly per element, both back ends
    python -m verification.bench.static_solve      full static solves of case 3b refined, direct / FEniCSx 1 and 2 ranks
    python -m verification.bench.compile           FFCx form compilation, cold and warm cache
    python -m verification.bench.compare_backends  both back ends on case 1, case 3b and case 4: compilation, wall time, agreement
    python -m verification.bench.orderings         MUMPS orderings (PORD, AMF, AMD, QAMD, PT-SCOTCH) on the plate tangents
    python -m verification.bench.exudyn_peer       Exudyn's ANCF thin plate vs the direct back end

The timing loop (``best_of``), the cost exponent (``fitted_exponent``), peak memory, the machine
line and the JSON writer are here, shared by all.  Every script has ``--quick`` (small sizes,
well under a minute; ``make bench`` runs these), and tests/verification/bench/test_bench.py runs
the quick modes to check what the benchmarks compare (the same answers), never their speed.
"""

from __future__ import annotations

import json
import os
import platform
import resource
import time
from pathlib import Path

import numpy as np


def best_of(fn, repeat, budget=30.0):
    """(best wall seconds, the return value of that fastest run, runs) of fn() over up to ``repeat``
    runs (fewer once they have taken ``budget`` s); the one timing loop of the benchmarks."""
    best, out, runs, spent = float("inf"), None, 0, 0.0
    for _ in range(max(1, repeat)):
        t0 = time.perf_counter()
        value = fn()
        wall = time.perf_counter() - t0
        runs, spent = runs + 1, spent + wall
        if wall < best:
            best, out = wall, value
        if spent > budget:
            break
    return best, out, runs


def fitted_exponent(sizes, costs):
    """p of cost ~ size^p, least squares in log-log (nan with fewer than two sizes)."""
    sizes, costs = np.asarray(sizes, float), np.asarray(costs, float)
    if len(sizes) < 2:
        return float("nan")
    return float(np.polyfit(np.log(sizes), np.log(costs), 1)[0])


def peak_rss_mb():
    """Peak resident set size of this process, MB (Linux ru_maxrss is in kB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def machine():
    """Machine, cores and the load average (others may run CPU jobs: read the figures against it)."""
    return {"machine": platform.processor() or platform.machine(), "cores": os.cpu_count(),
            "python": platform.python_version(), "load_average": list(os.getloadavg())}


def header(title):
    m = machine()
    print(f"{title}\nmachine: {m['machine']}, {m['cores']} cores, Python {m['python']}, "
          f"load average {' '.join(f'{x:.2f}' for x in m['load_average'])}", flush=True)


def write_json(path, data):
    if path:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        Path(path).write_text(json.dumps(dict(data, machine_at_end=machine()), indent=1, default=float))
