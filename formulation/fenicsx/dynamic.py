"""Dynamics of the FEniCSx back end: the direct back end's generalized alpha on PETSc objects.

    M a + C v + dPi/dq (q, phi; t) = 0,   dPi/dphi_s (q, phi; t) = 0

Everything numerical is that of verification.direct.dynamic (its docstring has the equations):
Chung-Hulbert parameters from rho_inf (alpha_parameters), residual at q_{n+1-af}, inertia at
a_{n+1-am}, loads and actuator voltages at t_{n+1-af}, sensor voltages algebraic (no inertia),
consistent initial acceleration and sensor voltages, Rayleigh damping C = alpha M + beta K0,
predictor q_{n+1} = q_n, modified Newton (the LU of the effective tangent
(1-am)/(beta h^2) M + (1-af) K (+ (1-af) gamma/(beta h) C) kept while it converges within
REFACTOR_AFTER iterations and while the step size stays), the same convergence test, cut-back /
regrowth or adaptive steps, steps ending on the output times, energies and work.

Here M = P^T M_dolfinx P with M_dolfinx the UFL mass form (formulation.fenicsx.ufl_plate.mass_form, rho_A
per cell from the model's sections), assembled once; dPi/du and K are the PlateProblem's compiled
forms.  The time-dependent data are set per evaluation: the actuator resultants (DG0 n_act, m_act,
w_act = sum over histories of f_h(t) n_h, f_h(t) m_h, f_h(t)^2 w_h, with lam = 1) and the point
forces (the problem's load vector = F(t) in the unknown numbering).  The Newton loop is our own on
PETSc vectors and matrices (a KSP preonly/LU reused across iterations and steps), so it stops on
the same iterate as the direct one and runs unchanged under MPI.  Output files: result.json (with
the "history" list of verification.direct.run.dynamic_result_of), history.csv, and plate.xdmf, the
direct back end's XDMF time series (nodal displacement, element sensor voltage) from the gathered
states, written by rank 0.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field

import numpy as np
from mpi4py import MPI
from petsc4py import PETSc

from formulation.algorithms.generalized_alpha import REFACTOR_AFTER, DynamicError, alpha_parameters
from formulation.fenicsx.static import mark_symmetric, snes_options

OPTIONS_PREFIX = "ancf_dyn_"


@dataclass
class FenicsxDynamicResult:
    """Recorded states (gathered unknown vectors, on every rank) and the run's counters."""

    problem: object
    records: list = field(default_factory=list)  # dicts: t, u (numpy, all unknowns), points, energies
    steps: int = 0
    rejected: int = 0
    iterations: list = field(default_factory=list)
    converged: bool = False
    message: str = ""
    timing: dict = field(default_factory=lambda: {"total": 0.0, "assembly": 0.0, "linear_solve": 0.0})


class LinearSolver:
    """The static solver's KSP choice (formulation.fenicsx.static.snes_options without the SNES keys):
    by default preonly + LDL^T (MUMPS) or LU (SuperLU_dist / PETSc), refactored only when its operator is
    re-assembled, so the factorisation is kept across iterations and steps (modified Newton).
    ([analysis] linear_solver = "iterative" keeps the preconditioner instead; CG needs
    ``-ksp_type minres`` for sensor scenes, whose voltage block is indefinite.)"""

    def __init__(self, comm, settings, petsc_options=None):
        self.ksp = PETSc.KSP().create(comm)
        self.ksp.setOptionsPrefix(OPTIONS_PREFIX)
        self.options = {k: v for k, v in snes_options(comm, settings, petsc_options).items() if not k.startswith("snes_")}
        db = PETSc.Options()
        for key, val in self.options.items():
            db[OPTIONS_PREFIX + key] = val
        self.ksp.setFromOptions()

    def set_operator(self, A):
        mark_symmetric(A)
        self.ksp.setOperators(A)

    def solve(self, b, x):
        """x = A^-1 b; False when the factorisation or the solve failed."""
        try:
            self.ksp.solve(b, x)
        except PETSc.Error:
            return False
        return self.ksp.getConvergedReason() >= 0

    def reason(self):
        names = {v: k for k, v in vars(PETSc.KSP.ConvergedReason).items() if isinstance(v, int)}
        r = self.ksp.getConvergedReason()
        return f"KSP {names.get(r, r)}; {self.options.get('ksp_type')} + {self.options.get('pc_type')}"

    def close(self):
        db = PETSc.Options()
        for key in self.options:
            db.delValue(OPTIONS_PREFIX + key)
        self.ksp.destroy()


