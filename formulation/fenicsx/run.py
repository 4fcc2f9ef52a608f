"""Run a scene (static or dynamic) with the FEniCSx back end and produce the common result dict (and field files)."""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

from mpi4py import MPI

from formulation.fenicsx import fem_compat as fc
from formulation.fenicsx.problem import PlateProblem
from formulation.fenicsx.static import FenicsxSolveError, solve_static
from formulation.physics.scene import SceneError
from formulation.results import static_result_dict, step_entry, write_json
from verification.direct.model import build_model
from verification.direct.post import sensor_voltages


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
    """The result dict of a (possibly partial) static solve, in the direct back end's shape."""
    problem = res.problem
    steps = [step_entry(lam, its, scene, disp) for lam, its, disp in res.states]
    extra = {"mpi": {"ranks": problem.comm.size, "cells_per_rank": problem.cells_per_rank}, "dolfinx": fc.dolfinx.__version__}
    return static_result_dict(scene, "fenicsx", problem.model, problem.nf, steps, sensor_voltages(problem.model, problem.voltages(res.u)),
                              res, timing, extra)


def write_fields(out, res):
    """P1 displacement and DG0 sensor voltages of the last converged state (XDMF; VTX where ADIOS2 exists)."""
    problem = res.problem
    problem.set_state(res.u, 1.0)
    disp = problem.displacement_p1()
    return fc.write_fields(problem.comm, Path(out) / "plate", problem.dmesh, [disp], problem.sensor_fields())


def run_fenicsx(scene, out=None, progress=True, form=None, petsc_options=None, comm=None, jit_options=None):
    """Solve a static scene with dolfinx (a dynamic one: run_fenicsx_dynamic); write result.json and plate.xdmf to ``out``.

    Returns (result, ok) like verification.direct.run.run_direct; ok is False when the solve stopped
    early (the result then holds the converged steps).  ``timing.jit`` is the form-compilation time.
    """
    comm = comm or MPI.COMM_WORLD
    if scene.analysis.kind == "dynamic":
        return run_fenicsx_dynamic(scene, out, progress, form, petsc_options, comm, jit_options)
    if scene.analysis.kind != "static":
        raise SceneError(f"analysis.kind: the fenicsx backend solves static and dynamic scenes, got {scene.analysis.kind!r}")
    t0 = time.perf_counter()
    model = build_model(scene, form=form)
    problem = PlateProblem(model, comm, jit_options=jit_options)
    setup = time.perf_counter() - t0
    try:
        res, ok = solve_static(problem, scene.analysis, [p.at for p in scene.outputs], progress, petsc_options), True
    except FenicsxSolveError as exc:
        res, ok = exc.result, False
    if out is not None and res.states:
        write_fields(out, res)
    timing = dict(res.timing, setup=setup, jit=problem.timing["jit"], jit_forms=dict(problem.jit_seconds))
    result = result_of(scene, res, timing)
    if out is not None and comm.rank == 0:
        write_json(Path(out) / "result.json", result)
    return result, ok


def run_fenicsx_dynamic(scene, out=None, progress=True, form=None, petsc_options=None, comm=None, jit_options=None):
    """A dynamic scene (formulation.fenicsx.dynamic): result dict with the "history" list, result.json,
    history.csv and plate.xdmf (a time series) in ``out``.  Returns (result, ok) like run_direct."""
    from formulation.fenicsx.dynamic import solve_dynamic
    from formulation.fenicsx.dynamic_problem import DynamicProblem, dynamic_result_of, write_dynamic_fields
    from formulation.results import write_csv
    from verification.direct.dynamic import DynamicError, Loads
    from verification.direct.run import history_table

    comm = comm or MPI.COMM_WORLD
    t0 = time.perf_counter()
    model = build_model(scene, form=form)
    static = scene.analysis.initial == "static"
    if static:  # the problem's static data: the loads and voltages at t = 0 (verification.direct.run.initial_static_state)
        loads = Loads(scene, model)
        n, m, w = loads.actuators(0.0)
        model = dataclasses.replace(model, f_ext=loads.forces(0.0), n_act=n, m_act=m, w_act=w)
    problem = PlateProblem(model, comm, jit_options=jit_options)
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
