"""Dynamics of the direct back end: generalized-alpha (Chung-Hulbert) with Newton per step.

    M a + C v + dPi/dq (q, phi; t) = 0,   dPi/dphi_s (q, phi; t) = 0     (paper eq. 54)

M is the constant ANCF mass matrix (layer densities through the thickness), C = alpha M + beta K0
optional Rayleigh damping (K0 the tangent in the reference state), Pi includes the external work
of the forces F(t) and the actuator voltages V(t) (histories, :mod:`formulation.physics.histories`).
Sensor voltages have no inertia: their equation is algebraic.  Generalized alpha, with the one
parameter rho_inf in [0, 1] (rho_inf = 1: no numerical dissipation, the trapezoidal rule):

    alpha_m = (2 rho - 1) / (rho + 1), alpha_f = rho / (rho + 1),
    gamma = 1/2 - alpha_m + alpha_f,   beta = (1 - alpha_m + alpha_f)^2 / 4,
    residual at q_{n+1-af} = (1 - af) q_{n+1} + af q_n, inertia at a_{n+1-am}, loads at t_{n+1-af}.

Newton per step is *modified*: the LU of the effective tangent (1-am)/(beta h^2) M + (1-af) K (+ C)
is reused while it converges within REFACTOR_AFTER iterations (in dynamics the mass term dominates
it and it changes slowly), refreshed otherwise; the converged state is the same, to tolerance.
Fixed steps with Newton-failure cut-back and regrowth, or adaptive steps from the local error
estimate e = h^2 (beta - 1/6) (a_{n+1} - a_n) (Zienkiewicz-Xie).  Steps end on the output times.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from verification.direct.model import System, build_model, element_kernels, element_mass, strain_energy

#: modified Newton: the effective tangent's LU is reused across iterations and steps and refreshed
#: when a step needs more than this many iterations, when the step size changes, or after a failure
REFACTOR_AFTER = 8


class DynamicError(RuntimeError):
    def __init__(self, message, result):
        super().__init__(message)
        self.result = result


def alpha_parameters(rho_inf):
    """(alpha_m, alpha_f, gamma, beta) of Chung-Hulbert for a spectral radius rho_inf."""
    am = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0)
    af = rho_inf / (rho_inf + 1.0)
    return am, af, 0.5 - am + af, 0.25 * (1.0 - am + af) ** 2


@dataclass
class DynamicResult:
    system: System
    records: list = field(default_factory=list)  # dicts: t, u, v, energies
    steps: int = 0
    rejected: int = 0
    iterations: list = field(default_factory=list)
    converged: bool = False
    message: str = ""
    timing: dict = field(default_factory=lambda: {"total": 0.0, "assembly": 0.0, "linear_solve": 0.0})


class Loads:
    """External forces and actuator resultants at time t, from the scene's histories."""

    def __init__(self, scene, model):
        self.scene, self.model = scene, model

    def forces(self, t):
        return sum((self.scene.history(h)(t) * f for h, f in self.model.load_groups.items()), np.zeros(self.model.num_q))

    def actuators(self, t):
        E = self.model.mesh.num_elements
        n, m, w = np.zeros((E, 3)), np.zeros((E, 3)), np.zeros(E)
        for h, (nh, mh, wh) in self.model.actuator_groups.items():
            f = self.scene.history(h)(t)
            n, m, w = n + f * nh, m + f * mh, w + f * f * wh
        return n, m, w


def energies(system, loads, u, v, M, t):
    """Kinetic, strain and electric (enthalpy minus strain) energy of a state."""
    model = system.model
    qe, phie = system.element_state(u)
    act = loads.actuators(t)
    total = element_kernels(model, qe, phie, 1.0, tangent=False, act=act)[0].sum()
    strain = strain_energy(model, qe).sum()
    return {"kinetic": 0.5 * float(v @ (M @ v)), "strain": float(strain), "electric": float(total - strain)}


