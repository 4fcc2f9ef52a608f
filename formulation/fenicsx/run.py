"""Run a scene (static or dynamic) with the FEniCSx back end and produce the common result dict (and field files)."""

from __future__ import annotations

import dataclasses
import shlex
import time

from mpi4py import MPI

from formulation.fenicsx import fem_compat as fc
from formulation.fenicsx import modal
from formulation.fenicsx.dynamic import DynamicError, FenicsxDynamicResult, solve_dynamic
from formulation.fenicsx.dynamic_problem import DynamicProblem, dynamic_result_of, write_dynamic_fields
from formulation.fenicsx.output import write_static_fields
from formulation.fenicsx.problem import PlateProblem
from formulation.fenicsx.static import FenicsxSolveError, check_petsc_options, solve_static
from formulation.physics.scene import SceneError, check_mode_count
from formulation.results import (
    eigen_result_dict,
    history_table,
    output_directory,
    static_result_dict,
    step_entry,
    write_csv,
    write_json,
)


def parse_petsc_options(text):
    """'-ksp_type gmres -pc_type ilu -snes_monitor' -> {"ksp_type": "gmres", "pc_type": "ilu", "snes_monitor": ""}.

    Split like a shell (quotes group, and must be balanced); a problem is a SceneError naming the option."""
    try:
        tokens = shlex.split(text or "")
    except ValueError as exc:
        raise SceneError(f"--petsc-options: {exc} in {text!r}") from None
    out, key = {}, None
    for tok in tokens:
        is_value = key is not None and not (tok.startswith("-") and not _is_number(tok))
        if is_value:
            out[key], key = tok, None
            continue
        if not tok.startswith("-") or len(tok.lstrip("-")) == 0:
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
    converged steps).  ``timing.jit`` is the form-compilation time.  The PETSc options and ``out``
    are checked before anything is built (SceneError); the files are written collectively into a
    staging directory and move into ``out`` when the run is over (formulation.results.OutputDirectory).
    """
    comm = comm or MPI.COMM_WORLD
    if scene.analysis.kind not in ("static", "dynamic", "modal", "buckling"):
        raise SceneError(f"analysis.kind: the fenicsx backend solves static, dynamic, modal and buckling scenes, got {scene.analysis.kind!r}")
    check_petsc_options(comm, scene.analysis, petsc_options)
    with output_directory(out, comm) as od:
        if scene.analysis.kind in ("modal", "buckling"):
            return _run_eigen(scene, od, progress, form, petsc_options, comm, jit_options)
        if scene.analysis.kind == "dynamic":
            return _run_dynamic(scene, od, progress, form, petsc_options, comm, jit_options)
        t0 = time.perf_counter()
        problem = PlateProblem(scene, comm, form=form, jit_options=jit_options)
        setup = time.perf_counter() - t0
        try:
            res, ok = solve_static(problem, scene.analysis, [p.at for p in scene.outputs], progress, petsc_options), True
        except FenicsxSolveError as exc:
            res, ok = exc.result, False
        if od is not None and res.states:
            write_static_fields(problem, res.u, od.staging)
        timing = dict(res.timing, setup=setup, jit=problem.timing["jit"], jit_forms=dict(problem.jit_seconds))
        result = result_of(scene, res, timing)
        _commit(od, comm, result)
    return result, ok


def _commit(od, comm, result, csv=None):
    """result.json (and history.csv) by rank 0, then every staged file into --out (collective)."""
    if od is None:
        return
    if comm.rank == 0:
        if csv is not None:
            write_csv(od.path("history.csv"), *csv)
        write_json(od.path("result.json"), result)
    od.commit()


def _run_dynamic(scene, od, progress, form, petsc_options, comm, jit_options):
    """run_fenicsx of a dynamic scene; a failed initial static state is a failed run with no time step."""
    t0 = time.perf_counter()
    static = scene.analysis.initial == "static"
    factors = {h: scene.history(h)(0.0) for h in scene.histories} if static else None
    # the static data of an initial = "static" state: every history at its value at t = 0
    problem = PlateProblem(scene, comm, form=form, jit_options=jit_options, factors=factors)
    setup = time.perf_counter() - t0
    points = [p.at for p in scene.outputs]
    u0, t_static = None, 0.0
    jit = {"jit": problem.timing["jit"], "jit_forms": problem.jit_seconds}
    if static:
        settings = dataclasses.replace(scene.analysis, kind="static")
        try:
            u0 = solve_static(problem, settings, (), progress, petsc_options).u
        except FenicsxSolveError as exc:
            res = FenicsxDynamicResult(problem=problem, message=f"initial static state: {exc}")
            res.timing["total"] = time.perf_counter() - t0
            result = dynamic_result_of(scene, res, dict(res.timing, setup=setup, **jit))
            _commit(od, comm, result)
            return result, False
        t_static = time.perf_counter() - t0 - setup
    t1 = time.perf_counter()
    dyn = DynamicProblem(problem, scene)
    setup += time.perf_counter() - t1
    try:
        res, ok = solve_dynamic(dyn, scene.analysis, points, progress, petsc_options, initial_state=u0), True
    except DynamicError as exc:
        res, ok = exc.result, False
    jit = {"jit": problem.timing["jit"], "jit_forms": dict(problem.jit_seconds)}
    timing = dict(res.timing, setup=setup, initial_static=t_static, **jit)
    result = dynamic_result_of(scene, res, timing)
    if od is not None and res.records:
        write_dynamic_fields(od.path("plate.xdmf"), res)
    _commit(od, comm, result, history_table(result) if res.records else None)
    return result, ok


def _run_eigen(scene, od, progress, form, petsc_options, comm, jit_options):
    """run_fenicsx of a modal or buckling scene (formulation.fenicsx.modal), about the reference or the static
    state (a failed static solve: no modes, not ok); modes.xdmf holds the mode shapes."""
    t0 = time.perf_counter()
    problem = PlateProblem(scene, comm, form=form, jit_options=jit_options)
    setup = time.perf_counter() - t0
    a = scene.analysis
    check_mode_count(a, problem.nf)
    try:
        u, lam, res = modal.linearisation_state(problem, scene, progress, petsc_options)
    except FenicsxSolveError as exc:
        timing = dict(exc.result.timing, setup=setup, jit=problem.timing["jit"])
        eigen = {"method": "none (the static state failed)", "requested": a.modes, "converged": 0}
        result = eigen_result_dict(scene, "fenicsx", problem, problem.nf, result_of(scene, exc.result, timing), [], eigen, timing)
        _commit(od, comm, result)
        return result, False
    static = result_of(scene, res, {}) if res is not None else None
    t_static = dict(res.timing) if res is not None else {"total": 0.0, "assembly": 0.0, "linear_solve": 0.0}
    solve = modal.modal if a.kind == "modal" else modal.buckling
    entries, fields, eigen, t_eigen = solve(problem, scene, u, lam)
    timing = {"setup": setup, "static": t_static["total"], "eigen": t_eigen["linear_solve"],
              "assembly": t_static["assembly"] + t_eigen["assembly"], "linear_solve": t_static["linear_solve"] + t_eigen["linear_solve"],
              "total": time.perf_counter() - t0, "jit": problem.timing["jit"], "jit_forms": dict(problem.jit_seconds)}
    extra = {"mpi": {"ranks": comm.size, "cells_per_rank": problem.cells_per_rank}, "dolfinx": fc.dolfinx.__version__}
    result = eigen_result_dict(scene, "fenicsx", problem, problem.nf, static, entries, eigen, timing, extra)
    if od is not None and fields:
        modal.write_modes(problem, od.path("modes.xdmf"), fields)
    _commit(od, comm, result)
    return result, len(entries) == a.modes
