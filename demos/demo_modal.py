"""Modal analysis of a piezo bimorph strip, open- and short-circuit electrodes, against Euler-Bernoulli and the
laminate's coupling coefficient.

    .venv/bin/python demos/demo_modal.py
"""

import math

import numpy as np

from formulation.api import Simulation
from formulation.physics.section_data import cover_data
from verification.analytic.modal import beam_frequencies, strip_coupling

# ## The strip
# A steel cantilever strip 1 m x 50 mm x 1 mm, covered on both faces by 0.25 mm PZT sensor layers (poled along +z,
# one electrode per element).  nu = 0 in both materials: a beam with no anticlastic coupling; two elements across
# (one alone lets the consistent mass couple bending to the cross-width modes).  The lowest three modes are
# bending ones: the first torsion mode is near (pi / 2 L) (2 h / b) sqrt(G / rho) / (2 pi) ~ 31 Hz, the third bending
# mode ~ 15 Hz.
L, W, NX = 1.0, 0.05, 32
PZT = {"youngs_modulus": 60e9, "poisson_ratio": 0.0, "density": 7500.0, "e31": -6.5, "permittivity": 1.3e-8}
SENSOR = {"material": "pzt", "thickness": 0.25e-3, "role": "sensor"}
SCENE = {
    "title": "bimorph strip, modal", "plate": {"length": L, "width": W},
    "materials": {"steel": {"youngs_modulus": 200e9, "poisson_ratio": 0.0, "density": 7800.0}, "pzt": PZT},
    "laminate": {"base": {"material": "steel", "thickness": 1e-3}},
    "patches": [{"name": "bimorph", "x": [0.0, L], "y": [0.0, W], "top": SENSOR, "bottom": dict(SENSOR)}],
    "mesh": {"nx": NX, "ny": 2}, "boundary": {"clamped": ["x=0"]},
    # K x = omega^2 M x about the reference state; open electrodes (the default) keep the sensor voltages as
    # (massless) unknowns: their charge balance stiffens the strip
    "analysis": {"kind": "modal", "modes": 3, "electrodes": "open", "curvature": "exact"},
}


def main():
    sim = Simulation(SCENE, progress=False)
    f = {}
    for electrodes in ("open", "short"):
        sim.set("analysis.electrodes", electrodes)  # short: the voltages held at 0 (no new forms)
        f[electrodes] = np.array([mode.frequency for mode in sim.solve().modes])

    # ## References
    # Shorted, the piezo layers are elastic layers: a narrow strip bends with EI = W / C_44, C = [[A, -B], [-B, D]]^-1
    # the laminate's compliance (free membrane resultants, M_y = M_xy = 0; = W D11 here), mass rho_A = W sum rho_k h_k,
    # and Euler-Bernoulli's cantilever roots beta_n (1.8751, 4.6941, 7.8548): omega_n = (beta_n / L)^2 sqrt(EI / rho_A).
    sec = cover_data(sim.scene, [("bimorph",)])[("bimorph",)]  # the stack's A, B, D, mass and sensor constants
    EI = W / np.linalg.inv(np.block([[sec.A, -sec.B], [-sec.B, sec.D]]))[3, 3]
    f_eb = np.array(beam_frequencies(EI, W * sec.mass_per_area, L, 0.0, "CF", 3)) / (2 * math.pi)
    # Open, each sensor's charge balance (dpsi/dphi = 0 at every point) adds c^2 a a^T / k_s to the stiffness
    # (a = [-m, z m], c = -e31, k_s = perm / h): the strip's bending stiffness rises by the coupling coefficient
    #     k^2 = C_44(short) / C_44(open) - 1 = (f_oc^2 - f_sc^2) / f_sc^2    (verification.analytic.modal.strip_coupling),
    # the same for every bending mode (a beam: the stiffness scales, the mode shapes stay).
    k2 = strip_coupling(sec.A, sec.B, sec.D, sec.sensors)
    k2_fe = (f["open"] ** 2 - f["short"] ** 2) / f["short"] ** 2
    for n in range(3):
        print(f"mode {n + 1}: short {f['short'][n]:.6f} Hz (Euler-Bernoulli {f_eb[n]:.6f} Hz, {f['short'][n] / f_eb[n] - 1:+.1e}), "
              f"open {f['open'][n]:.6f} Hz (EB with EI (1 + k^2): {f_eb[n] * math.sqrt(1 + k2):.6f} Hz); "
              f"k^2 = {k2_fe[n]:.6f}, laminate {k2:.6f} ({k2_fe[n] / k2 - 1:+.1e})")
    # k^2 differs from the narrow-strip value by a few 1e-3 (measured +1.5e-3, +6.5e-4, +4.3e-4 here; +1.7e-3,
    # +2.6e-3, +5.1e-3 on 64 x 2): the open sensors couple k_y to k_x (m = [1, 1, 0]), and the strip is a plate whose
    # k_y the clamp holds at 0, whose element electrodes each average a voltage; the laminate value has k_y free
    # and the voltage stationary at every point.
    return {"short": f["short"], "open": f["open"], "euler_bernoulli": f_eb, "k2": k2_fe, "k2_ref": k2}


if __name__ == "__main__":
    main()
