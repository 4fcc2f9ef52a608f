"""The two back ends side by side: form-compilation times (cold / warm cache) and wall times and
agreement on case 1 (48 elements) and case 3b (288 elements), statics, and on case 4 (96 elements,
1000 steps of 1 ms), dynamics.

    python -m verification.bench.compare_backends [--quick] [--no-cold] [--forms exact,simplified,linear]
                                                  [--repeat 1] [--case4-end 1.0] [--json FILE]

Cold: a new, empty JIT cache directory (FFCx code generation + C compilation); warm: the same
forms again from that cache (what every later run pays).  The wall times are the static solves
(both back ends: load stepping, assembly, linear solves; best of --repeat), the FEniCSx set-up
(mesh, spaces, DOF map, forms from the warm cache) is printed beside them.  Both back ends are
warmed up on a 2-element scene first, so that no one-time cost (JIT of either back end) lands in
the table.  ``--quick``: no cold compilation, the linear form, case 1 on 8 and case 3b on 12 x 4
elements, case 4 to 0.05 s (50 steps).  The static rows also give the factorizations (the shared
modified Newton, formulation.algorithms.stepping.TangentReuse), the case 4 row the Newton iterations
and the wall time of the time loop (``timing.total``; the FEniCSx set-up and forms apart).
"""

from __future__ import annotations

import argparse
import tempfile

import numpy as np

from formulation.api import Simulation
from formulation.fenicsx import fem_compat as fc
from formulation.fenicsx.problem import PlateProblem
from formulation.physics.scene import load_scene
from verification.bench import best_of, header, write_json
from verification.solving import point_paths

CASES = (("case1", "verification/paper/scenes/case1.toml"), ("case3b", "verification/paper/scenes/case3b.toml"))
CASE4 = "verification/paper/scenes/case4.toml"
QUICK_MESHES = {"case1": {"nx": 8}, "case3b": {"nx": 12, "ny": 4}}


def compile_times(form, cache_dir):
    """Seconds to compile the residual and tangent of one curvature form into cache_dir (a small mesh)."""
    scene = load_scene("verification/paper/scenes/case1.toml", {"mesh": {"nx": 2}, "analysis": {"curvature": form}})
    problem = PlateProblem(scene, jit_options={"cache_dir": cache_dir})
    return problem.jit_seconds["residual"], problem.jit_seconds["tangent"]


def solve(scene, backend):
    """One Simulation of the scene built and solved (no progress output): its Solution."""
    return Simulation(scene, backend, progress=False).solve(raise_on_failure=False)


def agreement(sd, sf):
    """Largest relative difference of output-point displacements (all steps) and sensor voltages of two Solutions."""
    D, F = point_paths(sd), point_paths(sf)
    disp = float(np.max(np.linalg.norm(F - D, axis=-1) / np.linalg.norm(D, axis=-1)))
    volt = max((np.abs(sf.sensor_voltages[k] - v).max() / np.abs(v).max() for k, v in sd.sensor_voltages.items()), default=None)
    return disp, volt


def compare(name, scene, repeat):
    """Both back ends on one scene: the static solve's wall time (``timing.total`` of the fastest of
    ``repeat`` runs; the whole call, model and set-up included, as ``*_call``), agreement, Newton iterations."""
    t_d, sd, _ = best_of(lambda: solve(scene, "direct"), repeat)
    t_f, sf, _ = best_of(lambda: solve(scene, "fenicsx"), repeat)
    (rd, okd), (rf, okf) = (sd.result, sd.converged), (sf.result, sf.converged)
    du, dv = agreement(sd, sf)
    return {"case": name, "form": scene.analysis.curvature, "elements": rd["mesh"]["elements"], "steps": len(rf["steps"]),
            "newton": sum(rf["solver"]["newton_iterations"]),
            "same_newton": rd["solver"]["newton_iterations"] == rf["solver"]["newton_iterations"],
            "factorizations": rf["solver"].get("factorizations"),
            "same_factorizations": rd["solver"].get("factorizations") == rf["solver"].get("factorizations"),
            "direct": rd["timing"]["total"], "fenicsx": rf["timing"]["total"], "direct_call": t_d, "fenicsx_call": t_f,
            "fenicsx_setup": rf["timing"]["setup"], "rel_diff_u": du, "rel_diff_V": dv,
            "ok": okd and okf}


def history_arrays(solution):
    """(output-point displacements, sensor voltages) over the recorded times of a dynamic Solution:
    (times, 3 points) and (times, electrodes)."""
    h = solution.history
    u = np.array([h[f"{p.name}_u{c}"] for p in solution.scene.outputs for c in "xyz"]).T
    v = np.array([h[k] for k in h if k.startswith("V[")]).T
    return u, v


