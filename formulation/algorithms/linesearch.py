"""Backtracking on the total potential: the globalisation of both back ends' static Newton.

The static problems are conservative: the equilibria are the stationary points of the potential
Pi(u) (dead loads, prescribed actuator voltages), and the Newton direction du = -K^-1 R of a
positive definite tangent is a descent direction of Pi (slope R.du < 0; a full step changes Pi
by about R.du / 2).  A full Newton step is taken unless it **raises** Pi by more than RISE_SLOPES
times |R.du| (a blow-up, not a nonlinearity), or makes it non-finite; only then is the step cut
back along du, to the first step length alpha that decreases Pi enough (Armijo):

    Pi(u + alpha du) <= Pi(u) + ARMIJO alpha R.du,

each trial alpha the minimiser of the quadratic through Pi(u), the slope and the last trial,
kept in [0.1, 0.5] times the last one.  The full step is kept when du is no descent direction
(an indefinite tangent: backtracking along it cannot lower Pi) and when no trial in MAX_TRIALS
decreases Pi.  Scenes with open-circuit sensors are a saddle point in the sensor voltages, not a
minimum of Pi, and follower pressures have no potential: the back ends take full steps there (:func:`applies`).

Why only blow-ups (measured on the direct back end, Newton iterations / cut-backs, plain -> with
backtracking on every rise): paper case 1 75/0 -> 154/3, elastica PL^2/EI = 5 (32 el.) 99/0 ->
247/4, roll-up to 2 circles (32 el.) 359/0 -> 750/3, 20 turns (16 el.) 795/25 -> 1856/62.  The full
Newton step of these large-rotation problems often raises Pi (11 of the 65 non-final steps of case
1, by up to 2 500 |R.du|) and still converges fastest; shortening it costs iterations every time.
With RISE_SLOPES = 1e6 no paper case, elastica or roll-up of the verification report engages it.

The back ends call :func:`step_length` with their own energy evaluation (formulation.fenicsx.static,
verification.direct.static), so both take the same iterates, to the ~1e-8 to which their potentials
agree (tests/formulation/fenicsx/test_line_search_backends.py, with backtracking on every rise).
"""

from __future__ import annotations

import math

#: a full step "raises" Pi when Pi(u + du) - Pi(u) > max(RISE_RTOL (|Pi(u)| + |Pi(u + du)|), RISE_SLOPES |R.du|)
RISE_RTOL = 1e-10
RISE_SLOPES = 1e6
ARMIJO = 1e-4
MAX_TRIALS = 10


def raises(pi0, pi1, slope=0.0):
    """True when the potential pi1 after a full step is non-finite, or above pi0 by more than round-off and
    than RISE_SLOPES |slope|."""
    return not math.isfinite(pi1) or pi1 - pi0 > max(RISE_RTOL * (abs(pi0) + abs(pi1)), RISE_SLOPES * abs(slope))


def applies(num_voltages, follower=False):
    """The line search applies to problems without sensor-voltage unknowns (a minimum of Pi, not a saddle)
    and without follower loads (non-conservative: no potential to decrease)."""
    return num_voltages == 0 and not follower


def step_length(energy_at, pi0, pi1, slope):
    """(alpha, trials): the step length along the Newton direction du, and the energy evaluations it took.

    ``energy_at(alpha)`` is Pi(u + alpha du), ``pi0`` = Pi(u), ``pi1`` = Pi(u + du), ``slope`` = R(u).du.
    alpha = 1 (no evaluation) unless the full step raises Pi (:func:`raises`) along a descent direction.
    """
    if not raises(pi0, pi1, slope) or not slope < 0.0:
        return 1.0, 0
    alpha, value = 1.0, pi1
    for trial in range(1, MAX_TRIALS + 1):
        curvature = value - pi0 - slope * alpha  # of the quadratic through pi0, slope and (alpha, value)
        guess = -slope * alpha * alpha / (2.0 * curvature) if math.isfinite(value) and curvature > 0 else 0.5 * alpha
        alpha = min(max(guess, 0.1 * alpha), 0.5 * alpha)
        value = energy_at(alpha)
        if math.isfinite(value) and value <= pi0 + ARMIJO * alpha * slope:
            return alpha, trial
    return 1.0, MAX_TRIALS
