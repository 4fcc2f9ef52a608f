"""Benchmark: residual + tangent assembly per element, direct (Numba kernels + sparse assembly) vs FEniCSx (FFCx forms).

    python -m verification.bench.assembly [--quick] [--sizes 96,1008,10080,101376] [--repeat 3] [--passes 3]
                                          [--parts E] [--json FILE]

Case 3b (two-sided actuators, B = 0, no sensors, exact curvature, 5 x 5 Gauss points) meshed nx x ny,
at one random deformed state (the same for all).  Direct: ``System.residual`` without and with the
tangent (element kernels + bincount CSR assembly).  FEniCSx: ``assemble_vector`` / ``assemble_matrix``
of the compiled forms (serial), and the same through the unknown map P (R = P^T R_dolfinx,
K = P^T K_dolfinx P).  Three FEniCSx form sets, timed in the same run:

    before    ufl.derivative of the potential applied twice, every term, a sensor slot, dolfinx's
              -O2 (formulation.fenicsx.ufl_plate.residual_and_tangent_ad: the forms of before issue 15)
    all       the written-out variations (ufl_plate.residual_and_tangent), every term, a sensor slot
    now       the written-out variations with what the scene contains (ufl_plate.FormContents):
              what the product compiles for case 3b (no sensor slot, no B terms)

A second table prices each left-out part on one mesh: the written-out forms with every term, then
without the sensor slot, without B, without the actuator terms (case 3b's data; the answers of the
last one differ, since case 3b has actuators: a cost figure only), and the product's forms compiled
with dolfinx's default flags instead of the product's (formulation.fenicsx.problem.jit_defaults).  Also the relative difference of
the back ends' residuals and tangents (the same unknown numbering) and of the form sets, which must be
at round-off: the timings compare the same numbers.  Every variant of a table is timed in turn, best_of
--repeat runs, over --passes rounds (the best kept): a load that changes during the run shifts all of
them alike.
"""

from __future__ import annotations

import argparse
import os

import numpy as np
import scipy.sparse as sp

from verification.bench import best_of, fitted_exponent, header, write_json

SCENE = "verification/paper/scenes/case3b.toml"
GRIDS = {96: (12, 8), 288: (24, 12), 1008: (36, 28), 4608: (96, 48), 10080: (120, 84), 101376: (384, 264)}


def state(system, seed=0):
    """The reference configuration perturbed by 1e-3 (coordinates): a deformed state."""
    u = system.initial()
    u[: system.nf] += 1e-3 * np.random.default_rng(seed).standard_normal(system.nf)
    return u


def dense(mat):
    """A PETSc matrix as scipy CSR."""
    ai, aj, av = mat.getValuesCSR()
    return sp.csr_matrix((av, aj, ai), shape=mat.getSize())


def form_timers(problem, x, lam):
    """Timed closures of the problem's compiled residual and tangent alone (dolfinx assembly, serial) and
    through P, and the P-mapped R (array) and K (scipy) at (x, lam)."""
    from dolfinx import fem

    def vec():
        problem.set_state(x, lam)
        with problem._b.localForm() as loc:
            loc.set(0.0)
        fem.petsc.assemble_vector(problem._b, problem.R_form)

    def mat():
        problem.set_state(x, lam)
        problem._A.zeroEntries()
        fem.petsc.assemble_matrix(problem._A, problem.K_form)
        problem._A.assemble()

    R, K = problem.new_residual_vector(), problem.tangent(x, lam)
    timers = {"residual": vec, "tangent": mat, "residual_via_P": lambda: problem.residual(x, lam, R),
              "tangent_via_P": lambda: problem.tangent(x, lam, K)}
    vec(), mat()
    return timers, problem.residual(x, lam, R).getArray(readonly=True).copy(), dense(problem.tangent(x, lam))


def interleaved(timers, repeat, passes):
    """{name: best seconds} of timed closures, best_of each in turn over ``passes`` rounds, so that a
    changing machine load shifts all of them alike (the figures are compared as ratios)."""
    best = {k: float("inf") for k in timers}
    for _ in range(passes):
        for k, fn in timers.items():
            best[k] = min(best[k], best_of(fn, repeat)[0])
    return best


def split_times(best, prefix):
    """The times of one form set from the interleaved ones, with R + K."""
    out = {k[len(prefix):]: v for k, v in best.items() if k.startswith(prefix)}
    out["residual_tangent"] = out["residual"] + out["tangent"]
    return out


#: dolfinx's own C flags of JIT-compiled forms (the product adds -march=native, -fno-math-errno: problem.jit_defaults;
#: fem_compat.compile_form appends its code-generation tag to either)
DOLFINX_FLAGS = {"cffi_extra_compile_args": ["-O2", "-g0"]}