def history_difference(sd, sf):
    """Largest difference of the output-point displacements over the recorded times, relative to the
    largest displacement, and of the sensor voltages relative to the largest voltage."""
    (ud, vd), (uf, vf) = history_arrays(sd), history_arrays(sf)
    du = float(np.abs(uf - ud).max() / np.abs(ud).max())
    dv = float(np.abs(vf - vd).max() / np.abs(vd).max()) if vd.size else None
    return du, dv


def compare_dynamic(end_time, repeat):
    """Case 4 (dynamics) in both back ends: the time loop's wall time, Newton iterations, agreement."""
    scene = load_scene(CASE4, {"analysis": {"end_time": end_time}})
    _, sd, _ = best_of(lambda: solve(scene, "direct"), repeat)
    _, sf, _ = best_of(lambda: solve(scene, "fenicsx"), repeat)
    (rd, okd), (rf, okf) = (sd.result, sd.converged), (sf.result, sf.converged)
    du, dv = history_difference(sd, sf)
    return {"case": "case4", "form": scene.analysis.curvature, "elements": rd["mesh"]["elements"],
            "steps": rd["solver"]["time_steps"], "newton": sum(rf["solver"]["newton_iterations"]),
            "same_newton": rd["solver"]["newton_iterations"] == rf["solver"]["newton_iterations"],
            "factorizations": None, "same_factorizations": True,
            "direct": rd["timing"]["total"], "fenicsx": rf["timing"]["total"], "fenicsx_setup": rf["timing"]["setup"],
            "rel_diff_u": du, "rel_diff_V": dv, "ok": okd and okf}


def print_row(r):
    print(f"  {r['case']:7s} {r['form']:10s} {r['elements']:8d} {r['steps']:5d} {r['newton']:6d}{'' if r['same_newton'] else '*'} "
          f"{r['factorizations'] if r['factorizations'] is not None else '-':>6}{'' if r['same_factorizations'] else '*'} "
          f"{r['direct']:8.2f} {r['fenicsx']:8.2f} {r['fenicsx'] / r['direct']:6.2f} {r['fenicsx_setup']:9.2f} "
          f"{r['rel_diff_u']:14.2e} " + (f"{r['rel_diff_V']:9.2e}" if r["rel_diff_V"] is not None else f"{'-':>9s}")
          + ("" if r["ok"] else "  (a solve failed)"), flush=True)


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m verification.bench.compare_backends", description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="no cold compile, linear form, small meshes")
    parser.add_argument("--no-cold", action="store_true", help="skip the cold-cache compilation (minutes)")
    parser.add_argument("--forms", default="exact,simplified,linear")
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--case4-end", type=float, default=None, help="case 4 end time, s (default 1.0, --quick 0.05; 0: no case 4)")
    parser.add_argument("--json", default=None)
    args = parser.parse_args(argv)
    forms = ["linear"] if args.quick else args.forms.split(",")
    header(f"direct vs FEniCSx back end (dolfinx {fc.dolfinx.__version__})")
    cold_rows = []
    if not (args.no_cold or args.quick):
        print("form compilation (residual / tangent), seconds:")
        with tempfile.TemporaryDirectory() as cache:
            for form in forms:
                cold = compile_times(form, cache)
                warm = compile_times(form, cache)
                cold_rows.append({"form": form, "cold": cold, "warm": warm})
                print(f"  {form:10s} cold {cold[0]:6.1f} / {cold[1]:6.1f}    warm {warm[0]:6.2f} / {warm[1]:6.2f}", flush=True)
    for form in forms:  # warm-up
        tiny = load_scene("verification/paper/scenes/case1.toml", {"mesh": {"nx": 2}, "analysis": {"curvature": form, "load_steps": 1}})
        solve(tiny, "direct")
        solve(tiny, "fenicsx")
    print(f"static solves, wall seconds (best of {args.repeat}; same mesh, Gauss rule and load steps):")
    print(f"  {'case':7s} {'form':10s} {'elements':>8s} {'steps':>5s} {'newton':>6s} {'factor':>6s} {'direct':>8s} {'fenicsx':>8s} "
          f"{'ratio':>6s} {'fx set-up':>9s} {'max rel diff u':>14s} {'V':>9s}")
    rows = []
    for name, path in CASES:
        for form in forms:
            over = {"analysis": {"curvature": form}}
            if args.quick:
                over["mesh"] = QUICK_MESHES[name]
            rows.append(compare(name, load_scene(path, over), args.repeat))
            print_row(rows[-1])
    end = args.case4_end if args.case4_end is not None else (0.05 if args.quick else 1.0)
    if end:
        rows.append(compare_dynamic(end, args.repeat))
        print_row(rows[-1])
    print("  (* = the back ends differ in Newton iterations / factorizations; V: - = no sensors in the scene; "
          "case 4: time steps, the time loop's wall time)")
    write_json(args.json, {"benchmark": "compare_backends", "compile": cold_rows, "rows": rows})
    return rows


if __name__ == "__main__":
    main()
