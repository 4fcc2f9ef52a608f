"""A sweep of the actuator voltage on one Simulation: tip deflection against voltage, nothing compiled again.

    .venv/bin/python demos/demo_voltage_sweep.py [--out DIR]     (DIR/voltage_sweep.png)
"""

import argparse
from pathlib import Path

import numpy as np

from formulation.api import Simulation

STARTER = Path(__file__).with_name("starter.toml")


def main(out=None, voltages=(0.0, 10.0, 50.0, 100.0, 150.0, 200.0, 250.0)):
    # Build once: the mesh, the spaces, the compiled residual and tangent, the DOF map.
    sim = Simulation(STARTER, progress=False)
    # nu = 0 in both materials: the beam's assumption, no anticlastic curvature (demo_cantilever: at nu = 0.3 the
    # clamp holds it back and the actuator's part of the deflection is 3.0e-2 above the beam value)
    sim.set({"materials.aluminium.poisson_ratio": 0.0, "materials.pzt.poisson_ratio": 0.0})
    L, b = sim.get("plate.length"), sim.get("plate.width")
    tips, solves = [], []
    for V in voltages:
        sim.set("patches.actuator.top.voltage", V)  # a number in the built problem: no mesh, no compiling
        uh = sim.solve()
        tips.append(uh.displacement_at(L, b / 2)[2])
        solves.append(uh.timing)
    # The first solve reports what the constructor built (one mesh, the residual and tangent forms, taken from the
    # JIT cache when warm); every later one must have built nothing.
    later = solves[1:]
    assert all(t["compiled_forms"] == [] and t["meshes_built"] == 0 for t in later), later
    print(f"first solve: compiled {solves[0]['compiled_forms']}, meshes built {solves[0]['meshes_built']}; "
          f"{len(later)} later solves: compiled nothing, no mesh ({np.mean([t['total'] for t in later]) * 1e3:.0f} ms each)")

    # ## The reference: the actuator's free curvature (classical laminate theory), integrated along the beam
    # The actuator patch's stack is symmetric (a passive layer of the same ceramic below the base), so B = 0 and the
    # voltage only bends: with E3 = -V/h the top layer's moment is M_E = -e31 V z_a (z_a its mid-height), and a free
    # stack curves by k = -M_E / D11 (nu = 0: D12 = 0), D11 = sum_k E_k (z1^3 - z0^3) / 3.  A cantilever has no
    # bending moment from the actuator alone (no load on the free part), so k_x is this free curvature on the patch
    # [x0, x1] and 0 elsewhere; Euler-Bernoulli (small deflection, k_x = w''):
    #     w(L) = int_0^L (L - x) k_x dx = k (x1 - x0) (L - (x0 + x1) / 2).
    E_b, E_p = sim.get("materials.aluminium.youngs_modulus"), sim.get("materials.pzt.youngs_modulus")
    h_b, h_p = sim.get("laminate.base.thickness"), sim.get("patches.actuator.top.thickness")
    D11 = E_b * h_b**3 / 12 + 2 * E_p * ((h_b / 2 + h_p) ** 3 - (h_b / 2) ** 3) / 3
    z_a = h_b / 2 + h_p / 2
    kappa_per_volt = sim.get("materials.pzt.e31") * z_a / D11  # -M_E / (D11 V)
    x0, x1 = sim.get("patches.actuator.x")
    slope_ref = kappa_per_volt * (x1 - x0) * (L - (x0 + x1) / 2)  # m / V
    # the small-voltage slope (10 V: w / L ~ 1e-4, the geometric nonlinearity ~ (w / L)^2 far below the measure)
    slope = (tips[1] - tips[0]) / (voltages[1] - voltages[0])
    print(f"slope dw/dV at small voltage: {slope:.6e} m/V, laminate theory {slope_ref:.6e} m/V ({slope / slope_ref - 1:+.2e})")
    for V, w in zip(voltages, tips, strict=True):
        print(f"  V = {V:6.1f} V: tip w = {w:.6e} m   (linear: {tips[0] + slope_ref * V:.6e} m)")

    if out is not None:
        import matplotlib

        matplotlib.use("Agg")  # off-screen
        import matplotlib.pyplot as plt

        Path(out).mkdir(parents=True, exist_ok=True)
        fig, ax = plt.subplots(figsize=(5, 3.5))
        ax.plot(voltages, np.array(tips) * 1e3, "o", label="ANCF plate (FEniCSx)")
        ax.plot(voltages, (tips[0] + slope_ref * np.array(voltages)) * 1e3, "-", label="laminate beam theory")
        ax.set(xlabel="actuator voltage V (V)", ylabel="tip deflection w (mm)", title="starter strip, nu = 0")
        ax.legend()
        fig.tight_layout()
        fig.savefig(Path(out) / "voltage_sweep.png", dpi=120)
        plt.close(fig)
    return {"voltages": list(voltages), "tips": tips, "slope": slope, "slope_ref": slope_ref, "timing": solves}


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="results/demo_voltage_sweep")
    main(parser.parse_args().out)
