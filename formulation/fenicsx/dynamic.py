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
from dolfinx import fem
from mpi4py import MPI
from petsc4py import PETSc

from formulation.fenicsx import fem_compat as fc
from formulation.fenicsx import ufl_plate as up
from formulation.fenicsx.problem import unknown_numbering
from formulation.fenicsx.static import mark_symmetric, snes_options
from verification.direct.dynamic import REFACTOR_AFTER, DynamicError, Loads, alpha_parameters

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


def _cell_index(func, ncells):
    """Indices into func.x.array of each local cell's DG0 block (cell-major, then block)."""
    V = func.function_space
    bs = V.dofmap.index_map_bs
    dofs = np.array([V.dofmap.cell_dofs(c)[0] for c in range(ncells)], dtype=np.int64)
    return (bs * dofs[:, None] + np.arange(bs)).ravel()


class DynamicProblem:
    """A PlateProblem with the mass, damping and time-dependent loads of a dynamic scene."""

    def __init__(self, problem, scene):
        self.problem, self.scene = problem, scene
        model = problem.model
        self.model = model
        self.loads = Loads(scene, model)
        self.comm = problem.comm
        self.nf, self.size = problem.nf, problem.size
        self.col_q, _ = unknown_numbering(model)
        self.lo, self.hi = problem.f.getOwnershipRange()
        # local slices of the coordinates and the voltages
        self.q_local = slice(0, max(0, min(self.hi, self.nf) - self.lo))
        self.phi_local = slice(self.q_local.stop, self.hi - self.lo)
        rows = np.arange(self.lo, self.hi, dtype=PETSc.IntType)
        self.q_rows, self.phi_rows = rows[rows < self.nf], rows[rows >= self.nf]
        ncells = len(problem.element_of)
        self._act_index = {k: _cell_index(getattr(problem.data, k), ncells) for k in ("n_act", "m_act", "w_act")}
        self.M = self._mass()
        # r as a function of its own (collapsed) space, for point values: collapsed once, not per record
        Vr, self._r_dofs = problem.V.sub(0).collapse()
        self._r = fem.Function(Vr)

    def point_displacements(self, u, points):
        """r - X at plate points, each from the first element containing it (PlateProblem.point_displacements)."""
        p = self.problem
        p.set_state(u)
        self._r.x.array[:] = p.u.x.array[self._r_dofs]
        return p.eval_points(self._r, points)

    # ------------------------------------------------------------------ set-up
    def _mass(self):
        """M = P^T M_dolfinx P (voltage rows and columns zero), the UFL mass form assembled once."""
        p, model = self.problem, self.model
        V0 = fc.function_space(p.dmesh, fc.standard_element("DG", 0))
        rho = fem.Function(V0, name="rho_A")
        per_element = np.array([model.sections[c].mass_per_area for c in model.element_cover], dtype=float)
        rho.x.array[_cell_index(rho, len(p.element_of))] = per_element[p.element_of]
        rho.x.scatter_forward()
        form = p._compile(up.mass_form(p.V, rho, p.n_gauss), "mass")
        t0 = time.perf_counter()
        Md = fem.petsc.assemble_matrix(form)
        Md.assemble()
        M = Md.PtAP(p.P)
        Md.destroy()
        p.timing["assembly"] += time.perf_counter() - t0
        return M

    def damping(self, alpha, beta):
        """C = alpha M + beta K0 (K0 the tangent in the reference state, voltage rows/columns zero); None if 0."""
        if not (alpha or beta):
            return None
        C = self.problem.tangent(self.problem.initial(), 0.0)
        C.zeroRowsColumns(self.phi_rows, diag=0.0)
        C.scale(beta)
        C.axpy(alpha, self.M, structure=PETSc.Mat.Structure.SUBSET_NONZERO_PATTERN)
        return C

    # ------------------------------------------------------------------ loads at time t
    def set_loads(self, t):
        """Actuator resultants (DG0 data, lam = 1) and point forces (the problem's load vector) at time t."""
        p = self.problem
        for name, arr in zip(("n_act", "m_act", "w_act"), self.loads.actuators(t), strict=True):
            func = getattr(p.data, name)
            func.x.array[self._act_index[name]] = np.asarray(arr)[p.element_of].ravel()
            func.x.scatter_forward()
        p.f.setArray(self.force_values(t))

    def force_values(self, t):
        """F(t) in the unknown numbering, this rank's part (zero on the voltages)."""
        F = self.loads.forces(t)
        return np.concatenate([F[self.col_q >= 0], np.zeros(self.model.num_phi)])[self.lo:self.hi]

    def residual(self, u, t, out):
        """out = dPi/du (u; t) - F(t)."""
        self.set_loads(t)
        return self.problem.residual(u, 1.0, out)

    def tangent(self, u, t, out=None):
        self.set_loads(t)
        return self.problem.tangent(u, 1.0, out)

    # ------------------------------------------------------------------ helpers on distributed vectors
    # (x.array is this rank's part; localForm() is for ghosted vectors, in parallel not a view of these)
    def zero_phi(self, x):
        x.array[self.phi_local] = 0.0
        return x

    def zero_q(self, x):
        x.array[self.q_local] = 0.0
        return x

    def q_norm(self, x):
        s = float(np.sum(x.getArray(readonly=True)[self.q_local] ** 2))
        return float(np.sqrt(self.comm.allreduce(s, op=MPI.SUM)))

    def q_max(self, x):
        return self.comm.allreduce(float(np.abs(x.getArray(readonly=True)[self.q_local]).max(initial=0.0)), op=MPI.MAX)

    def energies(self, u, v):
        """Kinetic, strain and electric (enthalpy minus strain) energy, as verification.direct.dynamic.energies
        (the loads must be set to the state's time).  Strain: the potential's form with the piezo data zeroed."""
        p = self.problem
        Mv = self.M.createVecLeft()
        self.M.mult(v, Mv)
        kinetic = 0.5 * v.dot(Mv)
        total = p.energy(u, 1.0) + p.f.dot(u) + p.work_fixed  # int [psi + w_el] dA (no point loads)
        saved = {}
        for name in ("n_act", "m_act", "w_act", "cs", "ks"):
            func = getattr(p.data, name)
            saved[name] = func.x.array.copy()
            func.x.array[:] = 0.0
        try:
            strain = p.energy(u, 1.0) + p.f.dot(u) + p.work_fixed
        finally:
            for name, arr in saved.items():
                getattr(p.data, name).x.array[:] = arr
        return {"kinetic": float(kinetic), "strain": float(strain), "electric": float(total - strain)}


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


