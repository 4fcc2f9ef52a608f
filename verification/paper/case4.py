"""Paper case 4 (Figs. 13-14): dynamics of the fully covered plate under a corner force.

    python -m verification.paper.case4 [--end-time 1.0] [--time-step 1e-3] [--out DIR]

Runs verification/paper/scenes/case4.toml (assumptions stated there) on the FEniCSx product (its files into
--out) and on the direct back end (the cross-check: the largest differences of the histories are printed),
then plots the transverse displacement of the force point and the sensor voltages of the paper's elements 1,
44 and 96 against time, and prints whether the voltage is largest near the clamp (the paper's trend).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from formulation.api import Simulation, check_out
from formulation.physics.scene import load_scene
from formulation.results import write_json
from verification.paper import CROSS_CHECK, PRODUCT, cross_check_line, solve, with_cross_check
from verification.paper.plotting import axes, save
from verification.solving import converged, newton_iterations

SCENE = Path(__file__).parent / "scenes" / "case4.toml"
PAPER_ELEMENTS = (1, 44, 96)


def paper_element(k, nx, ny):
    """Our element id of the paper's element k (width-first numbering: column (k-1)//ny, row (k-1)%ny)."""
    col, row = (k - 1) // ny, (k - 1) % ny
    return row * nx + col


def histories(solution, nx, ny):
    """t, force-point u_z, and {paper element: voltage history} of a dynamic Solution."""
    hist = solution.history
    layer = next(iter(solution.sensor_voltages))
    volts = {k: hist[f"V[{layer}][element {paper_element(k, nx, ny)}]"] for k in PAPER_ELEMENTS}
    return hist["t"], hist["force_point_uz"], volts


def solve_both(scene, out=None):
    """(the product's Solution, its wall time (s, files included), the cross-check's Solution); the product's
    files into ``out``."""
    check_out(out)
    t0 = time.perf_counter()
    product = converged(Simulation(scene, PRODUCT, progress=True).solve(raise_on_failure=False))
    if out is not None:
        product.write(out)
    return product, time.perf_counter() - t0, solve(scene, CROSS_CHECK)


def plot(t, uz, volts, out):
    fig, ax = axes("Case 4: force-point displacement (paper Fig. 13)", "t (s)", "u_z at the force point (mm)", size=(6, 3.5))
    ax.plot(t, 1e3 * uz)
    save(fig, out / "case4_displacement.png")
    fig, ax = axes("Case 4: sensor voltages (paper Fig. 14)", "t (s)", "sensor voltage (V)", size=(6, 3.5))
    for k, v in volts.items():
        ax.plot(t, v, label=f"element {k}")
    ax.legend()
    save(fig, out / "case4_voltages.png")


def peaks(volts):
    """{paper element (as text): max |V| over the history (V)}."""
    return {str(k): float(np.abs(v).max()) for k, v in volts.items()}


def summary_lines(scene, product, wall, uz, volts, check):
    """The printed summary: steps, Newton iterations, the force point's u_z, each element's voltage, the paper's
    trend (voltage largest near the clamp) and the cross-check."""
    nx, ny = scene.mesh.nx, scene.mesh.ny
    peak = peaks(volts)
    lines = [f"case 4 ({PRODUCT}): {product.result['solver']['time_steps']} steps of {scene.analysis.time_step:g} s to "
             f"t = {product.history['t'][-1]:g} s, {newton_iterations(product)} Newton iterations, wall {wall:.1f} s",
             f"  force point u_z: min {uz.min():.5e} m, max {uz.max():.5e} m, final {uz[-1]:.5e} m"]
    for k in PAPER_ELEMENTS:
        lines.append(f"  element {k} (ours {paper_element(k, nx, ny)}): |V| max {peak[str(k)]:.4g} V, mean {volts[k].mean():+.4g} V")
    lines.append(f"  paper's trend (voltage largest near the clamp, smallest at the loaded corner): {'yes' if trend(peak) else 'no'}")
    return lines + ["  " + cross_check_line(check, {"uz": "force point u_z", "voltages": "sensor voltages of the three elements"})]


def trend(peak):
    """The paper's trend: the peak voltage falls from element 1 (at the clamp) to 44 to 96 (at the loaded corner)."""
    return peak["1"] > peak["44"] > peak["96"]


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m verification.paper.case4", description=__doc__.splitlines()[0])
    ap.add_argument("--end-time", type=float, default=None)
    ap.add_argument("--time-step", type=float, default=None)
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    over = {k: v for k, v in (("end_time", args.end_time), ("time_step", args.time_step)) if v is not None}
    scene = load_scene(SCENE, {"analysis": over} if over else None)
    try:
        product, wall, reference = solve_both(scene, args.out)
    except RuntimeError as exc:
        raise SystemExit(f"error: {exc}") from None
    t, uz, volts = histories(product, scene.mesh.nx, scene.mesh.ny)
    _, uz_ref, volts_ref = histories(reference, scene.mesh.nx, scene.mesh.ny)
    check = with_cross_check({"uz": uz, "voltages": volts}, {"uz": uz_ref, "voltages": volts_ref})
    lines = summary_lines(scene, product, wall, uz, volts, check)
    print("\n".join(lines))
    if args.out:
        out = Path(args.out)
        plot(t, uz, volts, out)
        (out / "case4.md").write_text("\n".join(lines) + "\n")
        write_json(out / "case4_summary.json", {"backend": PRODUCT, "wall_s": wall, "peak_voltage": peaks(volts),
                                                "trend": trend(peaks(volts)), f"{CROSS_CHECK}_peak_voltage": peaks(volts_ref),
                                                "difference": check["difference"]})
        print(f"wrote {out}/case4_displacement.png, case4_voltages.png, case4.md, history.csv, plate.pvd, result.json")


if __name__ == "__main__":
    main()
