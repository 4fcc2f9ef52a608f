"""The shared Newton stop test (formulation.algorithms.newton) on synthetic sequences and a scalar problem."""

from decimal import Decimal, getcontext

import numpy as np
import pytest

from formulation.algorithms.newton import EPS, ROUNDOFF_FACTOR, StopTest, roundoff_floor


def judge(stop, energies, rmax, floor_value, exact=True):
    """Feed a sequence of |du.R| to a started StopTest; (iteration it stopped at or None, floor calls)."""
    calls = []

    def floor():
        calls.append(1)
        return floor_value

    stop.start()
    for it, energy in enumerate(energies, start=1):
        if stop.converged(energy, rmax, floor, exact=exact):
            return it, len(calls)
    return None, len(calls)


def test_roundoff_floor_sums_coordinate_rows_and_columns():
    """eps max_i sum_j |K_ij||q_j| over the coordinates, by hand: the masked columns drop out, the
    masked rows are not maximized over, and the mask need not be a prefix."""
    K = np.array([[2.0, -1.0, 0.5], [-1.0, 3.0, 0.0], [0.5, 0.0, 4.0]])
    q = np.array([1.0, -2.0, 7.0])
    abs_K = lambda x: np.abs(K) @ x  # noqa: E731
    # rows/columns 0, 1: |2|1 + |-1|2 = 4, |-1|1 + |3|2 = 7
    assert roundoff_floor(abs_K, q, np.array([True, True, False])) == 7.0 * EPS
    # rows/columns 0, 2: 2 + 0.5 * 7 = 5.5, 0.5 + 4 * 7 = 28.5
    assert roundoff_floor(abs_K, q, np.array([True, False, True])) == 28.5 * EPS
    # the reduction over ranks is applied to this rank's maximum
    assert roundoff_floor(abs_K, q, np.array([True, True, False]), reduce_max=lambda v: max(v, 100.0)) == 100.0 * EPS


def test_quadratic_convergence_stops_on_the_energy_norm_without_the_floor():
    """|du.R| = 1, 1e-6, 1e-12, 1e-24 with tolerance 1e-16: stops at the 4th; the floor is never asked for."""
    it, calls = judge(StopTest(1e-16), [1.0, 1e-6, 1e-12, 1e-24], rmax=1.0, floor_value=1.0)
    assert (it, calls) == (4, 0)


def test_stagnation_at_roundoff_stops_only_with_the_residual_at_the_floor():
    """A tiny load: e0 = 1e-20, so tolerance * e0 = 1e-36 is out of reach; the energy norm stagnates at
    the 3rd iteration (2e-30 > 1e-2 * 1e-28).  It stops there when max|R| <= 10 floor, not when max|R| is
    above it, and never on an update from a kept factorization (exact=False)."""
    energies = [1e-20, 1e-28, 2e-30, 1.5e-30, 1.7e-30]
    floor = 1e-9
    assert judge(StopTest(1e-16), energies, rmax=0.5 * ROUNDOFF_FACTOR * floor, floor_value=floor) == (3, 1)
    assert judge(StopTest(1e-16), energies, rmax=ROUNDOFF_FACTOR * floor, floor_value=floor) == (3, 1)
    assert judge(StopTest(1e-16), energies, rmax=2.0 * ROUNDOFF_FACTOR * floor, floor_value=floor) == (None, 3)
    assert judge(StopTest(1e-16), energies, rmax=0.5 * floor, floor_value=floor, exact=False) == (None, 0)


def test_first_step_sets_the_energy_floor():
    """After a first accepted step with e0 = 1, a small cut-back step (e0 = 1e-10) stops once |du.R| <= 1e-16 * 1,
    not 1e-16 * 1e-10 (where a StopTest without e_floor stops); a step that had nothing to do leaves e_floor unset."""
    stop = StopTest(1e-16)
    stop.accept()
    assert stop.e_floor == 0.0
    assert judge(stop, [1.0, 1e-17], rmax=1.0, floor_value=0.0) == (2, 0)
    stop.accept()
    assert stop.e_floor == 1.0
    assert judge(stop, [1e-10, 1e-15, 1e-18], rmax=1.0, floor_value=0.0) == (3, 0)
    stop.accept()
    assert stop.e_floor == 1.0
    assert judge(StopTest(1e-16), [1e-10, 1e-15, 1e-18, 1e-27], rmax=1.0, floor_value=0.0) == (4, 0)


def test_scalar_newton_in_absolute_coordinates_stops_at_roundoff():
    """R(u) = k u (u^2 - 1) / 2 - F near u = 1 (a bar's membrane strain in absolute coordinates) under
    F = 1e-10 k: e0 ~ F^2 / k, and the energy norm cannot reach 1e-16 e0 (the residual's rounding,
    ~eps k, leaves |du.R| ~ 1e-32 k > 1e-36 k).  The round-off clause stops Newton at the 3rd iteration
    (the 2nd one's |du.R| repeated), within 1 ulp of the root computed to 40 digits (measured: 0 ulp)."""
    k, F = 3.0e7, 3.0e-3
    stop = StopTest(1e-16)
    u, mask = np.array([1.0]), np.array([True])
    energies = []
    for _ in range(25):
        R = k * u * (u * u - 1.0) / 2.0 - F
        K = k * (3.0 * u * u - 1.0) / 2.0
        du = -R / K
        energies.append(abs(float(du @ R)))
        q = u
        u = u + du
        if stop.converged(energies[-1], float(np.abs(R).max()), lambda K=K, q=q: roundoff_floor(lambda x: np.abs(K) * x, q, mask)):
            break
    else:
        pytest.fail("Newton did not stop")
    assert energies[-1] > 1e-16 * energies[0]  # the energy norm alone would not have stopped it
    getcontext().prec = 40
    x, kd, Fd = Decimal(1), Decimal(k), Decimal(F)
    for _ in range(60):
        x -= (kd * x * (x * x - 1) / 2 - Fd) / (kd * (3 * x * x - 1) / 2)
    assert abs(u[0] - float(x)) <= EPS
    assert len(energies) == 3
