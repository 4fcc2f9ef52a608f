"""Statics of the starter scene (demos/starter.toml): tip deflection and sensor voltages against laminate beam theory.

    .venv/bin/python demos/demo_cantilever.py [--out DIR]     (DIR: result files and DIR/cantilever.png)
"""

import argparse
import importlib.util
import subprocess
import sys
from pathlib import Path

import numpy as np

from formulation.api import Simulation

STARTER = Path(__file__).with_name("starter.toml")
m = np.array([1.0, 1.0, 0.0])  # e31 = e32: the piezo layers couple to eps_xx + eps_yy


# ## The reference: classical laminate theory of a narrow strip, written out here
# A stack of layers k (plane-stress stiffness Q_k between z0 and z1) has A, B, D = sum_k Q_k int (1, z, z^2) dz and
# the enthalpy per area (E3 = -V/h; an actuator at voltage Va, z_a; an open sensor at its unknown Vs, z_s, h_s)
#     psi = 1/2 e.A e - e.B k + 1/2 k.D k - e.N_E + k.M_E + e31 Vs m.(e - z_s k) - perm Vs^2 / (2 h_s),
#     N_E = -e31 Va m,  M_E = z_a N_E.
# A narrow strip (the assumption of beam theory) carries only the bending moment M_x: dpsi/de = 0,
# dpsi/dk = (M_x, 0, 0), dpsi/dVs = 0 (the sensor's charge balance) give its curvature k_x and voltage Vs:
#     [ A        -B            e31 m      ] [e ]   [ N_E                 ]
#     [ -B        D           -e31 z_s m  ] [k ] = [ (M_x, 0, 0) - M_E   ]
#     [ e31 m^T  -e31 z_s m^T  -perm / h_s ] [Vs]   [ 0                   ]
def strip_section(layers, M_x, Va=0.0, actuator=None, sensor=None):
    A, B, D = (sum(E / (1 - nu**2) * np.array([[1, nu, 0], [nu, 1, 0], [0, 0, (1 - nu) / 2]]) * (z1**p - z0**p) / p
                   for E, nu, z0, z1 in layers) for p in (1, 2, 3))
    K, rhs = np.zeros((7, 7)), np.zeros(7)
    K[:6, :6] = np.block([[A, -B], [-B, D]])
    if actuator:  # (e31, z_a)
        rhs[:3] = -actuator[0] * Va * m
        rhs[3:6] = -actuator[1] * rhs[:3]
    e31, z_s, perm_h = sensor or (0.0, 0.0, 1.0)  # no sensor: Vs = 0
    K[6, :3] = K[:3, 6] = e31 * m
    K[6, 3:6] = K[3:6, 6] = -e31 * z_s * m
    K[6, 6] = -perm_h
    rhs[3] += M_x
    x = np.linalg.solve(K, rhs)
    return x[3], x[6]


def beam_reference(scene_get, length, width, force, Va, sensor_x):
    """Tip deflection w(L) = int_0^L (L - x) k_x(x) dx (Euler-Bernoulli: k_x = w'', small deflection) of the
    cantilever under a tip force F (M_x = F (L - x) / b) and the actuator at Va, and the sensor voltages at x."""
    mat = {n: (scene_get(f"materials.{n}.youngs_modulus"), scene_get(f"materials.{n}.poisson_ratio")) for n in ("aluminium", "pzt")}
    hb, hp = scene_get("laminate.base.thickness"), scene_get("patches.actuator.top.thickness")
    e31, perm = scene_get("materials.pzt.e31"), scene_get("materials.pzt.permittivity")
    base = [(*mat["aluminium"], -hb / 2, hb / 2)]
    piezo = base + [(*mat["pzt"], hb / 2, hb / 2 + hp), (*mat["pzt"], -hb / 2 - hp, -hb / 2)]
    z = hb / 2 + hp / 2  # mid-height of the top piezo layer
    act, sen = scene_get("patches.actuator.x"), scene_get("patches.sensor.x")
    cuts, w = sorted({0.0, length, *act, *sen}), 0.0
    for x0, x1 in zip(cuts[:-1], cuts[1:], strict=False):  # each piece: the bare base, the actuator or the sensor stack
        xm = (x0 + x1) / 2
        data = ({"layers": piezo, "actuator": (e31, z), "Va": Va} if act[0] < xm < act[1] else
                {"layers": piezo, "sensor": (e31, z, perm / hp)} if sen[0] < xm < sen[1] else {"layers": base})
        k0 = strip_section(M_x=0.0, **data)[0]  # k_x = k0 + k1 M_x on the piece (linear)
        k1 = strip_section(M_x=1.0, **data)[0] - k0
        # int (L - x) dx and int (L - x)^2 dx over the piece
        I1, I2 = ((length - x0) ** 2 - (length - x1) ** 2) / 2, ((length - x0) ** 3 - (length - x1) ** 3) / 3
        w += k0 * I1 + k1 * force / width * I2
    volts = [strip_section(piezo, force * (length - x) / width, sensor=(e31, z, perm / hp))[1] for x in sensor_x]
    return w, np.array(volts)


