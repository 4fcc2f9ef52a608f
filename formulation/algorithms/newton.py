"""The Newton stop test of every solve, static and dynamic, in both back ends.

A Newton iteration is converged when its energy norm |du.R| (units of energy, so coordinates and
voltages mix consistently) is at most ``tolerance`` times a reference: the step's first |du.R|, or,
in load stepping, that of the first converged step when it is larger, so that tiny cut-back steps
are not asked to beat round-off.  It is also converged when Newton can gain nothing more: the
residual is at its round-off floor and the energy norm has stopped falling (:func:`at_roundoff`):
under a very small load the floor of the absolute coordinates stops the energy norm above
tolerance * e0.  In both cases the last update is applied, so the error left is of second order in it.
"""

from __future__ import annotations

import numpy as np

EPS = float(np.finfo(float).eps)
#: Newton is at round-off when max|R| <= ROUNDOFF_FACTOR * roundoff_floor and the energy norm stagnates
ROUNDOFF_FACTOR = 10.0
STAGNATION = 1e-2


def _same(value):
    return value


def roundoff_floor(abs_tangent_times, q, q_mask, reduce_max=_same):
    """eps max_i sum_j |K_ij| |q_j| over the coordinate rows i and columns j.

    ``abs_tangent_times(x)`` is |K| x on this rank's rows (K the tangent Newton solved with at q),
    ``q`` this rank's unknowns, ``q_mask`` True on its coordinates (False on sensor voltages),
    ``reduce_max`` the maximum over the ranks (the identity in serial).

    The rounding of a residual in absolute coordinates: each element force is a sum of terms of
    size |K||q| that cancel (eps_m = (r_x.r_x - 1) / 2 loses the digits of r_x ~ 1).  Measured on
    case 3b at 96 x 48 and 192 x 96: max|R| stagnates at 0.3 of this value.  (The former bound
    100 eps max|K| max|q| was 130-180 times larger and stopped Newton one iteration early, 4e-8 off.)
    """
    # x_j = |q_j| on the coordinates, 0 on the voltages
    x = np.where(q_mask, np.abs(q), 0.0)
    # w_i = sum_j |K_ij| x_j
    w = np.asarray(abs_tangent_times(x))
    # eps max_i w_i over the coordinate rows (eps = 2^-52: the product is exact, max commutes with it)
    return EPS * float(reduce_max(float(w[q_mask].max(initial=0.0))))


def at_roundoff(rmax, energy, previous, floor):
    """True when Newton can gain nothing more: the energy norm |du.R| has stopped falling (more than
    STAGNATION times the previous iteration's; quadratic convergence falls far faster) and the residual
    max|R| = rmax is at most ROUNDOFF_FACTOR * floor().  ``floor`` computes :func:`roundoff_floor`; it is
    called only once the energy norm stagnates, off the usual Newton path."""
    return previous is not None and energy > STAGNATION * previous and rmax <= ROUNDOFF_FACTOR * floor()


class StopTest:
    """The Newton stop test, one object per solve: :meth:`start` before each Newton solve, :meth:`converged`
    after each update, :meth:`accept` after a converged load step (statics: fixes ``e_floor``).

        converged  <=>  |du.R| <= tolerance * max(e0, e_floor)  or  (exact and at_roundoff)

    e0 is the solve's first |du.R|; e_floor the first converged load step's e0 (0 in dynamics, where
    :meth:`accept` is not called).  ``exact``: the update came from the tangent at this iterate.  The
    round-off clause is trusted only after an exact update: a modified-Newton update (a kept
    factorization) leaves an error of first order in it.
    """

    def __init__(self, tolerance, e_floor=0.0):
        self.tolerance, self.e_floor = tolerance, e_floor
        self.start()

    def start(self):
        """A new Newton solve: forget the first and the previous energy norm."""
        self.e0 = self.previous = None

    def converged(self, energy, rmax, floor, exact=True):
        """Record this iteration's |du.R| = energy (max|R| = rmax before the update) and judge it."""
        self.e0 = energy if self.e0 is None else self.e0
        previous, self.previous = self.previous, energy
        if energy <= self.tolerance * max(self.e0, self.e_floor):
            return True
        return exact and at_roundoff(rmax, energy, previous, floor)

    def accept(self):
        """A load step converged: the first one fixes e_floor (its e0; 0 when Newton had nothing to do)."""
        if not self.e_floor and self.e0:
            self.e_floor = self.e0
