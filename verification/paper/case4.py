"""Paper case 4 (Figs. 13-14): dynamics of the fully covered plate under a corner force.

    python -m verification.paper.case4 [--end-time 1.0] [--time-step 1e-3] [--out DIR]

Runs verification/paper/scenes/case4.toml (assumptions stated there), then plots the transverse
displacement of the force point and the sensor voltages of the paper's elements 1, 44 and 96
against time, and prints whether the voltage is largest near the clamp (the paper's trend).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from formulation.physics.scene import load_scene
from formulation.results import write_json
from verification.direct.run import run_direct
from verification.paper.plotting import axes, save

SCENE = Path(__file__).parent / "scenes" / "case4.toml"
PAPER_ELEMENTS = (1, 44, 96)


def paper_element(k, nx, ny):
    """Our element id of the paper's element k (width-first numbering: column (k-1)//ny, row (k-1)%ny)."""
    col, row = (k - 1) // ny, (k - 1) % ny
    return row * nx + col


def histories(result, nx, ny):
    """t, force-point u_z, and {paper element: voltage history}."""
    t = np.array([h["t"] for h in result["history"]])
    uz = np.array([h["points"][0]["displacement"][2] for h in result["history"]])
    volts = {}
    for k in PAPER_ELEMENTS:
        e = paper_element(k, nx, ny)
        series = []
        for h in result["history"]:
            sv = next(iter(h["sensor_voltages"].values()))
            series.append(sv["voltages"][sv["elements"].index(e)])
        volts[k] = np.array(series)
    return t, uz, volts


def plot(t, uz, volts, out):
    fig, ax = axes("Case 4: force-point displacement (paper Fig. 13)", "t (s)", "u_z at the force point (mm)", size=(6, 3.5))
    ax.plot(t, 1e3 * uz)
    save(fig, out / "case4_displacement.png")
    fig, ax = axes("Case 4: sensor voltages (paper Fig. 14)", "t (s)", "sensor voltage (V)", size=(6, 3.5))
    for k, v in volts.items():
        ax.plot(t, v, label=f"element {k}")
    ax.legend()
    save(fig, out / "case4_voltages.png")


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m verification.paper.case4", description=__doc__.splitlines()[0])
    ap.add_argument("--end-time", type=float, default=None)
    ap.add_argument("--time-step", type=float, default=None)
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    over = {k: v for k, v in (("end_time", args.end_time), ("time_step", args.time_step)) if v is not None}
    scene = load_scene(SCENE, {"analysis": over} if over else None)
    t0 = time.perf_counter()
    result, ok = run_direct(scene, out=args.out, progress=True)
    wall = time.perf_counter() - t0
    if not ok:
        raise SystemExit(f"error: {result['solver']['message']}")
    nx, ny = scene.mesh.nx, scene.mesh.ny
    t, uz, volts = histories(result, nx, ny)
    peak = {k: float(np.abs(v).max()) for k, v in volts.items()}
    lines = [f"case 4: {result['solver']['time_steps']} steps of {scene.analysis.time_step:g} s to t = {t[-1]:g} s, "
             f"{sum(result['solver']['newton_iterations'])} Newton iterations, wall {wall:.1f} s",
             f"  force point u_z: min {uz.min():.5e} m, max {uz.max():.5e} m, final {uz[-1]:.5e} m"]
    for k in PAPER_ELEMENTS:
        lines.append(f"  element {k} (ours {paper_element(k, nx, ny)}): |V| max {peak[k]:.4g} V, mean {volts[k].mean():+.4g} V")
    trend = peak[1] > peak[44] > peak[96]
    lines.append(f"  paper's trend (voltage largest near the clamp, smallest at the loaded corner): {'yes' if trend else 'no'}")
    print("\n".join(lines))
    if args.out:
        out = Path(args.out)
        plot(t, uz, volts, out)
        (out / "case4.md").write_text("\n".join(lines) + "\n")
        write_json(out / "case4_summary.json", {"wall_s": wall, "peak_voltage": {str(k): v for k, v in peak.items()}, "trend": trend})
        print(f"wrote {out}/case4_displacement.png, case4_voltages.png, case4.md, history.csv, plate.pvd, result.json")


if __name__ == "__main__":
    main()
