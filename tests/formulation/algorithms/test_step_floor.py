"""The floor of the load increment (formulation.algorithms.stepping, issue 14) and the shared line search
(formulation.algorithms.linesearch) on synthetic problems with known answers."""

import math
import re

import numpy as np
import pytest

from formulation.algorithms import linesearch
from formulation.algorithms.newton import StopTest
from formulation.algorithms.stepping import LoadSteppingRun, SolveError, step_loads

BARRIER = 0.3


def stalling(lam_from, lam_to):
    """A "Newton" that converges only for increments below half the distance to lam = BARRIER: the steps
    towards BARRIER shrink without bound, each success followed by failures (a stalled roll-up)."""
    if lam_to - lam_from > 0.5 * (BARRIER - lam_from):
        raise FloatingPointError("forced: increment too large")
    return np.array([lam_to]), 1, 0.0


@pytest.mark.parametrize("load_steps,max_cutbacks", [(10, 12), (4, 3), (8, 20)])
def test_the_increment_stops_at_its_floor_and_names_the_load_factor(load_steps, max_cutbacks):
    run, converged = LoadSteppingRun(), [0.0]

    def solve_at(guess, lam):
        return stalling(converged[0], lam)

    def on_step(lam, u, its, r):
        converged[0] = lam

    floor = 1.0 / (load_steps * 2.0**max_cutbacks)
    with pytest.raises(SolveError) as info:
        step_loads(solve_at, np.zeros(1), load_steps, max_cutbacks, run, StopTest(1e-16), on_step)
    last = converged[0]
    # it ends where the admissible increment, (BARRIER - lam) / 2, falls below the floor: BARRIER - lam < 2 floor
    assert BARRIER - 2 * floor <= last < BARRIER
    assert not run.converged and len(run.iterations) > 0
    message = str(info.value)
    assert f"last converged load factor {last:.6f}" in message and "floor" in message
    assert re.search(r"failed at load factor (\d\.\d+)", message)
    assert float(re.search(r"failed at load factor (\d\.\d+)", message).group(1)) == pytest.approx(last + floor, abs=1e-6)


def test_the_floor_does_not_touch_a_solve_within_it():
    """u = lam with failures only above lam = 0.55 for increments over 1/40: the cut-backs stop at 1/40,
    far above the floor, and the stepping reaches lam = 1 as before (4 cut-backs: 1/10 -> 1/20 -> 1/40 twice)."""
    run, converged = LoadSteppingRun(), [0.0]

    def solve_at(guess, lam):
        if lam > 0.55 and lam - converged[0] > 1.0 / 40 + 1e-12:
            raise FloatingPointError("forced")
        return np.array([lam]), 2, 0.0

    step_loads(solve_at, np.zeros(1), 10, 12, run, StopTest(1e-16), lambda lam, u, its, r: converged.__setitem__(0, lam))
    assert run.converged and converged[0] == 1.0
    assert run.cutbacks >= 2


def sextic(x):
    """Pi(x) = x^6 / 6 - x: minimum at x = 1; Newton from x0 = 0.1 overshoots to x1 = 0.1 + (1 - 1e-5) / 5e-4 = 2000:
    Pi(x1) = 1e19 against |R.du| = 2000, a blow-up."""
    return x**6 / 6 - x


def newton_step(x0):
    g, h = x0**5 - 1, 5 * x0**4
    return -g / h, g


def test_line_search_shortens_a_blow_up_step_and_decreases_the_potential():
    x0 = 0.1
    du, g = newton_step(x0)
    pi0, pi1, slope = sextic(x0), sextic(x0 + du), g * du
    assert linesearch.raises(pi0, pi1, slope)
    alpha, trials = linesearch.step_length(lambda a: sextic(x0 + a * du), pi0, pi1, slope)
    assert 0 < alpha < 1 and trials >= 1
    assert sextic(x0 + alpha * du) <= pi0 + linesearch.ARMIJO * alpha * slope
    assert not linesearch.raises(0.0, 1.0, -1.0)  # a rise of |R.du|: a nonlinearity, the full step is kept


def test_line_search_keeps_full_steps_that_do_not_blow_up():
    x0 = 0.9  # Newton near the minimum: Pi falls, the full step is kept without an evaluation
    du, g = newton_step(x0)
    calls = []
    alpha, trials = linesearch.step_length(lambda a: calls.append(a) or sextic(x0 + a * du), sextic(x0), sextic(x0 + du), g * du)
    assert (alpha, trials, calls) == (1.0, 0, [])
    assert linesearch.step_length(lambda a: -a, 0.0, math.inf, -1.0) == (0.5, 1)  # a non-finite potential: halved
    assert linesearch.step_length(lambda a: 0.0, 0.0, 1e9, +1.0) == (1.0, 0)  # no descent direction: the full step
    assert not linesearch.applies(3) and linesearch.applies(0)  # sensor voltages: a saddle, full steps