def problem_with(scene, contents, ad=False, jit_options=None):
    """A PlateProblem with the given form contents (None: the scene's); ad: its forms by ufl.derivative."""
    from formulation.fenicsx import fem_compat as fc
    from formulation.fenicsx import ufl_plate as up
    from formulation.fenicsx.problem import PlateProblem

    problem = PlateProblem(scene, contents=contents, jit_options=jit_options)
    if ad:
        R, K = up.residual_and_tangent_ad(problem.Pi, problem.u)
        problem.R_form, problem.K_form = (fc.compile_form(f, problem.jit_options)[0] for f in (R, K))
    return problem


def rel_diff(a, b):
    """Largest relative difference of two (array, scipy matrix) pairs."""
    return max(float(np.abs(a[0] - b[0]).max() / np.abs(b[0]).max()), float(abs(a[1] - b[1]).max() / abs(b[1]).max()))


def measure(E, repeat, passes, lam=1.0, with_before=True):
    from formulation.fenicsx import ufl_plate as up
    from formulation.physics.scene import load_scene
    from verification.crosscheck import direct_index
    from verification.direct.model import System, build_model
    from verification.direct.static import tangent_floor

    nx, ny = GRIDS[E]
    scene = load_scene(SCENE, {"mesh": {"nx": nx, "ny": ny}})
    model = build_model(scene)
    system = System(model, reduced=False)  # the full numbering: every coordinate, as FEniCSx numbers them
    u = state(system)
    u[model.fixed] = model.q0[model.fixed]
    Rd, Kd = system.residual(u, lam)  # Numba compile / warm-up, and the numbers compared
    timers = {"direct:residual": lambda: system.residual(u, lam, tangent=False),
              "direct:residual_tangent": lambda: system.residual(u, lam)}
    problem = problem_with(scene, None)
    index, free = direct_index(problem, model)
    x = problem.new_residual_vector()
    x.setArray(u[index])
    full = up.FormContents.full(problem.form)
    sets = {"now": problem, "all": problem_with(scene, full)}
    if with_before:
        sets["before"] = problem_with(scene, full, ad=True, jit_options=DOLFINX_FLAGS)
    values = {}
    for name, p in sets.items():
        fns, *values[name] = form_timers(p, x, lam)
        timers.update({f"{name}:{k}": fn for k, fn in fns.items()})
    best = interleaved(timers, repeat, passes)
    Rf, Kf = values["now"]
    # agreement on the free unknowns (serial: the PETSc vector / matrix is the whole system)
    k = index[free]
    r, Rd = Rf[free], Rd[k]
    Kd = Kd.tocsr()[k][:, k]
    dK = abs(Kf[free][:, free] - Kd).max() / abs(Kd).max()
    # the round-off floor of a residual in absolute coordinates (formulation.algorithms.newton); it grows
    # under refinement, so relative differences grow with it
    floor = tangent_floor(Kd, u[k], k < model.num_q)
    nan = {"residual": np.nan, "tangent": np.nan, "residual_tangent": np.nan}
    return {"elements": E, "grid": [nx, ny], "unknowns": system.size, "contents": str(problem.contents),
            "direct": {"residual": best["direct:residual"], "residual_tangent": best["direct:residual_tangent"]},
            "fenicsx": split_times(best, "now:"), "fenicsx_all_terms": split_times(best, "all:"),
            "fenicsx_before": split_times(best, "before:") if with_before else nan,
            "vs_all_terms_rel_diff": rel_diff((Rf, Kf), values["all"]),
            "vs_before_rel_diff": rel_diff((Rf, Kf), values["before"]) if with_before else np.nan,
            "residual_rel_diff": float(np.linalg.norm(r - Rd) / np.linalg.norm(Rd)),
            "tangent_rel_diff": float(dK), "residual_diff_over_roundoff": float(np.abs(r - Rd).max() / floor),
            "repeat": repeat, "passes": passes}


def part_costs(E, repeat, passes, lam=1.0):
    """R+K seconds of the written-out forms on case 3b's mesh with every term, then leaving out one part
    after the other (sensor slot, B, actuator terms)."""
    from formulation.fenicsx import ufl_plate as up
    from formulation.physics.scene import load_scene

    nx, ny = GRIDS[E]
    scene = load_scene(SCENE, {"mesh": {"nx": nx, "ny": ny}})
    form = scene.analysis.curvature
    variants = {"every term, a sensor slot": (up.FormContents(form, 1, True, True), None),
                "no sensor slot": (up.FormContents(form, 0, True, True), None),
                "no sensor slot, no B": (up.FormContents(form, 0, True, False), None),
                "no piezo terms, no B": (up.FormContents(form, 0, False, False), None),
                "no sensor slot, no B, -O2": (up.FormContents(form, 0, True, False), DOLFINX_FLAGS)}
    timers = {}
    for name, (contents, jit) in variants.items():
        p = problem_with(scene, contents, jit_options=jit)
        x = p.initial()
        x.setArray(x.getArray() + 1e-3 * np.random.default_rng(0).standard_normal(x.getLocalSize()))
        fns = form_timers(p, x, lam)[0]
        timers[f"{name}:residual"], timers[f"{name}:tangent"] = fns["residual"], fns["tangent"]
    best = interleaved(timers, repeat, passes)
    return {name: split_times(best, f"{name}:")["residual_tangent"] for name in variants}


