"""Benchmark: residual + tangent assembly per element, direct (Numba kernels + sparse assembly) vs FEniCSx (FFCx forms).

    python -m verification.bench.assembly [--quick] [--sizes 96,1008,10080,101376] [--repeat 3] [--json FILE]

Case 3b (two-sided actuators, exact curvature, 5 x 5 Gauss points) meshed nx x ny, at one random
deformed state (the same for both).  Direct: ``System.residual`` without and with the tangent
(element kernels + bincount CSR assembly).  FEniCSx: ``assemble_vector`` / ``assemble_matrix`` of
the compiled forms (serial), and the same through the unknown map P (R = P^T R_dolfinx,
K = P^T K_dolfinx P).  "before": the forms as ufl.derivative of the potential, applied twice
(formulation.fenicsx.ufl_plate.residual_and_tangent_ad, the code before issue 15); "now": the
written-out variations the product compiles (ufl_plate.residual_and_tangent), timed in the same run.
Also the relative difference of the two back ends' residuals and tangents (the same unknown
numbering), and of the two form sets, which must be at round-off: the timings compare the same numbers.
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


def assemble_pair(problem, R_form, K_form):
    """(vector, matrix) closures assembling two compiled forms into the problem's dolfinx vector and matrix."""
    from dolfinx import fem

    def vec():
        with problem._b.localForm() as loc:
            loc.set(0.0)
        fem.petsc.assemble_vector(problem._b, R_form)
        return problem._b

    def mat():
        problem._A.zeroEntries()
        fem.petsc.assemble_matrix(problem._A, K_form)
        problem._A.assemble()
        return problem._A

    return vec, mat


def before_forms(problem, repeat):
    """Times of the ufl.derivative forms (compiled here) and their largest relative difference from the
    product's forms (vector and matrix entries, in dolfinx's cell numbering)."""
    from formulation.fenicsx import fem_compat as fc
    from formulation.fenicsx import ufl_plate as up

    R, K = up.residual_and_tangent_ad(problem.Pi, problem.u)
    vec_ad, mat_ad = assemble_pair(problem, fc.compile_form(R, problem.jit_options)[0], fc.compile_form(K, problem.jit_options)[0])
    vec_now, mat_now = assemble_pair(problem, problem.R_form, problem.K_form)
    b_now, A_now = vec_now().getArray().copy(), dense(mat_now())
    b_ad, A_ad = vec_ad().getArray().copy(), dense(mat_ad())
    diff = max(float(np.abs(b_ad - b_now).max() / np.abs(b_ad).max()), float(abs(A_ad - A_now).max() / abs(A_ad).max()))
    t_r, _, _ = best_of(vec_ad, repeat)
    t_k, _, _ = best_of(mat_ad, repeat)
    return {"residual": t_r, "tangent": t_k}, diff


def dense(mat):
    """A PETSc matrix as scipy CSR."""
    ai, aj, av = mat.getValuesCSR()
    return sp.csr_matrix((av, aj, ai), shape=mat.getSize())