def solve_dynamic(scene, model=None, progress=True, stream=sys.stderr, initial_state=None):
    """Integrate a dynamic scene; raises DynamicError (with the partial result) on failure."""
    t_start = time.perf_counter()
    model = model or build_model(scene)
    system = System(model, reduced=True)
    an = scene.analysis
    am, af, gamma, beta = alpha_parameters(an.rho_inf)
    loads = Loads(scene, model)
    res = DynamicResult(system)
    log = (lambda msg: print(msg, file=stream, flush=True)) if progress else None
    nf, n = system.nf, system.size

    # mass (zero rows for the voltages, which have no inertia) and Rayleigh damping
    M = system.matrix(element_mass(model)).tocsr()
    u = system.initial() if initial_state is None else initial_state.copy()
    C = None
    if an.rayleigh_alpha or an.rayleigh_beta:
        K0 = system.residual(system.initial(), 0.0)[1].tolil()
        K0[nf:, :] = 0.0
        K0[:, nf:] = 0.0
        C = (an.rayleigh_alpha * M + an.rayleigh_beta * K0.tocsr()).tocsr()

    def newmark(u_new, u_old, v_old, a_old, h):
        """a_{n+1}, v_{n+1} from q_{n+1} (Newmark relations; voltages have no rates)."""
        a_new = (u_new - u_old - h * v_old) / (beta * h * h) - (0.5 / beta - 1.0) * a_old
        a_new[nf:] = 0.0
        return a_new, v_old + h * ((1.0 - gamma) * a_old + gamma * a_new)

    def residual(u_new, u_old, v_old, a_old, t_old, h, tangent=True):
        a_new, v_new = newmark(u_new, u_old, v_old, a_old, h)
        u_a = (1.0 - af) * u_new + af * u_old
        t_a = t_old + (1.0 - af) * h
        t0 = time.perf_counter()
        R, K = system.residual(u_a, 1.0, tangent=tangent, act=loads.actuators(t_a), f_ext=loads.forces(t_a))
        res.timing["assembly"] += time.perf_counter() - t0
        R = R + M @ ((1.0 - am) * a_new + am * a_old)
        if C is not None:
            R += C @ ((1.0 - af) * v_new + af * v_old)
        if tangent:
            c = (1.0 - am) / (beta * h * h)
            K = (1.0 - af) * K + c * M + ((1.0 - af) * gamma / (beta * h) * C if C is not None else 0.0)
        return R, K, a_new, v_new

    # consistent initial acceleration (and sensor voltages) at t = 0
    v = np.zeros(n)
    R0, K0t = system.residual(u, 1.0, act=loads.actuators(0.0), f_ext=loads.forces(0.0))
    if model.num_phi:  # sensor voltages consistent with the initial shape: K_pp dphi = -R_p
        u[nf:] += np.atleast_1d(spla.spsolve(K0t[nf:, nf:].tocsc(), -R0[nf:]))
        R0, _ = system.residual(u, 1.0, tangent=False, act=loads.actuators(0.0), f_ext=loads.forces(0.0))
    a = np.zeros(n)
    a[:nf] = spla.spsolve(M[:nf, :nf].tocsc(), -R0[:nf])
    t, work = 0.0, 0.0

    def record(t, u, v):
        e = energies(system, loads, u, v, M, t)
        e["work"] = work
        res.records.append({"t": t, "u": u.copy(), **e})

    record(0.0, u, v)
    dt_out = an.output_interval or an.time_step
    next_out = dt_out
    h_max = an.time_step
    h_min = an.min_time_step or an.time_step / 2**an.max_cutbacks
    h = h_max
    lu = lu_h = None  # LU of the effective tangent, kept across iterations and steps (modified Newton)
    k_scale = 0.0
    while t < an.end_time * (1 - 1e-12):
        h_try = min(h, next_out - t, an.end_time - t)
        ok, its = False, 0
        u_new = u.copy()
        # predictor: q_{n+1} = q_n (a Taylor predictor q + h v + h^2/2 a overshoots the membrane
        # strains after a concentrated load and doubles the Newton iterations)
        e0 = None
        rnorm = float("nan")
        if lu is not None and lu_h != h_try:
            lu = None  # the effective tangent depends on the step
        for its in range(1, an.max_iterations + 1):  # noqa: B007  (its is reported after the loop)
            if lu is not None and its > REFACTOR_AFTER:
                lu = None  # modified Newton is slow here: refresh the tangent
            R, K, _, _ = residual(u_new, u, v, a, t, h_try, tangent=lu is None)
            rnorm = float(np.linalg.norm(R))
            if not np.isfinite(rnorm):
                break
            t0 = time.perf_counter()
            fresh = lu is None
            if fresh:
                try:
                    lu, lu_h, k_scale = spla.splu(sp.csc_matrix(K)), h_try, np.abs(K.data).max()
                except RuntimeError:  # singular
                    break
            du = lu.solve(-R)
            res.timing["linear_solve"] += time.perf_counter() - t0
            if not np.all(np.isfinite(du)):
                break
            energy = abs(float(du @ R))
            e0 = energy if e0 is None else e0
            u_new = u_new + du
            # round-off floor (as in the static solver), trusted only after an exact Newton update:
            # a modified-Newton update leaves an error of first order in it
            floor = 100 * np.finfo(float).eps * k_scale * np.abs(u_new[:nf]).max()
            if energy <= an.tolerance * e0 or energy == 0.0 or (fresh and np.abs(R).max() <= floor):
                ok = True
                break
        if not ok:
            lu = None
        if ok:
            a_new, v_new = newmark(u_new, u, v, a, h_try)
            if an.adaptive:
                err = h_try**2 * abs(beta - 1.0 / 6.0) * np.linalg.norm(a_new[:nf] - a[:nf])
                scale = max(np.linalg.norm(u_new[:nf] - u[:nf]), 1e-12 * np.linalg.norm(u[:nf]))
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
                res.timing["total"] = time.perf_counter() - t_start
                raise DynamicError(res.message, res)
            h = max(0.5 * h_try, h_min)
            if log:
                log(f"  step to t = {t + h_try:.6g} s failed; time step halved to {h:.3g} s")
            continue
        # work of the forces as the scheme applies them: F(t_{n+1-af}) . (q_{n+1} - q_n)
        work += float(loads.forces(t + (1.0 - af) * h_try)[system.free] @ (u_new[:nf] - u[:nf]))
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
    res.timing["total"] = time.perf_counter() - t_start
    return res
