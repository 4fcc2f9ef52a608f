"""The shared load stepping (formulation.algorithms.stepping) on a scalar nonlinear problem with a known solution.

u + u^3 = 10 lam: at lam = 1 the root is u = 2 (8 + 2 = 10); at any lam Cardano's formula gives it,
evaluated here to 40 digits (in double precision its cancellation costs ~10 ulp).
"""

from decimal import Decimal, getcontext

import numpy as np
import pytest

from formulation.algorithms.newton import StopTest, roundoff_floor
from formulation.algorithms.stepping import GROW_ITERATIONS, LoadSteppingRun, SolveError, secant_predictor, step_loads

P = 10.0


def cardano(lam):
    """The real root of u^3 + u - P lam = 0: cbrt(c/2 + d) - cbrt(d - c/2), d = sqrt(c^2/4 + 1/27), c = P lam."""
    getcontext().prec = 40
    c = Decimal(P) * Decimal(lam)
    d = (c * c / 4 + Decimal(1) / 27).sqrt()
    third = Decimal(1) / 3
    return float((c / 2 + d) ** third - (d - c / 2) ** third)


class Cubic:
    """Newton on u + u^3 - P lam = 0 (scalar, as a one-entry vector), with forced failures by rule."""

    def __init__(self, fails=lambda lam, increment: False):
        self.stop, self.fails = StopTest(1e-16), fails
        self.last, self.attempts, self.guesses = 0.0, [], []

    def solve_at(self, guess, lam):
        self.attempts.append(lam)
        self.guesses.append(float(guess[0]))
        if self.fails(lam, lam - self.last):
            raise FloatingPointError("forced")
        u, mask = guess, np.array([True])
        for it in range(1, 26):
            R = u + u**3 - P * lam
            K = 1.0 + 3.0 * u * u
            du = -R / K
            q, u = u, u + du
            if self.stop.converged(abs(float(du @ R)), float(abs(R).max()), lambda K=K, q=q: roundoff_floor(lambda x: K * x, q, mask)):
                return u, it, float(abs(u + u**3 - P * lam)[0])
        raise FloatingPointError("no convergence")

    def on_step(self, lam, u, its, rnorm):
        self.last = lam


def run(cubic, load_steps=4, max_cutbacks=12, adaptive=False, solve_at=None):
    res = LoadSteppingRun()
    states = []

    def on_step(lam, u, its, rnorm):
        cubic.on_step(lam, u, its, rnorm)
        states.append((lam, float(u[0])))

    u = step_loads(solve_at or cubic.solve_at, np.array([0.0]), load_steps, max_cutbacks, res, cubic.stop, on_step,
                   adaptive=adaptive)
    return res, states, u


def test_nominal_steps_reach_the_known_solution():
    """4 steps of 0.25: every converged state on Cardano's root (2 at lam = 1) to 1e-15; no cut-backs."""
    cubic = Cubic()
    res, states, u = run(cubic)
    assert [lam for lam, _ in states] == [0.25, 0.5, 0.75, 1.0]
    assert max(abs(x - cardano(lam)) for lam, x in states) <= 1e-15
    assert u[0] == pytest.approx(2.0, abs=1e-15)
    assert res.converged and res.cutbacks == 0 and len(res.iterations) == 4 and res.final_residual <= 1e-14
    # the secant predictor from the 3rd step on: u_1 + (lam - lam_1) / (lam_1 - lam_0) (u_1 - u_0)
    assert cubic.guesses[:2] == [0.0, states[0][1]]
    assert cubic.guesses[2] == pytest.approx(2 * states[1][1] - states[0][1], rel=1e-15)
    assert cubic.stop.e_floor > 0.0  # set by the first step


