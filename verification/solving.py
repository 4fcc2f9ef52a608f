"""How the verification package solves a scene: through formulation.api, as every user does.

    solution, seconds = timed_solve(scene, "direct")            # one scene, one back end
    for solution, seconds in sweep(scene, [{"patches.piezo.top.voltage": V} for V in volts]):
        ...                                                     # one Simulation, set to each value in turn

Nothing here prints progress; a solve that stops early raises RuntimeError (its message) unless told otherwise.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping

import numpy as np

from formulation.api import Simulation


def converged(solution, must_converge=True):
    """The Solution itself; RuntimeError with its message if it stopped early and ``must_converge``."""
    if must_converge and not solution.converged:
        raise RuntimeError(f"{solution.scene.title} [{solution.backend}]: {solution.message}")
    return solution


def timed_solve(scene, backend="direct", must_converge=True):
    """(Solution, wall seconds) of one scene in one back end, building the Simulation included."""
    t0 = time.perf_counter()
    solution = Simulation(scene, backend, progress=False).solve(raise_on_failure=False)
    return converged(solution, must_converge), time.perf_counter() - t0


def sweep(scene, changes, backend="direct", must_converge=True):
    """[(Solution, wall seconds)] of one Simulation of ``scene`` set to each entry of ``changes`` in turn (a dict of
    key paths and values for Simulation.set; empty: the scene as it is).  The first wall time includes building
    the Simulation, every later one its set (what a new value rebuilds)."""
    t0 = time.perf_counter()
    simulation = Simulation(scene, backend, progress=False)
    out = []
    for change in changes:
        if change:
            simulation.set(change)
        out.append((converged(simulation.solve(raise_on_failure=False), must_converge), time.perf_counter() - t0))
        t0 = time.perf_counter()
    return out


def first_point(solution):
    """The final displacement (3,) of the scene's first output point."""
    return solution.points[solution.scene.outputs[0].name]


def point_paths(solution):
    """The output points' displacements at every converged load step of a static solve: (steps, points, 3)."""
    names = [p.name for p in solution.scene.outputs]
    return np.stack([np.stack([solution.load_curve(name, c)[1] for c in range(3)], axis=-1) for name in names], axis=1)


def newton_iterations(solution):
    """Newton iterations of the whole solve (every load or time step)."""
    return sum(solution.result["solver"]["newton_iterations"])


def relative_difference(a, b):
    """max |a - b| / max |b| of two arrays of the same shape (any shape), or of two dicts of them with the same
    keys (over all their entries); inf if the shapes or keys differ: the cross-checks' measure."""
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        if list(a) != list(b) or any(np.shape(a[k]) != np.shape(b[k]) for k in a):
            return math.inf
        a, b = _entries(a), _entries(b)
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape:
        return math.inf
    if not a.size:
        return 0.0
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-300))


def _entries(arrays):
    """Every entry of a dict of arrays, in one flat array."""
    return np.concatenate([np.ravel(v) for v in arrays.values()] or [np.zeros(0)])
