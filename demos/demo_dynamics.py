"""Dynamics of the starter strip under a harmonic actuator voltage: the tip history against the quasi-static response
and its one-mode correction.

    .venv/bin/python demos/demo_dynamics.py
"""

import math
from pathlib import Path

import numpy as np

from formulation.api import Simulation

STARTER = Path(__file__).with_name("starter.toml")


def main(frequency=1.0, steps=200):
    sim = Simulation(STARTER, progress=False)
    sim.set("loads.point", [])  # the actuator alone: no tip force
    L, b = sim.get("plate.length"), sim.get("plate.width")
    V0 = sim.get("patches.actuator.top.voltage")  # 100 V

    # The static tip deflection at V0 (small: w / L ~ 1e-3, linear), and the first natural frequency f1 (K x =
    # omega^2 M x about the reference state, the sensor open), all on the one built problem.
    w_st = sim.solve().displacement_at(L, b / 2)[2]
    sim.set("analysis", {"kind": "modal", "modes": 1})
    f1 = sim.solve().modes[0].frequency

    # ## The drive: V(t) = V0 cos(omega t), from rest in the static state at V(0) = V0
    # ([histories.drive] multiplies the actuator's voltage: sin(omega t + pi / 2)).  Generalized-alpha with
    # rho_inf = 1 (no numerical damping; it is then the trapezoidal rule), no structural damping.
    period, h = 1.0 / frequency, 1.0 / (frequency * steps)
    sim.set({"histories.drive": {"kind": "harmonic", "frequency": frequency, "phase": math.pi / 2},
             "patches.actuator.top.history": "drive",
             "analysis": {"kind": "dynamic", "end_time": period, "time_step": h, "initial": "static", "rho_inf": 1.0}})
    uh = sim.solve()
    t, w = uh.history["t"], uh.history["tip_uz"]

    # ## The references
    # Quasi-static: at omega << omega_1 the strip follows the voltage, w(t) = w_st cos(omega t).
    # One mode: q'' + omega_1^2 q = omega_1^2 X cos(omega t), q(0) = X (the static state), q'(0) = 0 gives
    #     q(t) = X [cos(omega t) + r^2 / (1 - r^2) (cos(omega t) - cos(omega_1 t))],   r = omega / omega_1:
    # the forced part is amplified by 1 / (1 - r^2), and the static start leaves a free oscillation of amplitude
    # r^2 / (1 - r^2).  The trapezoidal rule oscillates at its discrete frequency (2 / h) atan(omega_1 h / 2) (-1 % at
    # 18 steps a period), taken for omega_1 here.  X is the first mode's share of the static tip deflection, near w_st.
    omega, omega_1 = 2 * math.pi * frequency, 2 * math.pi * f1
    omega_1h = 2.0 / h * math.atan(omega_1 * h / 2)
    r2 = (omega / omega_1h) ** 2
    quasi = w_st * np.cos(omega * t)
    one_mode = w_st * (np.cos(omega * t) + r2 / (1 - r2) * (np.cos(omega * t) - np.cos(omega_1h * t)))
    departure = np.abs(w - quasi).max() / abs(w_st)
    # The departure w / w_st - cos(omega t) fitted by A (cos(omega t) - cos(omega_1h t)): A / (r^2 / (1 - r^2)) is the
    # first mode's share X / w_st (a root actuator loads mode 2 too, against mode 1: measured 1.105 and -0.113 from the
    # direct back end's mass and stiffness matrices), and what the fit leaves is the higher modes and the time step.
    basis = np.cos(omega * t) - np.cos(omega_1h * t)
    A = float(basis @ (w / w_st - np.cos(omega * t)) / (basis @ basis))
    rest = np.abs(w / w_st - np.cos(omega * t) - A * basis).max()
    print(f"static tip w_st = {w_st:.6e} m at {V0:g} V; f1 = {f1:.4f} Hz, drive {frequency:g} Hz (r = {math.sqrt(r2):.4f}); "
          f"{len(t) - 1} steps of {h * 1e3:g} ms")
    print(f"tip amplitude max|w| / |w_st| = {np.abs(w).max() / abs(w_st):.6f} (quasi-static 1, one mode "
          f"{np.abs(one_mode).max() / abs(w_st):.6f})")
    print(f"max |w - w_st cos(omega t)| / |w_st| = {departure:.3e} (one-mode bound 2 r^2 / (1 - r^2) = {2 * r2 / (1 - r2):.3e}); "
          f"max |w - one mode| / |w_st| = {np.abs(w - one_mode).max() / abs(w_st):.3e}")
    print(f"fitted mode-1 oscillation A = {A:.4e} = {A / (r2 / (1 - r2)):.4f} r^2 / (1 - r^2); what it leaves: {rest:.1e} of w_st")
    return {"w_static": w_st, "f1": f1, "r2": r2, "t": t, "w": w, "departure": departure, "share": A / (r2 / (1 - r2)),
            "rest": rest, "one_mode_error": np.abs(w - one_mode).max() / abs(w_st)}


if __name__ == "__main__":
    main()
