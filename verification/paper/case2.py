"""Paper case 2 (sec. 3.2, Fig. 7): a fully covered piezo laminate cantilever under a corner force,
linear against exact curvature.

    python -m verification.paper.case2 [--mesh 6x4] [--out DIR]

What the paper shows: the transverse force at one corner of the free end against that corner's
transverse displacement, 0 to 100 N, one curve per curvature form (Fig. 7, no table).  Up to
30 N the linear and exact forms agree within 1 %; beyond, the linear form departs.

Assumptions (``scenes/case2.toml``, where the paper is silent): the force acts at the free corner
(0.6, 0.4) along -z and is swept to 100 N in 20 load steps; the top piezo layer is a
short-circuited actuator (0 V) and the bottom one an open-circuit sensor (the paper's element);
6 x 4 elements, 5 x 5 Gauss points.

What is computed (the FEniCSx product, one Simulation per back end set to each curvature form, the
direct back end's curves beside it as the cross-check): the two force-deflection curves, their
relative gap (linear - exact) / exact at each force, the force at which the gap first reaches 1 %
(interpolated between load steps) and the sensor voltages at the full force.  The gap is 0.22 %
at 10 N and 1.9 % at 30 N: it reaches 1 % near 22 N, not the paper's 30 N (README).
Prints the curves; with ``--out`` writes DIR/fig7_case2.png and DIR/case2.json.
"""

from __future__ import annotations

import numpy as np

from formulation.physics.scene import load_scene
from verification.paper import SCENES, cross_check_line, figure_main, simulations, with_cross_check
from verification.paper.plotting import axes, save

SCENE = SCENES / "case2.toml"
FORMS = ("exact", "linear")
PNG = "fig7_case2.png"
PAPER_ONE_PERCENT_N = 30.0  # the paper: linear and exact within 1 % up to this force


def scene_for(form, force=None, load_steps=None, mesh=None):
    """The case 2 scene with one curvature form; optionally another full force (N, at the same
    corner), number of load steps or (nx, ny)."""
    over = {"analysis": {"curvature": form}}
    if load_steps is not None:
        over["analysis"]["load_steps"] = load_steps
    if mesh is not None:
        over["mesh"] = {"nx": mesh[0], "ny": mesh[1]}
    if force is not None:
        corner = load_scene(SCENE).point_loads[0].at
        over["loads"] = {"point": [{"at": list(corner), "force": [0.0, 0.0, -force]}]}
    return load_scene(SCENE, over)


def crossing(x, y, level):
    """First x at which y reaches ``level``, linear between samples (None if it never does)."""
    for k in range(len(y)):
        if y[k] >= level:
            if k == 0:
                return float(x[0])
            return float(x[k - 1] + (level - y[k - 1]) * (x[k] - x[k - 1]) / (y[k] - y[k - 1]))
    return None


def curve(solution):
    """The force-deflection curve of a solve: {"force_N", "uz_m", "sensor_voltages_V"}, the forces of the
    converged load steps, the corner's u_z (m) and the last step's sensor voltages (V, one per element)."""
    lam, uz = solution.load_curve("corner")
    volts = [float(v) for layer in solution.sensor_voltages.values() for v in layer]
    return {"force_N": (-solution.scene.point_loads[0].force[2] * lam).tolist(), "uz_m": uz.tolist(), "sensor_voltages_V": volts}


def run(force=None, load_steps=None, mesh=None, forms=FORMS):
    """The force-deflection curve of each form and, with both forms, their gap.

    Returns {form: {"force_N", "uz_m", "sensor_voltages_V", "direct": {"uz_m", "sensor_voltages_V"}, "difference"},
    "gap": {"force_N", "exact_uz_m", "linear_uz_m", "relative"}, "one_percent_force_N"}: each form's curve (:func:`curve`)
    with the direct back end's beside it (verification.paper.with_cross_check), and the gap (linear - exact) / exact at
    the forces both runs reached (cut-backs may add steps to one of them).
    """
    data = {}
    sims = simulations(scene_for(forms[0], force, load_steps, mesh))
    for form in forms:
        product, reference = (curve(sim.set("analysis.curvature", form).solve()) for sim in sims.values())
        data[form] = with_cross_check(product, {k: reference[k] for k in ("uz_m", "sensor_voltages_V")})
    if "exact" in data and "linear" in data:
        ex, li = ({round(f, 9): u for f, u in zip(data[k]["force_N"], data[k]["uz_m"], strict=True)} for k in ("exact", "linear"))
        forces = sorted(set(ex) & set(li))
        gap = [(li[f] - ex[f]) / ex[f] for f in forces]
        data["gap"] = {"force_N": forces, "exact_uz_m": [ex[f] for f in forces], "linear_uz_m": [li[f] for f in forces],
                       "relative": gap}
        data["one_percent_force_N"] = crossing(forces, gap, 0.01)
    return data


def plot(data, path):
    """Fig. 7 counterpart: force against corner deflection, one curve per form."""
    fig, ax = axes("Case 2: force against deflection (paper Fig. 7)", "corner deflection -u_z (m)", "corner force (N)")
    for form in FORMS:
        if form in data:
            ax.plot(-np.array(data[form]["uz_m"]), data[form]["force_N"], "o-", ms=3, label=f"{form} curvature")
    ax.legend()
    save(fig, path)


def table(data):
    lines = ["| force (N) | u_z exact (m) | u_z linear (m) | gap |", "|---:|---:|---:|---:|"]
    g = data["gap"]
    for f, ex, li, rel in zip(g["force_N"], g["exact_uz_m"], g["linear_uz_m"], g["relative"], strict=True):
        lines.append(f"| {f:.1f} | {ex:.5f} | {li:.5f} | {100 * rel:+.2f}% |")
    one = data["one_percent_force_N"]
    lines += ["", f"linear and exact 1 % apart at {one:.1f} N (paper: {PAPER_ONE_PERCENT_N:g} N)" if one is not None
              else "linear and exact stay within 1 %"]
    names = {"uz_m": "u_z", "sensor_voltages_V": "sensor voltages"}
    return lines + [f"{form}: {cross_check_line(data[form], names)}" for form in FORMS if form in data]


def main(argv=None):
    return figure_main(argv, "case2", __doc__, run, plot, PNG, table)


if __name__ == "__main__":
    main()
