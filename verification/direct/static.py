"""Static solver of the direct back end: Newton with the analytic tangent and load stepping.

Forces and actuator voltages ramp together with the load factor lam in [0, 1].  Each step
starts from the last converged state; when Newton fails (iteration limit, a non-finite value,
a singular tangent) the increment is halved and retried, and after a success it grows back
(doubling, never past the nominal step).  Convergence is judged on the energy norm
|du . R| relative to the first iteration of the step (units of energy, so coordinates and
voltages mix consistently).
"""

from __future__ import annotations

import functools
import sys
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import reverse_cuthill_mckee

from verification.direct.model import System, build_model


class SolveError(RuntimeError):
    """A solve that could not be completed; carries the partial result."""

    def __init__(self, message, result):
        super().__init__(message)
        self.result = result


@dataclass
class StaticResult:
    system: System
    states: list = field(default_factory=list)  # (lam, u) of every converged step
    iterations: list = field(default_factory=list)
    cutbacks: int = 0
    converged: bool = False
    final_residual: float = float("nan")
    timing: dict = field(default_factory=lambda: {"total": 0.0, "assembly": 0.0, "linear_solve": 0.0})
    message: str = ""

    @property
    def u(self):
        return self.states[-1][1]


class LinearSolver:
    """Newton systems on a fixed sparsity pattern: banded LU (LAPACK gbsv) after a reverse
    Cuthill-McKee ordering when that band is narrow (strips: 2-3x faster than SuperLU for case 1),
    else MUMPS LDL^T through petsc4py (measured per solve against SciPy's SuperLU: 1.2x faster at
    756 unknowns, 3x at 2 808, 3.4-4.7x at 10 000, ~20x at 42 336), SuperLU (scipy spsolve) where
    PETSc has no MUMPS or below ``mumps_from`` unknowns.  The ordering is computed once."""

    MAX_BAND = 64
    MUMPS_FROM = 0  # unknowns

    def __init__(self, mumps_from=None):
        self.perm = None
        self.mumps_from = self.MUMPS_FROM if mumps_from is None else mumps_from
        self.mumps = None

    def solve(self, K, rhs):
        if self.perm is None:
            self.perm = reverse_cuthill_mckee(K.tocsr(), symmetric_mode=True)
            Kp = K[self.perm][:, self.perm].tocoo()
            self.band = int(np.abs(Kp.row - Kp.col).max(initial=0))
        if self.band > self.MAX_BAND and K.shape[0] >= self.mumps_from and _mumps_available():
            if self.mumps is None:
                self.mumps = MumpsLDLT()
            return self.mumps.solve(K, rhs)
        if self.band > self.MAX_BAND:
            return spla.spsolve(K.tocsc(), rhs)
        p, b = self.perm, self.band
        Kp = K[p][:, p].tocoo()
        ab = np.zeros((2 * b + 1, K.shape[0]))  # LAPACK band storage: ab[b + i - j, j] = K_ij
        ab[b + Kp.row - Kp.col, Kp.col] = Kp.data
        x = np.empty_like(rhs)
        x[p] = sla.solve_banded((b, b), ab, rhs[p], overwrite_ab=True, check_finite=False)
        return x


def _mumps_available():
    try:
        from petsc4py import PETSc
    except ImportError:
        return False
    return PETSc.Sys.hasExternalPackage("mumps")


class MumpsLDLT:
    """Symmetric (indefinite) LDL^T solves with MUMPS through petsc4py on one fixed pattern.

    The PETSc matrix and solver live as long as this object: each solve copies the new values in
    and refactors numerically, the analysis (ordering, symbolic factorization) is done once.
    (A new Mat/KSP per solve leaked ~240 MB per Newton iteration at 42 000 unknowns: 14.6 GB peak.)
    LDL^T instead of LU: the tangent is symmetric (a Hessian of Pi), and the factorization is ~30%
    cheaper.  A new pattern (another system) rebuilds the objects."""

    def __init__(self):
        self.A = None

    def _setup(self, K):
        from petsc4py import PETSc

        self.close()
        self.indptr, self.indices = K.indptr.astype(PETSc.IntType), K.indices.astype(PETSc.IntType)
        self.A = PETSc.Mat().createAIJ(size=K.shape, csr=(self.indptr, self.indices, K.data), comm=PETSc.COMM_SELF)
        self.A.setOption(PETSc.Mat.Option.SYMMETRIC, True)
        self.ksp = PETSc.KSP().create(comm=PETSc.COMM_SELF)
        self.ksp.setOperators(self.A)
        self.ksp.setType("preonly")
        pc = self.ksp.getPC()
        pc.setType("cholesky")
        pc.setFactorSolverType("mumps")
        self.b, self.x = self.A.createVecLeft(), self.A.createVecRight()

    def solve(self, K, rhs):
        K = K.tocsr()
        K.sort_indices()
        same = (self.A is not None and K.shape == self.A.getSize() and len(K.indices) == len(self.indices)
                and np.array_equal(K.indptr, self.indptr) and np.array_equal(K.indices, self.indices))
        if not same:
            self._setup(K)
        else:
            self.A.setValuesCSR(self.indptr, self.indices, K.data)
            self.A.assemble()
            self.ksp.setOperators(self.A)
        self.b.setArray(rhs)
        self.ksp.solve(self.b, self.x)
        return self.x.getArray().copy()

    def close(self):
        if self.A is not None:
            for obj in (self.ksp, self.A, self.b, self.x):
                obj.destroy()
            self.A = None

    def __del__(self):
        from petsc4py import PETSc

        if not PETSc.Sys.isFinalized():  # at interpreter exit PETSc may be gone first
            self.close()