def measure(E, repeat, lam=1.0, with_before=True):
    from formulation.fenicsx.problem import PlateProblem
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
    system.residual(u, lam)  # Numba compile / warm-up
    t_dr, (Rd, _), n1 = best_of(lambda: system.residual(u, lam, tangent=False), repeat)
    t_drk, (_, Kd), n2 = best_of(lambda: system.residual(u, lam), repeat)

    problem = PlateProblem(scene)
    index, free = direct_index(problem, model)
    x = problem.new_residual_vector()
    x.setArray(u[index])
    problem.set_state(x, lam)

    vec, mat = assemble_pair(problem, problem.R_form, problem.K_form)
    vec(), mat()
    t_fr, _, n3 = best_of(vec, repeat)
    t_fk, _, n4 = best_of(mat, repeat)
    before, ad_diff = before_forms(problem, repeat) if with_before else ({}, float("nan"))
    Rf = problem.new_residual_vector()
    t_fpr, _, _ = best_of(lambda: problem.residual(x, lam, Rf), repeat)
    Kf = problem.tangent(x, lam)
    t_fpk, _, _ = best_of(lambda: problem.tangent(x, lam, Kf), repeat)
    # agreement on the free unknowns (serial: the PETSc vector / matrix is the whole system)
    k = index[free]
    r = Rf.getArray(readonly=True)[free]
    Rd = Rd[k]
    Kf_sp = dense(Kf)[free][:, free]
    Kd = Kd.tocsr()[k][:, k]
    dK = abs(Kf_sp - Kd).max() / abs(Kd).max()
    # the round-off floor of a residual in absolute coordinates (formulation.algorithms.newton); it grows
    # under refinement, so relative differences grow with it
    floor = tangent_floor(Kd, u[k], k < model.num_q)
    return {"elements": E, "grid": [nx, ny], "unknowns": system.size,
            "direct": {"residual": t_dr, "residual_tangent": t_drk},
            "fenicsx": {"residual": t_fr, "tangent": t_fk, "residual_tangent": t_fr + t_fk,
                        "residual_via_P": t_fpr, "tangent_via_P": t_fpk},
            "fenicsx_before": dict(before, residual_tangent=sum(before.values()) if before else float("nan")),
            "before_now_rel_diff": ad_diff,
            "residual_rel_diff": float(np.linalg.norm(r - Rd) / np.linalg.norm(Rd)),
            "tangent_rel_diff": float(dK), "residual_diff_over_roundoff": float(np.abs(r - Rd).max() / floor),
            "runs": min(n1, n2, n3, n4)}


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m verification.bench.assembly", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="96 and 288 elements")
    ap.add_argument("--sizes", default="96,1008,10080,101376")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-before", action="store_true", help="skip the forms of before issue 15")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    sizes = [96, 288] if args.quick else [int(s) for s in args.sizes.split(",")]
    header("assembly: residual + tangent per element, case 3b, exact curvature, 5 x 5 Gauss points"
           f" (kernel {os.environ.get('ANCF_KERNEL', 'default')})")
    print(f"{'E':>7} {'unknowns':>9} | {'direct R':>9} {'R+K':>9} {'us/el':>7} | {'FFCx R':>9} {'K':>9} {'us/el':>7} | "
          f"{'before':>7} | {'via P R+K':>9} | {'now/dir':>7} {'before/dir':>10} | {'|dR|/|R|':>9} {'max|dK|/max|K|':>14} "
          f"{'floor':>6} {'bef-now':>8}", flush=True)
    rows = []
    for E in sizes:
        r = measure(E, args.repeat, with_before=not args.no_before)
        rows.append(r)
        d, f, b = r["direct"], r["fenicsx"], r["fenicsx_before"]
        print(f"{E:7d} {r['unknowns']:9d} | {d['residual']:9.4f} {d['residual_tangent']:9.4f} "
              f"{1e6 * d['residual_tangent'] / E:7.1f} | {f['residual']:9.4f} {f['tangent']:9.4f} "
              f"{1e6 * f['residual_tangent'] / E:7.1f} | {1e6 * b['residual_tangent'] / E:7.1f} | "
              f"{f['residual_via_P'] + f['tangent_via_P']:9.4f} | {f['residual_tangent'] / d['residual_tangent']:7.2f} "
              f"{b['residual_tangent'] / d['residual_tangent']:10.2f} | {r['residual_rel_diff']:9.1e} {r['tangent_rel_diff']:14.1e} "
              f"{r['residual_diff_over_roundoff']:6.2f} {r['before_now_rel_diff']:8.1e}", flush=True)
    Es = [r["elements"] for r in rows]
    p_d = fitted_exponent(Es, [r["direct"]["residual_tangent"] for r in rows])
    p_f = fitted_exponent(Es, [r["fenicsx"]["residual_tangent"] for r in rows])
    print(f"fitted exponent of R+K cost vs elements: direct {p_d:.2f}, FEniCSx {p_f:.2f} (1 = linear)")
    print("(seconds, best of --repeat; us/el = R+K per element; now/dir, before/dir = the FFCx forms' R+K time over the "
          "direct back end's R+K, now and with the ufl.derivative forms of before issue 15; floor: max|dR| over "
          "eps max|K| max|q|, the residual's round-off level in absolute coordinates; bef-now: largest relative "
          "difference of the two FFCx form sets' vector and matrix)")
    write_json(args.json, {"benchmark": "assembly", "rows": rows, "exponent": {"direct": p_d, "fenicsx": p_f}})
    return rows


if __name__ == "__main__":
    main()