def test_failures_cut_back_and_regrow_in_the_stated_sequence():
    """Newton fails when the increment exceeds 0.1 and the target lies in (0.35, 0.6]: the increment halves
    on each failure and doubles (never past the nominal 0.25) after each success."""
    cubic = Cubic(fails=lambda lam, inc: 0.35 < lam <= 0.6 and inc > 0.1 + 1e-12)
    res, states, u = run(cubic)
    assert cubic.attempts == [0.25, 0.5, 0.375, 0.3125, 0.4375, 0.375, 0.5, 0.4375, 0.5625, 0.5, 0.625, 0.875, 1.0]
    assert [lam for lam, _ in states] == [0.25, 0.3125, 0.375, 0.4375, 0.5, 0.625, 0.875, 1.0]
    assert res.cutbacks == 5 and res.converged
    assert max(abs(x - cardano(lam)) for lam, x in states) <= 1e-15
    assert u[0] == pytest.approx(2.0, abs=1e-15)


def test_too_many_cutbacks_raise_with_the_partial_run():
    """Every target past 0.5 fails: 0.75, 0.625, 0.5625, 0.53125; the 4th failure in a row ends the solve after 3
    cut-backs."""
    cubic = Cubic(fails=lambda lam, inc: lam > 0.5)
    with pytest.raises(SolveError) as err:
        run(cubic, max_cutbacks=3)
    res = err.value.result
    assert cubic.attempts == [0.25, 0.5, 0.75, 0.625, 0.5625, 0.53125]
    assert str(err.value) == res.message == ("static solve: Newton failed at load factor 0.531250 after 3 cut-backs "
                                             "in a row (forced); last converged load factor 0.500000")
    # the counter result.json reports is the message's: 3 halvings done, the 4th failure ends the solve
    assert not res.converged and res.cutbacks == 3 and len(res.iterations) == 2


def test_secant_predictor_is_exact_on_a_straight_path():
    """Through (0.2, u0) and (0.5, u1) of a path linear in lam, the predictor at 0.9 lies on the path;
    with one converged state it is that state."""
    a, b = np.array([1.0, -2.0]), np.array([0.5, 4.0])
    path = lambda lam: a + lam * b  # noqa: E731
    assert np.allclose(secant_predictor([(0.2, path(0.2)), (0.5, path(0.5))], 0.9, path(0.5)), path(0.9), rtol=1e-15, atol=0)
    u = path(0.5)
    assert secant_predictor([(0.5, u)], 0.9, u) is u


def test_adaptive_steps_double_after_fast_steps_and_reach_the_known_solution():
    """load_stepping = "adaptive" from 1/16: Newton needs at most GROW_ITERATIONS here, so every increment doubles:
    lam = 1/16, 3/16, 7/16, 15/16, then the rest to 1 (5 steps instead of 16), each state on Cardano's root to 1e-15."""
    cubic = Cubic()
    res, states, u = run(cubic, load_steps=16, adaptive=True)
    assert max(res.iterations) <= GROW_ITERATIONS
    assert [lam for lam, _ in states] == [1 / 16, 3 / 16, 7 / 16, 15 / 16, 1.0]
    assert max(abs(x - cardano(lam)) for lam, x in states) <= 1e-15
    assert u[0] == pytest.approx(2.0, abs=1e-15) and res.cutbacks == 0


def test_adaptive_steps_keep_the_increment_after_slow_steps_and_cut_back_on_failure():
    """Steps reported slower than GROW_ITERATIONS keep their increment (no growth: the fixed sequence); with
    fast steps and failures above an increment of 0.3 the increment halves back: 1/16, 3/16, 7/16, then 15/16
    fails (an increment of 0.5), 11/16, then 1 fails (5/16), 15/16, 1 (2 cut-backs)."""
    cubic = Cubic()

    def slow(guess, lam):
        u, its, r = cubic.solve_at(guess, lam)
        return u, GROW_ITERATIONS + 1, r

    _, states, _ = run(cubic, load_steps=4, adaptive=True, solve_at=slow)
    assert [lam for lam, _ in states] == [0.25, 0.5, 0.75, 1.0]
    cubic = Cubic(fails=lambda lam, increment: increment > 0.3)
    res, states, u = run(cubic, load_steps=16, adaptive=True)
    assert [lam for lam, _ in states] == [1 / 16, 3 / 16, 7 / 16, 11 / 16, 15 / 16, 1.0]
    assert res.cutbacks == 2 and u[0] == pytest.approx(2.0, abs=1e-15)