def main(out=None, picture=True):
    sim = Simulation(STARTER, progress=False)  # mesh, spaces, compiled forms: built once
    L, b, nx = sim.get("plate.length"), sim.get("plate.width"), sim.get("mesh.nx")
    force = sum(p["force"][2] for p in sim.get("loads.point"))  # -10 mN at the tip
    Va = sim.get("patches.actuator.top.voltage")  # 100 V
    numbers = {}
    for nu in (0.0, 0.3):
        # nu = 0 is the beam's own assumption (no anticlastic curvature across the width); the starter has nu = 0.3,
        # where the strip is a plate: the clamp holds the anticlastic curvature k_y = 0 at the root, so there the
        # actuator bends with M_E / D11 instead of M_E / (D11 + D12) (+3.0e-2 on its part of the tip deflection,
        # measured) and the tip force meets a stiffer root (-1.2e-2): a plate effect of order nu b / L, not an error
        sim.set({"materials.aluminium.poisson_ratio": nu, "materials.pzt.poisson_ratio": nu})  # numbers only: no compiling
        uh = sim.solve()
        w_tip = uh.displacement_at(L, b / 2)[2]
        elements = np.array(uh.result["sensor_voltages"]["sensor/top/0"]["elements"])
        x_e = (elements % nx + 0.5) * L / nx  # element centres (elements row by row, x fastest)
        w_ref, V_ref = beam_reference(sim.get, L, b, force, Va, x_e)
        x0, x1 = sim.get("patches.sensor.x")
        inner = (x_e > x0 + b) & (x_e < x1 - b)  # away from the patch ends (their disturbance decays over ~ b)
        V_s = uh.sensor_voltages["sensor"]  # one voltage per element electrode (V)
        numbers[nu] = {"tip": w_tip, "tip_ref": w_ref, "sensor": V_s[inner], "sensor_ref": V_ref[inner]}
        print(f"nu = {nu}: tip w = {w_tip:.6e} m, laminate beam {w_ref:.6e} m ({w_tip / w_ref - 1:+.2e}); sensor voltages "
              f"{np.round(V_s[inner][:4], 5)} V, beam {np.round(V_ref[inner][:4], 5)} V "
              f"(at most {np.abs(V_s[inner] / V_ref[inner] - 1).max():.1e} apart)")
    # the direct back end (NumPy/Numba: its own mesh, numbering, kernels and solver) on the starter: a cross-check
    ud = Simulation(STARTER, backend="direct", progress=False).solve()
    numbers["direct_tip"] = ud.displacement_at(L, b / 2)[2]
    numbers["direct_sensor"] = np.abs(ud.sensor_voltages["sensor"] / uh.sensor_voltages["sensor"] - 1).max()
    print(f"direct back end: tip w = {numbers['direct_tip']:.9e} m (fenicsx {w_tip:.9e} m); sensor voltages "
          f"{numbers['direct_sensor']:.1e} apart")
    if out is not None:
        uh.write(out)  # result.json, plate.vtu (ParaView: Warp By Vector "displacement")
        # the picture in a new process: VTK's text rendering aborts in a process that has imported dolfinx 0.5.2
        if picture and importlib.util.find_spec("pyvista"):
            png = Path(out) / "cantilever.png"  # the deflection drawn 200 times
            subprocess.run([sys.executable, "-m", "formulation.cli", "show", str(out), "-o", str(png), "--field", "uz",
                            "--scale", "200"], check=True)
            numbers["picture"] = png
    return numbers


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="results/demo_cantilever")
    main(parser.parse_args().out)
