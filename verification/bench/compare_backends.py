"""The two back ends side by side: form-compilation times (cold / warm cache) and wall times and
agreement on case 1 (48 elements) and case 3b (288 elements).

    python -m verification.bench.compare_backends [--no-cold] [--forms exact,simplified,linear]

Cold: a new, empty JIT cache directory (FFCx code generation + C compilation); warm: the same
forms again from that cache (what every later run pays).  The wall times are the static solves
(both back ends: load stepping, assembly, linear solves); the FEniCSx set-up (mesh, spaces, DOF
map, forms from the warm cache) is printed beside them.  Both back ends are warmed up on a 2-element
scene first, so that no one-time cost (JIT of either back end) lands in the table.
"""

from __future__ import annotations

import argparse
import tempfile

import numpy as np

from formulation.fenicsx import fem_compat as fc
from formulation.fenicsx.problem import PlateProblem
from formulation.fenicsx.run import run_fenicsx
from formulation.physics.scene import load_scene
from verification.direct.model import build_model
from verification.direct.run import run_direct

CASES = (("case1", "verification/paper/scenes/case1.toml"), ("case3b", "verification/paper/scenes/case3b.toml"))


def compile_times(form, cache_dir):
    """Seconds to compile the residual and tangent of one curvature form into cache_dir (a small mesh)."""
    scene = load_scene("verification/paper/scenes/case1.toml", {"mesh": {"nx": 2}, "analysis": {"curvature": form}})
    problem = PlateProblem(build_model(scene), jit_options={"cache_dir": cache_dir})
    return problem.jit_seconds["residual"], problem.jit_seconds["tangent"]


def agreement(rd, rf):
    """Largest relative difference of output-point displacements (all steps) and sensor voltages."""
    disp = max(np.linalg.norm(np.subtract(pf["displacement"], pd["displacement"])) / np.linalg.norm(pd["displacement"])
               for sd, sf in zip(rd["steps"], rf["steps"], strict=True)
               for pd, pf in zip(sd["points"], sf["points"], strict=True))
    volt = max((np.abs(np.subtract(rf["sensor_voltages"][k]["voltages"], v["voltages"])).max() / np.abs(v["voltages"]).max()
                for k, v in rd["sensor_voltages"].items()), default=None)
    return disp, volt


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-cold", action="store_true", help="skip the cold-cache compilation (minutes)")
    parser.add_argument("--forms", default="exact,simplified,linear")
    args = parser.parse_args(argv)
    forms = args.forms.split(",")
    print(f"dolfinx {fc.dolfinx.__version__}")
    if not args.no_cold:
        print("form compilation (residual / tangent), seconds:")
        with tempfile.TemporaryDirectory() as cache:
            for form in forms:
                cold = compile_times(form, cache)
                warm = compile_times(form, cache)
                print(f"  {form:10s} cold {cold[0]:6.1f} / {cold[1]:6.1f}    warm {warm[0]:6.2f} / {warm[1]:6.2f}")
    for form in forms:  # warm-up
        tiny = load_scene("verification/paper/scenes/case1.toml", {"mesh": {"nx": 2}, "analysis": {"curvature": form, "load_steps": 1}})
        run_direct(tiny, progress=False)
        run_fenicsx(tiny, progress=False)
    print("static solves, wall seconds (same mesh, Gauss rule and load steps):")
    print(f"  {'case':7s} {'form':10s} {'elements':>8s} {'steps':>5s} {'newton':>6s} {'direct':>8s} {'fenicsx':>8s} "
          f"{'fx set-up':>9s} {'max rel diff u':>14s} {'V':>9s}")
    for name, path in CASES:
        for form in forms:
            scene = load_scene(path, {"analysis": {"curvature": form}})
            rd, okd = run_direct(scene, progress=False)
            rf, okf = run_fenicsx(scene, progress=False)
            du, dv = agreement(rd, rf)
            same = rd["solver"]["newton_iterations"] == rf["solver"]["newton_iterations"]
            print(f"  {name:7s} {form:10s} {rd['mesh']['elements']:8d} {len(rf['steps']):5d} "
                  f"{sum(rf['solver']['newton_iterations']):6d}{'' if same else '*'} {rd['timing']['total']:8.2f} "
                  f"{rf['timing']['total']:8.2f} {rf['timing']['setup']:9.2f} {du:14.2e} "
                  + (f"{dv:9.2e}" if dv is not None else f"{'-':>9s}")
                  + ("" if okd and okf else "  (a solve failed)"))
    print("  (* = Newton iteration counts differ between the back ends; V: - = no sensors in the scene)")


if __name__ == "__main__":
    main()
