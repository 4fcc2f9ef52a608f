"""Static solver of the direct back end: Newton with the analytic tangent inside the shared load stepping.

The load stepping (secant predictor, cut-back and regrowth) is formulation.algorithms.stepping and
the Newton stop test formulation.algorithms.newton (the energy norm |du . R| relative to the first
iteration of the step, or the residual at its round-off floor), both shared with the FEniCSx back
end; here are this back end's own Newton loop and linear algebra (banded LU, MUMPS LDL^T, SuperLU),
which keeps its factorization across iterations and load steps while the shared
formulation.algorithms.stepping.TangentReuse says so (modified Newton).
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import reverse_cuthill_mckee

from formulation.algorithms import linesearch
from formulation.algorithms.newton import StopTest, roundoff_floor
from formulation.algorithms.stepping import LoadSteppingRun, SolveError, TangentReuse, step_loads
from formulation.progress import reporter
from verification.direct.model import System, build_model

__all__ = ["LinearSolver", "MumpsLDLT", "SolveError", "StaticResult", "newton", "solve_static", "tangent_floor"]


@dataclass
class StaticResult(LoadSteppingRun):
    """The converged load steps (and the shared counters of formulation.algorithms.stepping)."""

    system: System = None
    states: list = field(default_factory=list)  # (lam, u) of every converged step

    @property
    def u(self):
        return self.states[-1][1]


class LinearSolver:
    """Newton systems on a fixed sparsity pattern: banded LU (LAPACK gbtrf / gbtrs) after a reverse
    Cuthill-McKee ordering when that band is narrow (strips: 2-3x faster than SuperLU for case 1),
    else MUMPS LDL^T through petsc4py (measured per solve against SciPy's SuperLU: 1.2x faster at
    756 unknowns, 3x at 2 808, 3.4-4.7x at 10 000, ~20x at 42 336), SuperLU (scipy splu) where
    PETSc has no MUMPS or below ``mumps_from`` unknowns.  The ordering is computed once.
    :meth:`factor` keeps the factorization, :meth:`solve_factored` solves with it (modified Newton)."""

    MAX_BAND = 64
    MUMPS_FROM = 0  # unknowns

    def __init__(self, mumps_from=None, symmetric=True):
        self.perm = None
        self.mumps_from = self.MUMPS_FROM if mumps_from is None else mumps_from
        self.mumps = None
        self.kept = None  # ("banded", lu, piv) or ("superlu", splu) or ("mumps",)
        self.symmetric = symmetric  # False (a follower load): MUMPS LU instead of LDL^T

    def factor(self, K):
        if self.perm is None:
            self.perm = reverse_cuthill_mckee(K.tocsr(), symmetric_mode=True)
            Kp = K[self.perm][:, self.perm].tocoo()
            self.band = int(np.abs(Kp.row - Kp.col).max(initial=0))
        if self.band > self.MAX_BAND and K.shape[0] >= self.mumps_from and mumps_available():
            if self.mumps is None:
                self.mumps = MumpsLDLT(self.symmetric)
            self.mumps.factor(K)
            self.kept = ("mumps",)
        elif self.band > self.MAX_BAND:
            self.kept = ("superlu", spla.splu(K.tocsc()))
        else:
            p, b = self.perm, self.band
            Kp = K[p][:, p].tocoo()
            ab = np.zeros((3 * b + 1, K.shape[0]))  # LAPACK gbtrf storage: ab[2b + i - j, j] = K_ij (b rows for fill)
            ab[2 * b + Kp.row - Kp.col, Kp.col] = Kp.data
            lu, piv, info = sla.lapack.dgbtrf(ab, b, b, overwrite_ab=True)
            self.kept = ("banded", lu, piv, info)

    def solve_factored(self, rhs):
        """K^-1 rhs with the last factorization (NaN where LAPACK found K singular)."""
        kind = self.kept[0]
        if kind == "mumps":
            return self.mumps.solve_factored(rhs)
        if kind == "superlu":
            return self.kept[1].solve(rhs)
        _, lu, piv, info = self.kept
        if info > 0:
            return np.full_like(rhs, np.nan)
        p, b = self.perm, self.band
        x = np.empty_like(rhs)
        x[p] = sla.lapack.dgbtrs(lu, b, b, rhs[p], piv)[0]
        return x

    def solve(self, K, rhs):
        self.factor(K)
        return self.solve_factored(rhs)


def mumps_available():
    try:
        from petsc4py import PETSc
    except ImportError:
        return False
    return PETSc.Sys.hasExternalPackage("mumps")


#: MUMPS's fill-reducing ordering: ICNTL(7) = 7, MUMPS's own choice: on Debian 12 AMF below ~10^4 unknowns and
#: PORD above (INFOG(7), measured at 16 / 3 600 / 90 000), PORD being the measured best at size (below);
#: Debian 13's MUMPS has METIS to pick from.  Not PORD (4) by force: Debian 13's PORD ends the
#: process (exit 255, "orderMinPriority: no valid number of stages in multisector") on the
#: 2-element strip's dynamic system.  PORD was
#: measured against AMF (2), AMD (0) and QAMD (6) on the case 3b tangents, 2 808 to 167 616 unknowns
#: (verification/bench/orderings.py, reports/bench/orderings.txt): the same fill within 10 %, no
#: faster numeric factorization (AMF 1.06x, AMD 1.37x PORD's time at 167 616 unknowns); Debian 12's
#: MUMPS 5.5 has no METIS / SCOTCH (3 and 5 fall back to PORD)
MUMPS_ORDERING = 7


class MumpsLDLT:
    """Symmetric (indefinite) LDL^T solves with MUMPS through petsc4py on one fixed pattern.

    The PETSc matrix and solver live as long as this object: :meth:`factor` copies the new values in
    and refactors numerically, the analysis (ordering, symbolic factorization) is done once;
    :meth:`solve_factored` reuses the last factorization (modified Newton).
    (A new Mat/KSP per solve leaked ~240 MB per Newton iteration at 42 000 unknowns: 14.6 GB peak.)
    LDL^T instead of LU: the tangent is symmetric (a Hessian of Pi), and the factorization is ~30%
    cheaper.  A new pattern (another system) rebuilds the objects."""

    def __init__(self, symmetric=True):
        self.A = None
        self.symmetric = symmetric  # False: LU (an unsymmetric tangent, e.g. a follower pressure's)

    def _setup(self, K):
        from petsc4py import PETSc

        self.close()
        self.indptr, self.indices = K.indptr.astype(PETSc.IntType), K.indices.astype(PETSc.IntType)
        # the matrix keeps these arrays as its own (no copy): a new factorization writes its values into
        # self.data (setValuesCSR searched every row's columns: 0.96 ms of case 4's 3.8 ms factorization)
        self.data = np.array(K.data, dtype=PETSc.ScalarType)
        self.A = PETSc.Mat().createAIJWithArrays(size=K.shape, csr=(self.indptr, self.indices, self.data), comm=PETSc.COMM_SELF)
        self.A.setOption(PETSc.Mat.Option.SYMMETRIC, self.symmetric)
        self.ksp = PETSc.KSP().create(comm=PETSc.COMM_SELF)
        self.ksp.setOperators(self.A)
        self.ksp.setType("preonly")
        pc = self.ksp.getPC()
        pc.setType("cholesky" if self.symmetric else "lu")
        pc.setFactorSolverType("mumps")
        pc.setFactorSetUpSolverType()
        pc.getFactorMatrix().setMumpsIcntl(7, MUMPS_ORDERING)
        self.b, self.x = self.A.createVecLeft(), self.A.createVecRight()

    def factor(self, K):
        """LDL^T of the SciPy matrix K (numeric only when its pattern is the last one's).
        Raises RuntimeError (PETSc.Error) when MUMPS refuses it (a singular matrix)."""
        K = K.tocsr()
        K.sort_indices()
        same = (self.A is not None and K.shape == self.A.getSize() and len(K.indices) == len(self.indices)
                and np.array_equal(K.indptr, self.indptr) and np.array_equal(K.indices, self.indices))
        if not same:
            self._setup(K)
        else:
            self.data[:] = K.data
            self.A.assemble()  # a new state of the matrix: the next set-up refactors
            self.ksp.setOperators(self.A)
        self.ksp.setUp()

    def solve_factored(self, rhs):
        """K^-1 rhs with the last factorization."""
        self.b.setArray(rhs)
        self.ksp.solve(self.b, self.x)
        return self.x.getArray().copy()

    def solve(self, K, rhs):
        self.factor(K)
        return self.solve_factored(rhs)

    def close(self):
        if self.A is not None:
            for obj in (self.ksp, self.A, self.b, self.x):
                obj.destroy()
            self.A = None

    def __del__(self):
        try:
            from petsc4py import PETSc
        except ImportError:  # the interpreter is shutting down
            return
        if not PETSc.Sys.isFinalized():  # at interpreter exit PETSc may be gone first
            self.close()


def tangent_floor(K, u, q_mask):
    """The shared round-off floor (formulation.algorithms.newton.roundoff_floor) of a SciPy tangent K at u."""
    return roundoff_floor(lambda x: abs(K) @ x, u, q_mask)


def newton(system, u, lam, settings, timing, stop, log=None, linear=None, counts=None, reuse=None):
    """Newton iterations at a fixed load factor; returns (u, iterations, residual norm) or raises.

    Stops when the shared StopTest (formulation.algorithms.newton) says so: the energy norm |du.R|
    relative to the step's first one (or the first step's), or the residual at its round-off floor.
    ``reuse`` (formulation.algorithms.stepping.TangentReuse; default: full Newton) says when the
    tangent is assembled and factored, otherwise the last factorization of ``linear`` is tried, and
    whether an update from it is taken.
    A step that is not the last goes the shared line search's length along du
    (formulation.algorithms.linesearch: the full step unless it raises the potential); ``counts``
    (a LoadSteppingRun) counts the shortened steps in ``line_searches`` and the factorizations.
    """
    q_mask = system.q_mask
    search = linesearch.applies(system.model.num_phi, system.model.scene.has_follower)
    linear = linear or LinearSolver()
    reuse = reuse or TangentReuse(enabled=False)
    reuse.start(settings.max_iterations)
    for it in range(1, settings.max_iterations + 1):
        fresh = reuse.fresh()
        t0 = time.perf_counter()
        R, K, pi = system.residual_and_energy(u, lam, tangent=fresh)
        timing["assembly"] += time.perf_counter() - t0
        rnorm = float(np.linalg.norm(R))
        if not np.isfinite(rnorm):
            raise FloatingPointError("non-finite residual")
        if rnorm == 0.0:
            reuse.converged()
            return u, it - 1, rnorm
        t0 = time.perf_counter()
        if fresh:
            linear.factor(K)
            if counts is not None:
                counts.factorizations += 1
        du = linear.solve_factored(-R)
        timing["linear_solve"] += time.perf_counter() - t0
        if not np.all(np.isfinite(du)):
            raise FloatingPointError("singular tangent")
        energy = abs(float(du @ R))
        if not reuse.accept(energy):
            if log:
                log(f"    newton {it:2d}  |R| = {rnorm:.3e}  |du.R| = {energy:.3e} from the kept factorization: "
                    "too little contraction, not taken")
            continue
        if log:
            log(f"    newton {it:2d}  |R| = {rnorm:.3e}  |du.R| = {energy:.3e}" + ("" if fresh else "  (kept factorization)"))
        if stop.converged(energy, np.abs(R).max(), functools.partial(tangent_floor, K, u, q_mask), exact=fresh):
            R, _ = system.residual(u + du, lam, tangent=False)
            reuse.converged()
            return u + du, it, float(np.linalg.norm(R))
        alpha = _step_length(system, u, du, lam, pi, float(R @ du), timing) if search else 1.0
        if alpha != 1.0:
            if counts is not None:
                counts.line_searches += 1
            if log:
                log(f"    line search: step length {alpha:.3g} (the full step raises the potential)")
        u = u + alpha * du
    raise FloatingPointError(f"no convergence in {settings.max_iterations} iterations")


def _step_length(system, u, du, lam, pi0, slope, timing):
    """The shared line search's step length along du (one energy evaluation when the full step is kept)."""
    t0 = time.perf_counter()
    with np.errstate(over="ignore", invalid="ignore"):
        pi1 = float(system.energy(u + du, lam))
        alpha, _ = linesearch.step_length(lambda a: float(system.energy(u + a * du, lam)), pi0, pi1, slope)
    timing["assembly"] += time.perf_counter() - t0
    return alpha


