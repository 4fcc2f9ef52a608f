"""Paper case 3b (sec. 3.3, Fig. 10): two-sided actuators over x in [0.1, 0.3], 0-1000 V, large deformation.

    python -m verification.paper.case3b [--mesh 24x12] [--out DIR]

What the paper shows: the transverse displacement of the free-end corner (point A) against the
actuator voltage, 0 to 1000 V, on 24 x 12 elements: a nonlinear curve (Fig. 10, no table).

Assumptions (``scenes/case3b.toml``): the plate is 0.6 m x 0.4 m as in cases 2-3a; both piezo
layers are actuators driven in opposition (top +V, bottom -V, the same poling), so that both bend
the plate the same way (the same voltage on both would only stretch it); point A = (0.6, 0.4);
20 load steps of 50 V, exact curvature.

What is computed: u_z of point A at each load step (the FEniCSx product, the direct back end's
beside it as the cross-check); the linear response, i.e. what a small-deformation model gives (one
linear solve with the tangent of the flat plate, proportional to the voltage: the direct back end's
System, which the Python API does not expose), beside the extrapolation of the first 50 V step that
the figure draws; and their ratio to the nonlinear answer at full voltage.  The curve saturates: -2.48 mm
at 1000 V against 7.3 mm by linear response, as the isotropic actuation (e31 = e32) bends the
0.4 m wide patch both ways and the synclastic membrane stiffening takes over.
Prints the curve; with ``--out`` writes DIR/fig10_case3b.png and DIR/case3b.json.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse.linalg import spsolve

from formulation.physics.scene import load_scene
from verification.direct.model import System, build_model
from verification.direct.post import point_displacement
from verification.paper import CROSS_CHECK, SCENES, cross_check_line, figure_main, simulations, with_cross_check
from verification.paper.plotting import axes, save

SCENE = SCENES / "case3b.toml"
PNG = "fig10_case3b.png"


def scene_for(mesh=None, load_steps=None):
    """The case 3b scene; optionally (nx, ny) and another number of load steps."""
    over = {}
    if mesh is not None:
        over["mesh"] = {"nx": mesh[0], "ny": mesh[1]}
    if load_steps is not None:
        over["analysis"] = {"load_steps": load_steps}
    return load_scene(SCENE, over)


def voltage_values(voltage):
    """The scene values of a full voltage (key paths for Simulation.set): top +voltage, bottom -voltage."""
    return {"patches.actuators.top.voltage": voltage, "patches.actuators.bottom.voltage": -voltage}


def full_voltage(scene):
    """The top actuator's voltage at load factor 1 (V)."""
    return next(lay.voltage for p in scene.patches for lay in p.top if lay.role == "actuator")


def linear_response(scene):
    """u_z (m) of the output points at load factor 1 by linear theory: K0 du = -R0, K0 the tangent
    of the undeformed plate without load, R0 the residual of the undeformed plate under the full
    voltage (the actuators' moment and force resultants)."""
    model = build_model(scene)
    system = System(model, reduced=True)
    u0 = system.initial()
    _, K0 = system.residual(u0, 0.0)
    R0, _ = system.residual(u0, 1.0, tangent=False)
    q, _ = system.split(u0 + spsolve(K0.tocsc(), -R0))
    return [float(point_displacement(model, q, p.at)[2]) for p in scene.outputs]


def run(mesh=None, load_steps=None, voltage=None):
    """Point A's u_z against the voltage, nonlinear and linear, at the scene's full voltage or ``voltage``.

    Returns {"mesh" ([nx, ny]), "voltage_V", "uz_m" (per converged load step), "linear_extrapolation_of_first_step"
    (u_z of the first step scaled to each voltage), "linear_response_m" (at each voltage),
    "ratio_to_linear_response" (at the full voltage), "direct": {"uz_m"}, "difference"} (the cross-check,
    verification.paper.with_cross_check).
    """
    return voltage_sweep([voltage], mesh, load_steps)[0]


def voltage_sweep(voltages, mesh=None, load_steps=None):
    """:func:`run` at each full voltage (None: the scene's) in turn, on one Simulation per back end."""
    sims = simulations(scene_for(mesh, load_steps))
    out = []
    for voltage in voltages:
        if voltage is not None:
            for sim in sims.values():
                sim.set(voltage_values(voltage))
        product, reference = (sim.solve() for sim in sims.values())
        out.append(response(product, reference))
    return out


def response(solution, reference):
    """The data of :func:`run` from the product's Solution and the cross-check's."""
    scene = solution.scene
    lam, uz = solution.load_curve("A")
    linear = linear_response(scene)[0] * lam
    data = {"mesh": [scene.mesh.nx, scene.mesh.ny], "voltage_V": (full_voltage(scene) * lam).tolist(), "uz_m": uz.tolist(),
            "linear_extrapolation_of_first_step": (uz[0] / lam[0] * lam).tolist(), "linear_response_m": linear.tolist(),
            "ratio_to_linear_response": float(uz[-1] / linear[-1])}
    return with_cross_check(data, {"uz_m": reference.load_curve("A")[1].tolist()})


def plot(data, path):
    """Fig. 10 counterpart: voltage against the deflection of point A, and the linear response."""
    fig, ax = axes("Case 3b: voltage against deflection (paper Fig. 10)", "actuator voltage (V)", "u_z of point A (mm)")
    ax.plot(data["voltage_V"], 1e3 * np.array(data["uz_m"]), "o-", ms=3, label=f"exact curvature, {data['mesh'][0]} x {data['mesh'][1]}")
    ax.plot(data["voltage_V"], 1e3 * np.array(data["linear_extrapolation_of_first_step"]), "--", label="linear response (first step)")
    ax.legend()
    save(fig, path)


def table(data):
    lines = [f"| V | u_z of A (mm) | {CROSS_CHECK} (mm) | linear response (mm) |", "|---:|---:|---:|---:|"]
    for v, u, ref, li in zip(data["voltage_V"], data["uz_m"], data[CROSS_CHECK]["uz_m"], data["linear_response_m"], strict=True):
        lines.append(f"| {v:.0f} | {1e3 * u:.4f} | {1e3 * ref:.4f} | {1e3 * li:.4f} |")
    lines += ["", f"at {data['voltage_V'][-1]:.0f} V: {data['ratio_to_linear_response']:.3f} of the linear response",
              cross_check_line(data, {"uz_m": "u_z of A"})]
    return lines


def main(argv=None):
    return figure_main(argv, "case3b", __doc__, run, plot, PNG, table)


if __name__ == "__main__":
    main()