def print_row(r):
    E, d, f, a, b = r["elements"], r["direct"], r["fenicsx"], r["fenicsx_all_terms"], r["fenicsx_before"]
    us = {k: 1e6 * v["residual_tangent"] / E for k, v in (("d", d), ("f", f), ("a", a), ("b", b))}
    print(f"{E:7d} {r['unknowns']:9d} | {d['residual']:8.4f} {d['residual_tangent']:8.4f} {us['d']:6.1f} | "
          f"{f['residual']:8.4f} {f['tangent']:8.4f} {us['f']:6.1f} | {us['a']:6.1f} {us['b']:6.1f} | "
          f"{f['residual_via_P'] + f['tangent_via_P']:8.4f} | {us['f'] / us['d']:5.2f} {us['a'] / us['d']:5.2f} "
          f"{us['b'] / us['d']:6.2f} | {r['residual_rel_diff']:8.1e} {r['tangent_rel_diff']:8.1e} "
          f"{r['residual_diff_over_roundoff']:5.2f} {r['vs_all_terms_rel_diff']:8.1e} {r['vs_before_rel_diff']:8.1e}", flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m verification.bench.assembly", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="96 and 288 elements")
    ap.add_argument("--sizes", default="96,1008,10080,101376")
    ap.add_argument("--repeat", type=int, default=3, help="best_of runs per pass")
    ap.add_argument("--passes", type=int, default=3, help="rounds over all timed variants, interleaved")
    ap.add_argument("--no-before", action="store_true", help="skip the ufl.derivative forms of before issue 15")
    ap.add_argument("--parts", type=int, default=None, metavar="E", help="mesh of the part-cost table (default: the first size)")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    sizes = [96, 288] if args.quick else [int(s) for s in args.sizes.split(",")]
    header("assembly: residual + tangent per element, case 3b, exact curvature, 5 x 5 Gauss points"
           f" (kernel {os.environ.get('ANCF_KERNEL', 'default')})")
    print(f"{'E':>7} {'unknowns':>9} | {'direct R':>8} {'R+K':>8} {'us/el':>6} | {'FFCx R':>8} {'K':>8} {'us/el':>6} | "
          f"{'all':>6} {'before':>6} | {'via P':>8} | {'now':>5} {'all':>5} {'before':>6} | {'|dR|/|R|':>8} {'dK':>8} "
          f"{'floor':>5} {'vs all':>8} {'vs bef':>8}", flush=True)
    rows = []
    for E in sizes:
        rows.append(measure(E, args.repeat, args.passes, with_before=not args.no_before))
        print_row(rows[-1])
    Es = [r["elements"] for r in rows]
    p_d = fitted_exponent(Es, [r["direct"]["residual_tangent"] for r in rows])
    p_f = fitted_exponent(Es, [r["fenicsx"]["residual_tangent"] for r in rows])
    print(f"fitted exponent of R+K cost vs elements: direct {p_d:.2f}, FEniCSx {p_f:.2f} (1 = linear)")
    print("(seconds, best of --repeat; us/el: R+K per element; FFCx now / all terms / before over direct: the "
          "ratios of R+K times; dK: max|dK|/max|K| against direct; floor: max|dR| over eps max|K| max|q|, the "
          "residual's round-off level in absolute coordinates; vs all, vs bef: largest relative difference of "
          "R and K (through P) from the other form sets)")
    E = args.parts or sizes[0]
    parts = part_costs(E, args.repeat, args.passes)
    print(f"cost of each part, written-out forms, {E} elements (R+K us/el, and over the first):")
    first = next(iter(parts.values()))
    for name, t in parts.items():
        print(f"  {name:28s} {1e6 * t / E:7.1f}  {t / first:5.2f}")
    write_json(args.json, {"benchmark": "assembly", "rows": rows, "exponent": {"direct": p_d, "fenicsx": p_f},
                           "parts": {"elements": E, "residual_tangent": parts}})
    return rows


if __name__ == "__main__":
    main()