def solve_static(scene, model=None, progress=True, stream=None, modified_newton=True):
    """Solve a static scene with the direct back end (the shared load stepping,
    formulation.algorithms.stepping; ``modified_newton=False``: a factorization every iteration);
    raises SolveError on failure."""
    t_start = time.perf_counter()
    model = model or build_model(scene)
    system = System(model, reduced=True)
    settings = scene.analysis
    res = StaticResult(system=system)
    linear = LinearSolver(symmetric=not scene.has_follower)
    stop = StopTest(settings.tolerance)
    reuse = TangentReuse(enabled=modified_newton)
    report = reporter(progress, stream=stream)  # formulation.progress
    log = report.newton_log

    def solve_at(guess, lam):
        system.prescribe(lam)  # prescribed support displacements at lam d
        return newton(system, guess, lam, settings, res.timing, stop, log, linear, res, reuse)

    def on_step(lam, u, its, rnorm):
        res.states.append((lam, u.copy()))
        system.accept(u)  # the moments' angle branch

    if model.moments is not None:
        model.moments.reset()
    try:
        step_loads(solve_at, system.initial(), settings.load_steps, settings.max_cutbacks, res, stop, on_step=on_step, progress=report,
                   adaptive=settings.load_stepping == "adaptive")
    finally:
        res.timing["total"] = time.perf_counter() - t_start
    return res