def solve_dynamic(dyn, settings, points=(), progress=True, petsc_options=None, stream=sys.stderr, initial_state=None):
    """Integrate a dynamic scene; raises DynamicError (with the partial result) on failure."""
    t_start = time.perf_counter()
    problem = dyn.problem
    assembly0 = problem.timing["assembly"]
    log = (lambda msg: print(msg, file=stream, flush=True)) if progress and dyn.comm.rank == 0 else None
    lin = LinearSolver(dyn.comm, settings, petsc_options)
    res = FenicsxDynamicResult(problem)
    try:
        _integrate(dyn, settings, points, lin, res, log, initial_state)
    except DynamicError:
        _finish(res, problem, t_start, assembly0)
        raise
    finally:
        lin.close()
    _finish(res, problem, t_start, assembly0)
    return res


def _finish(res, problem, t_start, assembly0):
    res.timing["total"] = time.perf_counter() - t_start
    res.timing["assembly"] = problem.timing["assembly"] - assembly0


def _integrate(dyn, an, points, lin, res, log, initial_state):
    """The time-stepping loop of solve_dynamic (verification.direct.dynamic.solve_dynamic, step by step)."""
    problem, M = dyn.problem, dyn.M
    am, af, gamma, beta = alpha_parameters(an.rho_inf)
    C = dyn.damping(an.rayleigh_alpha, an.rayleigh_beta)
    u = problem.initial() if initial_state is None else initial_state.copy()
    new = u.duplicate

    def newmark(u_new, u_old, v_old, a_old, h):
        """a_{n+1}, v_{n+1} from q_{n+1} (Newmark relations; voltages have no rates)."""
        # a_new = (u_new - u_old - h v_old) / (beta h^2) - (1/(2 beta) - 1) a_old
        a_new = u_new.copy()
        a_new.axpy(-1.0, u_old)
        a_new.axpy(-h, v_old)
        a_new.scale(1.0 / (beta * h * h))
        a_new.axpy(-(0.5 / beta - 1.0), a_old)
        dyn.zero_phi(a_new)
        # v_new = v_old + h ((1 - gamma) a_old + gamma a_new)
        v_new = v_old.copy()
        v_new.axpy(h * (1.0 - gamma), a_old)
        v_new.axpy(h * gamma, a_new)
        return a_new, v_new

    R, work_vec, u_a = new(), new(), new()
    K = None  # the effective tangent (the KSP's operator)

    def residual(u_new, u_old, v_old, a_old, t_old, h, tangent):
        nonlocal K
        a_new, v_new = newmark(u_new, u_old, v_old, a_old, h)
        # u_a = (1 - af) u_new + af u_old, t_a = t_old + (1 - af) h
        u_old.copy(u_a)
        u_a.scale(af)
        u_a.axpy(1.0 - af, u_new)
        t_a = t_old + (1.0 - af) * h
        dyn.residual(u_a, t_a, R)
        # R += M ((1 - am) a_new + am a_old)  [+ C ((1 - af) v_new + af v_old)]
        a_old.copy(work_vec)
        work_vec.scale(am)
        work_vec.axpy(1.0 - am, a_new)
        M.multAdd(work_vec, R, R)
        if C is not None:
            v_old.copy(work_vec)
            work_vec.scale(af)
            work_vec.axpy(1.0 - af, v_new)
            C.multAdd(work_vec, R, R)
        if tangent:
            K = dyn.tangent(u_a, t_a, K)
            K.scale(1.0 - af)
            K.axpy((1.0 - am) / (beta * h * h), M, structure=PETSc.Mat.Structure.SUBSET_NONZERO_PATTERN)
            if C is not None:
                K.axpy((1.0 - af) * gamma / (beta * h), C, structure=PETSc.Mat.Structure.SUBSET_NONZERO_PATTERN)
        return a_new, v_new

    # consistent initial acceleration (and sensor voltages) at t = 0
    v = dyn.zero_q(dyn.zero_phi(new()))
    dyn.residual(u, 0.0, R)
    if dyn.model.num_phi:  # sensor voltages consistent with the initial shape: K_pp dphi = -R_p
        Kpp = dyn.tangent(u, 0.0)
        Kpp.zeroRowsColumns(dyn.q_rows, diag=1.0)
        b = dyn.zero_q(-R)
        dphi = new()
        lin.set_operator(Kpp)
        if not lin.solve(b, dphi):
            res.message = f"dynamic solve: the linear solve for the initial sensor voltages failed ({lin.reason()})"
            raise DynamicError(res.message, res)
        u.axpy(1.0, dyn.zero_q(dphi))
        dyn.residual(u, 0.0, R)
        Kpp.destroy()
    Mff = M.copy()
    Mff.zeroRowsColumns(dyn.phi_rows, diag=1.0)
    a = new()
    lin.set_operator(Mff)
    if not lin.solve(dyn.zero_phi(-R), a):
        res.message = f"dynamic solve: the linear solve for the initial acceleration failed ({lin.reason()})"
        raise DynamicError(res.message, res)
    dyn.zero_phi(a)
    Mff.destroy()
    t, work = 0.0, 0.0

    def record(t, u, v):
        dyn.set_loads(t)
        e = dyn.energies(u, v)
        e["work"] = work
        res.records.append({"t": t, "u": problem.gather(u), "points": dyn.point_displacements(u, points), **e})

    record(0.0, u, v)
    dt_out = an.output_interval or an.time_step
    next_out = dt_out
    h_max = an.time_step
    h_min = an.min_time_step or an.time_step / 2**an.max_cutbacks
    h = h_max
    have_lu, lu_h = False, None  # the KSP holds the LU of K (modified Newton)
    k_scale = 0.0
    du = new()
    while t < an.end_time * (1 - 1e-12):
        h_try = min(h, next_out - t, an.end_time - t)
        ok, its = False, 0
        u_new = u.copy()  # predictor q_{n+1} = q_n (as the direct back end)
        e0 = None
        rnorm = float("nan")
        if have_lu and lu_h != h_try:
            have_lu = False  # the effective tangent depends on the step
        for its in range(1, an.max_iterations + 1):  # noqa: B007  (its is reported after the loop)
            if have_lu and its > REFACTOR_AFTER:
                have_lu = False  # modified Newton is slow here: refresh the tangent
            fresh = not have_lu
            residual(u_new, u, v, a, t, h_try, tangent=fresh)
            rnorm = R.norm()
            if not np.isfinite(rnorm):
                break
            t0 = time.perf_counter()
            if fresh:
                lin.set_operator(K)
                lu_h, have_lu = h_try, True
                k_scale = dyn.comm.allreduce(float(np.abs(K.getValuesCSR()[2]).max(initial=0.0)), op=MPI.MAX)
            R.scale(-1.0)
            solved = lin.solve(R, du)
            R.scale(-1.0)
            res.timing["linear_solve"] += time.perf_counter() - t0
            if not solved or not np.isfinite(du.norm()):
                have_lu = False
                break
            energy = abs(du.dot(R))
            e0 = energy if e0 is None else e0
            u_new.axpy(1.0, du)
            # round-off floor, trusted only after an exact Newton update (verification.direct.dynamic)
            floor = 100 * np.finfo(float).eps * k_scale * dyn.q_max(u_new)
            if energy <= an.tolerance * e0 or energy == 0.0 or (fresh and R.norm(PETSc.NormType.NORM_INFINITY) <= floor):
                ok = True
                break
        if not ok:
            have_lu = False
        if ok:
            a_new, v_new = newmark(u_new, u, v, a, h_try)
            if an.adaptive:
                diff = a_new.copy()
                diff.axpy(-1.0, a)
                err = h_try**2 * abs(beta - 1.0 / 6.0) * dyn.q_norm(diff)
                diff = u_new.copy()
                diff.axpy(-1.0, u)
                scale = max(dyn.q_norm(diff), 1e-12 * dyn.q_norm(u))
                if err > an.error_tolerance * scale and h_try > h_min * (1 + 1e-9):
                    res.rejected += 1
                    h = max(0.5 * h_try, h_min)
                    continue
                if err < 0.1 * an.error_tolerance * scale:
                    h = min(1.5 * h_try, h_max)
        else:
            res.rejected += 1
            if h_try <= h_min * (1 + 1e-9):
                res.message = (f"dynamic solve: Newton failed at t = {t + h_try:.6g} s with the smallest step "
                               f"{h_try:.3g} s; last converged time {t:.6g} s")
                raise DynamicError(res.message, res)
            h = max(0.5 * h_try, h_min)
            if log:
                log(f"  step to t = {t + h_try:.6g} s failed; time step halved to {h:.3g} s")
            continue
        # work of the forces as the scheme applies them: F(t_{n+1-af}) . (q_{n+1} - q_n)
        diff = u_new.copy()
        diff.axpy(-1.0, u)
        F = diff.duplicate()
        F.setArray(dyn.force_values(t + (1.0 - af) * h_try))
        work += float(F.dot(diff))
        t += h_try
        u, v, a = u_new, v_new, a_new
        res.steps += 1
        res.iterations.append(its)
        if not an.adaptive and h < h_max:
            h = min(2.0 * h, h_max)  # regrowth after a cut-back
        if t >= next_out * (1 - 1e-9) or t >= an.end_time * (1 - 1e-12):
            record(t, u, v)
            next_out += dt_out
            if log:
                r = res.records[-1]
                log(f"  t = {t:.5g} s  step {res.steps}  h = {h_try:.3g} s  {its} Newton its  "
                    f"last |R| = {rnorm:.2e}  T = {r['kinetic']:.4e} U = {r['strain']:.4e} W = {r['work']:.4e} J")
    res.converged = True