# --------------------------------------------------------------------------- result and files
def full_coordinates(model, col_q, u):
    """q (9 * nodes, direct numbering) and phi from a gathered unknown vector."""
    q = model.q0.copy()
    q[col_q >= 0] = u[col_q[col_q >= 0]]
    nf = int((col_q >= 0).sum())
    return q, u[nf:]


def dynamic_result_of(scene, res, timing):
    """The result dict of a (possibly partial) dynamic run, in the direct back end's shape."""
    from formulation.results import dynamic_result_dict, history_entry
    from verification.direct.post import sensor_voltages

    problem = res.problem
    model = problem.model
    history = [history_entry(rec["t"], scene, rec["points"], sensor_voltages(model, rec["u"][problem.nf:]), rec) for rec in res.records]
    extra = {"mpi": {"ranks": problem.comm.size, "cells_per_rank": problem.cells_per_rank}, "dolfinx": fc.dolfinx.__version__}
    return dynamic_result_dict(scene, "fenicsx", model, problem.nf, history, res, timing, extra)


def write_dynamic_fields(path, res):
    """XDMF time series (as the direct back end's: nodal displacement, element sensor voltage); rank 0 writes."""
    from formulation.results import write_time_series
    from verification.direct.post import element_sensor_field, nodal_displacements

    problem = res.problem
    if problem.comm.rank:
        return
    model = problem.model
    col_q, _ = unknown_numbering(model)
    frames = []
    for rec in res.records:
        q, phi = full_coordinates(model, col_q, rec["u"])
        volt, _ = element_sensor_field(model, phi)
        frames.append((rec["t"], {"displacement": nodal_displacements(model, q)}, {"sensor_voltage": volt}))
    write_time_series(path, model.mesh.nodes, model.mesh.elements, frames)
