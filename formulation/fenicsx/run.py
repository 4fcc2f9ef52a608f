"""Run a scene (static or dynamic) with the FEniCSx back end and produce the common result dict (and field files)."""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

from mpi4py import MPI

from formulation.fenicsx import fem_compat as fc
from formulation.fenicsx.dynamic import DynamicError, solve_dynamic
from formulation.fenicsx.dynamic_problem import DynamicProblem, dynamic_result_of, write_dynamic_fields
from formulation.fenicsx.output import write_static_fields
from formulation.fenicsx.problem import PlateProblem
from formulation.fenicsx.static import FenicsxSolveError, solve_static
from formulation.physics.scene import SceneError
from formulation.results import history_table, static_result_dict, step_entry, write_csv, write_json


def parse_petsc_options(text):
    """'-ksp_type gmres -pc_type ilu -snes_monitor' -> {"ksp_type": "gmres", "pc_type": "ilu", "snes_monitor": ""}."""
    out, key = {}, None
    for tok in (text or "").split():
        is_value = key is not None and not (tok.startswith("-") and not _is_number(tok))
        if is_value:
            out[key], key = tok, None
            continue
        if not tok.startswith("-") or len(tok) < 2:
            raise SceneError(f"--petsc-options: expected an option name starting with '-', got {tok!r}")
        key = tok.lstrip("-")
        out[key] = ""
    return out


def _is_number(tok):
    try:
        float(tok)
        return True
    except ValueError:
        return False


def result_of(scene, res, timing):
    """The result dict of a (possibly partial) static solve, in the common shape (formulation.results)."""
    problem = res.problem
    steps = [step_entry(lam, its, scene, disp) for lam, its, disp in res.states]
    extra = {"mpi": {"ranks": problem.comm.size, "cells_per_rank": problem.cells_per_rank}, "dolfinx": fc.dolfinx.__version__}
    return static_result_dict(scene, "fenicsx", problem, problem.nf, steps, problem.sensor_voltages(res.u), res, timing, extra)


def run_fenicsx(scene, out=None, progress=True, form=None, petsc_options=None, comm=None, jit_options=None):
    """Solve a static or dynamic scene with dolfinx; write result.json and the field files to ``out``.

    Returns (result, ok); ok is False when the solve stopped early (the result then holds the
    converged steps).  ``timing.jit`` is the form-compilation time.
    """
    comm = comm or MPI.COMM_WORLD
    if scene.analysis.kind == "dynamic":
        return run_fenicsx_dynamic(scene, out, progress, form, petsc_options, comm, jit_options)
    if scene.analysis.kind != "static":
        raise SceneError(f"analysis.kind: the fenicsx backend solves static and dynamic scenes, got {scene.analysis.kind!r}")
    t0 = time.perf_counter()
    problem = PlateProblem(scene, comm, form=form, jit_options=jit_options)
    setup = time.perf_counter() - t0
    try:
        res, ok = solve_static(problem, scene.analysis, [p.at for p in scene.outputs], progress, petsc_options), True
    except FenicsxSolveError as exc:
        res, ok = exc.result, False
    if out is not None and res.states:
        write_static_fields(problem, res.u, out)
    timing = dict(res.timing, setup=setup, jit=problem.timing["jit"], jit_forms=dict(problem.jit_seconds))
    result = result_of(scene, res, timing)
    if out is not None and comm.rank == 0:
        write_json(Path(out) / "result.json", result)
    return result, ok


def run_fenicsx_dynamic(scene, out=None, progress=True, form=None, petsc_options=None, comm=None, jit_options=None):
    """A dynamic scene: result dict with the "history" list, result.json, history.csv and plate.xdmf
    (a time series) in ``out``.  Returns (result, ok) like run_fenicsx."""
    comm = comm or MPI.COMM_WORLD
    t0 = time.perf_counter()
    static = scene.analysis.initial == "static"
    factors = {h: scene.history(h)(0.0) for h in scene.histories} if static else None
    # the static data of an initial = "static" state: every history at its value at t = 0
    problem = PlateProblem(scene, comm, form=form, jit_options=jit_options, factors=factors)
    setup = time.perf_counter() - t0
    points = [p.at for p in scene.outputs]
    u0, t_static = None, 0.0
    if static:
        settings = dataclasses.replace(scene.analysis, kind="static")
        try:
            u0 = solve_static(problem, settings, (), progress, petsc_options).u
        except FenicsxSolveError as exc:
            raise DynamicError(f"initial static state: {exc}", None) from None
        t_static = time.perf_counter() - t0 - setup
    t1 = time.perf_counter()
    dyn = DynamicProblem(problem, scene)
    setup += time.perf_counter() - t1
    try:
        res, ok = solve_dynamic(dyn, scene.analysis, points, progress, petsc_options, initial_state=u0), True
    except DynamicError as exc:
        res, ok = exc.result, False
    timing = dict(res.timing, setup=setup, initial_static=t_static, jit=problem.timing["jit"], jit_forms=dict(problem.jit_seconds))
    result = dynamic_result_of(scene, res, timing)
    if out is not None:
        out = Path(out)
        if res.records:
            write_dynamic_fields(out / "plate.xdmf", res)
        if comm.rank == 0:
            if res.records:
                cols, rows = history_table(result)
                write_csv(out / "history.csv", cols, rows)
            write_json(out / "result.json", result)
    return result, ok
