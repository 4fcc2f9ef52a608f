"""Run a scene with the direct back end and produce the common result dict (and files)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from verification.direct.model import build_model
from verification.direct.post import element_sensor_field, nodal_displacements, point_displacement, sensor_voltages
from verification.direct.static import SolveError, solve_static
from verification.results import result_dict, write_json, write_vtu


def result_of(scene, res):
    """The result dict of a (possibly partial) static solve."""
    model, system = res.system.model, res.system
    steps = []
    for (lam, u), its in zip(res.states, res.iterations, strict=True):
        q, _ = system.split(u)
        steps.append({
            "load_factor": lam,
            "newton_iterations": its,
            "points": [{"name": p.name, "at": list(p.at), "displacement": point_displacement(model, q, p.at).tolist()}
                       for p in scene.outputs],
        })
    phi = system.split(res.u)[1] if res.states else np.zeros(model.num_phi)
    solver = {
        "converged": res.converged,
        "load_steps": len(res.states),
        "cutbacks": res.cutbacks,
        "newton_iterations": res.iterations,
        "final_residual": res.final_residual if np.isfinite(res.final_residual) else None,
        "message": res.message,
    }
    extra = {"mesh": {"elements": model.mesh.num_elements, "nodes": model.mesh.num_nodes},
             "unknowns": {"coordinates": system.nf, "voltages": model.num_phi}}
    return result_dict(scene, "direct", model.form, steps, sensor_voltages(model, phi), solver, dict(res.timing), extra)


def write_fields(path, res):
    """VTU of the last converged state: nodal displacement, sensor voltage and patch cover per element."""
    system, model = res.system, res.system.model
    q, phi = system.split(res.u)
    volt, has = element_sensor_field(model, phi)
    covered = np.array([len(c) > 0 for c in model.element_cover], dtype=float)
    write_vtu(path, model.mesh.nodes, model.mesh.elements, {"displacement": nodal_displacements(model, q)},
              {"sensor_voltage": volt, "has_sensor": has.astype(float), "laminated": covered})


def run_direct(scene, out=None, progress=True, form=None):
    """Solve; write out/result.json and out/plate.vtu when out is given.  Returns (result, ok)."""
    model = build_model(scene, form=form)
    try:
        res = solve_static(scene, model, progress=progress)
        ok = True
    except SolveError as exc:
        res, ok = exc.result, False
    result = result_of(scene, res)
    if out is not None:
        out = Path(out)
        if res.states:
            write_fields(out / "plate.vtu", res)
        write_json(out / "result.json", result)
    return result, ok