#: Newton is at round-off when max|R| <= ROUNDOFF_FACTOR * roundoff_floor and the energy norm stagnates
ROUNDOFF_FACTOR = 10.0
STAGNATION = 1e-2


def roundoff_floor(K, q):
    """eps max_i sum_j |K_ij| |q_j| over the coordinate rows and columns (q: the first len(q) unknowns).

    The rounding of a residual in absolute coordinates: each element force is a sum of terms of
    size |K||q| that cancel (eps_m = (r_x.r_x - 1) / 2 loses the digits of r_x ~ 1).  Measured on
    case 3b at 96 x 48 and 192 x 96: max|R| stagnates at 0.3 of this value.  (The former bound
    100 eps max|K| max|q| was 130-180 times larger and stopped Newton one iteration early, 4e-8 off.)
    """
    n = len(q)
    absK = sp.csr_matrix((np.abs(K.data), K.indices, K.indptr), shape=K.shape)
    v = np.zeros(K.shape[0])
    v[:n] = np.abs(q)
    return float(np.finfo(float).eps * (absK @ v)[:n].max(initial=0.0))


def at_roundoff(rmax, energy, previous, floor):
    """True when Newton can gain nothing more: the energy norm |du.R| has stopped falling (more than
    STAGNATION times the previous iteration's; quadratic convergence falls far faster) and the residual
    max|R| = rmax is at most ROUNDOFF_FACTOR * floor().  ``floor`` computes :func:`roundoff_floor` (or
    its parallel twin); it is called only once the energy norm stagnates, off the usual Newton path."""
    return previous is not None and energy > STAGNATION * previous and rmax <= ROUNDOFF_FACTOR * floor()


def newton(system, u, lam, settings, timing, log=None, e_floor=0.0, linear=None):
    """Newton iterations at a fixed load factor; returns (u, iterations, residual norm, e0) or raises.

    Converged when |du.R| <= tolerance * max(e0, e_floor): e0 is this step's first |du.R|, e_floor
    that of the first nominal step, so that tiny cut-back steps are not asked to beat round-off.
    Also converged when the residual is at its round-off floor (:func:`at_roundoff`): under a very
    small load the floor of the absolute coordinates stops the energy norm above tolerance * e0.
    In both cases the last update is applied, so the error left is of second order in it.
    """
    e0 = previous = None
    nf = system.nf
    for it in range(1, settings.max_iterations + 1):
        t0 = time.perf_counter()
        R, K = system.residual(u, lam)
        timing["assembly"] += time.perf_counter() - t0
        rnorm = float(np.linalg.norm(R))
        if not np.isfinite(rnorm):
            raise FloatingPointError("non-finite residual")
        if rnorm == 0.0:
            return u, it - 1, rnorm, 0.0
        t0 = time.perf_counter()
        du = (linear or LinearSolver()).solve(K, -R)
        timing["linear_solve"] += time.perf_counter() - t0
        if not np.all(np.isfinite(du)):
            raise FloatingPointError("singular tangent")
        energy = abs(float(du @ R))
        e0 = energy if e0 is None else e0
        q = u[:nf]
        u = u + du
        if log:
            log(f"    newton {it:2d}  |R| = {rnorm:.3e}  |du.R| = {energy:.3e}")
        if energy <= settings.tolerance * max(e0, e_floor) or at_roundoff(np.abs(R).max(), energy, previous, functools.partial(roundoff_floor, K, q)):
            R, _ = system.residual(u, lam, tangent=False)
            return u, it, float(np.linalg.norm(R)), e0
        previous = energy
    raise FloatingPointError(f"no convergence in {settings.max_iterations} iterations")


def solve_static(scene, model=None, progress=True, stream=sys.stderr):
    """Solve a static scene with the direct back end; raises SolveError on failure."""
    t_start = time.perf_counter()
    model = model or build_model(scene)
    system = System(model, reduced=True)
    settings = scene.analysis
    res = StaticResult(system)
    linear = LinearSolver()
    log = (lambda msg: print(msg, file=stream, flush=True)) if progress else None
    u, lam = system.initial(), 0.0
    nominal = 1.0 / settings.load_steps
    dlam, cuts_in_a_row, e_floor = nominal, 0, 0.0
    while lam < 1.0 - 1e-14:
        target = min(1.0, lam + dlam)
        # secant predictor from the last two converged states
        guess = u
        if len(res.states) >= 2:
            (l1, u1), (l0, u0) = res.states[-1], res.states[-2]
            guess = u1 + (target - l1) / (l1 - l0) * (u1 - u0)
        try:
            u_new, its, rnorm, e0 = newton(system, guess, target, settings, res.timing, log, e_floor, linear)
        except (FloatingPointError, RuntimeError) as exc:
            res.cutbacks += 1
            cuts_in_a_row += 1
            if log:
                log(f"  step to lam = {target:.4f} failed ({exc}); halving the increment")
            if cuts_in_a_row > settings.max_cutbacks:
                res.timing["total"] = time.perf_counter() - t_start
                res.message = (f"static solve: Newton failed at load factor {target:.6f} after "
                               f"{settings.max_cutbacks} cut-backs ({exc}); last converged load factor {lam:.6f}")
                raise SolveError(res.message, res) from None
            dlam /= 2.0
            continue
        u, lam = u_new, target
        cuts_in_a_row = 0
        if e_floor == 0.0:
            e_floor = e0
        res.states.append((lam, u.copy()))
        res.iterations.append(its)
        res.final_residual = rnorm
        if log:
            log(f"  load step {len(res.states):3d}: lam = {lam:.4f}, {its} Newton iterations, |R| = {rnorm:.3e}")
        dlam = min(nominal, 2.0 * dlam)
    res.converged = True
    res.timing["total"] = time.perf_counter() - t_start
    return res
