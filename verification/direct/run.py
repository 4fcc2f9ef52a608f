"""Run a scene with the direct back end and produce the common result dict (and files)."""

from __future__ import annotations

import dataclasses

import numpy as np

from formulation.physics.scene import check_mode_count
from formulation.results import (
    dynamic_result_dict,
    eigen_result_dict,
    history_entry,
    history_table,
    output_directory,
    static_result_dict,
    step_entry,
    write_csv,
    write_json,
    write_time_series,
    write_vtu,
)
from verification.direct import modal
from verification.direct.dynamic import DynamicError, DynamicResult, Loads, solve_dynamic
from verification.direct.model import System, build_model
from verification.direct.post import element_sensor_field, nodal_displacements, point_displacement, sensor_voltages
from verification.direct.static import SolveError, solve_static


def result_of(scene, res):
    """The result dict of a (possibly partial) static solve."""
    model, system = res.system.model, res.system
    steps = []
    for (lam, u), its in zip(res.states, res.iterations, strict=True):
        q, _ = system.split(u)
        steps.append(step_entry(lam, its, scene, [point_displacement(model, q, p.at) for p in scene.outputs]))
    phi = system.split(res.u)[1] if res.states else np.zeros(model.num_phi)
    return static_result_dict(scene, "direct", model, system.nf, steps, sensor_voltages(model, phi), res, dict(res.timing))


def write_fields(path, res):
    """VTU of the last converged state: nodal displacement, sensor voltage and patch cover per element."""
    system, model = res.system, res.system.model
    q, phi = system.split(res.u)
    volt, has = element_sensor_field(model, phi)
    covered = np.array([len(c) > 0 for c in model.element_cover], dtype=float)
    write_vtu(path, model.mesh.nodes, model.mesh.elements, {"displacement": nodal_displacements(model, q)},
              {"sensor_voltage": volt, "has_sensor": has.astype(float), "laminated": covered})


def dynamic_result_of(scene, res):
    """The result dict of a (possibly partial) dynamic run: time histories at the recorded times."""
    system, model = res.system, res.system.model
    history = []
    for rec in res.records:
        q, phi = system.split(rec["u"])
        disp = [point_displacement(model, q, p.at) for p in scene.outputs]
        history.append(history_entry(rec["t"], scene, disp, sensor_voltages(model, phi), rec))
    return dynamic_result_dict(scene, "direct", model, system.nf, history, res, dict(res.timing))


def write_dynamic_fields(path, scene, res):
    """XDMF time series of the deformed plate (displacement per node, sensor voltage per element)."""
    system, model = res.system, res.system.model
    frames = []
    for rec in res.records:
        q, phi = system.split(rec["u"])
        volt, _ = element_sensor_field(model, phi)
        frames.append((rec["t"], {"displacement": nodal_displacements(model, q)}, {"sensor_voltage": volt}))
    write_time_series(path, model.mesh.nodes, model.mesh.elements, frames)


def run_direct(scene, out=None, progress=True, form=None):
    """Solve (static or dynamic); write result.json and fields to ``out`` when given.  Returns (result, ok).

    ``out`` is checked (and its staging directory made, formulation.results.OutputDirectory) before
    anything is built; the files move into it when the run is over."""
    with output_directory(out) as od:
        model = build_model(scene, form=form)
        if scene.analysis.kind in ("modal", "buckling"):
            result, ok, frames = _run_eigen(scene, model, progress)
            if od is not None:
                if frames:
                    write_time_series(od.path("modes.xdmf"), model.mesh.nodes, model.mesh.elements, frames)
                write_json(od.path("result.json"), result)
                od.commit()
            return result, ok
        if scene.analysis.kind == "dynamic":
            result, ok, res = _run_dynamic(scene, model, progress)
            if od is not None:
                if res.records:
                    write_dynamic_fields(od.path("plate.xdmf"), scene, res)
                    write_csv(od.path("history.csv"), *history_table(result))
                write_json(od.path("result.json"), result)
                od.commit()
            return result, ok
        try:
            res, ok = solve_static(scene, model, progress=progress), True
        except SolveError as exc:
            res, ok = exc.result, False
        result = result_of(scene, res)
        if od is not None:
            if res.states:
                write_fields(od.path("plate.vtu"), res)
            write_json(od.path("result.json"), result)
            od.commit()
    return result, ok


def initial_static_state(scene, model, progress):
    """Static equilibrium under the loads and voltages at t = 0 (for initial = "static")."""
    loads = Loads(scene, model)
    n, m, w = loads.actuators(0.0)
    static_model = dataclasses.replace(model, f_ext=loads.forces(0.0), n_act=n, m_act=m, w_act=w,
                                       follower_groups={"constant": loads.followers(0.0)} if model.follower_groups else {})
    static_scene = dataclasses.replace(scene, analysis=dataclasses.replace(scene.analysis, kind="static"))
    return solve_static(static_scene, static_model, progress=progress).u


def _run_dynamic(scene, model, progress):
    """(result dict, ok, DynamicResult); a failed initial static state is a failed run with no time step."""
    try:
        u0 = initial_static_state(scene, model, progress) if scene.analysis.initial == "static" else None
    except SolveError as exc:
        res = DynamicResult(system=System(model, reduced=True), message=f"initial static state: {exc}")
        return dynamic_result_of(scene, res), False, res
    try:
        res, ok = solve_dynamic(scene, model, progress=progress, initial_state=u0), True
    except DynamicError as exc:
        res, ok = exc.result, False
    return dynamic_result_of(scene, res), ok, res


def _run_eigen(scene, model, progress):
    """(result dict, ok, mode-shape frames) of a modal or buckling analysis (verification.direct.modal), about
    the reference or the static state under the scene's loads (a failed static solve: no modes, not ok)."""
    a = scene.analysis
    system = System(model, reduced=True)
    check_mode_count(a, system.nf)
    u, lam, static, timing = system.initial(), 0.0, None, {"total": 0.0, "assembly": 0.0, "linear_solve": 0.0}
    if a.about == "static":
        static_scene = dataclasses.replace(scene, analysis=dataclasses.replace(a, kind="static"))
        try:
            res = solve_static(static_scene, model, progress=progress)
        except SolveError as exc:
            static = result_of(scene, exc.result)
            eigen = {"method": "none (the static state failed)", "requested": a.modes, "converged": 0}
            return eigen_result_dict(scene, "direct", model, system.nf, static, [], eigen, exc.result.timing), False, []
        system = res.system  # its supported coordinates at their prescribed values
        u, lam, static, timing = res.u, 1.0, result_of(scene, res), dict(res.timing)
    solve = modal.modal if a.kind == "modal" else modal.buckling
    entries, shapes, eigen, t_eigen = solve(system, u, lam, a.electrodes, a.modes)
    timing = {"static": timing["total"], "total": timing["total"] + t_eigen["assembly"] + t_eigen["linear_solve"],
              "assembly": timing["assembly"] + t_eigen["assembly"], "linear_solve": timing["linear_solve"] + t_eigen["linear_solve"],
              "eigen": t_eigen["linear_solve"]}
    result = eigen_result_dict(scene, "direct", model, system.nf, static, entries, eigen, timing)
    return result, len(entries) == a.modes, modal.mode_frames(model, shapes)
