"""Dynamics of a small-amplitude cantilever strip (nu = 0, Euler-Bernoulli first mode) in both back ends
against the generalized-alpha scheme written independently (verification.analytic.time_integration):

- numerical dissipation: with steps of 100 and 10^4 first periods every mode is a high-frequency mode
  for the scheme; released from a static shape, the tip follows the scheme's one-step map of that mode
  (q_n / q_0), and its per-step decay tends to rho_inf (the spectral radius at infinite frequency);
- Rayleigh damping C = alpha M + beta K: the logarithmic decrement of the tip's peaks gives
  zeta = alpha / (2 omega) + beta omega / 2 at the measured frequency (rho_inf = 1: no numerical damping);
- adaptive steps: the error of the recorded tip against a fine fixed-step solution stays below the
  error tolerance and falls with it.
"""

import math

import numpy as np
import pytest

from formulation.physics.scene import parse_scene
from tests.backends import BACKENDS, run
from verification.analytic import time_integration as ti
from verification.analytic.references import euler_bernoulli_frequency

L, WIDTH, H, E, RHO = 0.5, 0.05, 1e-3, 200e9, 7800.0
OMEGA1 = euler_bernoulli_frequency(E * WIDTH * H**3 / 12, RHO * WIDTH * H, L)
PERIOD = 2 * math.pi / OMEGA1


def strip(nx=4, force=-1e-3, history=None, **analysis):
    """Released at t = 0 from its static shape under a small tip force (by default)."""
    an = {"kind": "dynamic", "initial": "static", "load_steps": 1, **analysis}
    return parse_scene({
        "title": "strip", "plate": {"length": L, "width": WIDTH},
        "materials": {"steel": {"youngs_modulus": E, "poisson_ratio": 0.0, "density": RHO}},
        "laminate": {"base": {"material": "steel", "thickness": H}},
        "mesh": {"nx": nx, "ny": 1}, "boundary": {"clamped": ["x=0"]},
        "histories": {"h": history or {"kind": "release"}},
        "loads": {"point": [{"at": [L, 0.0], "force": [0, 0, force / 2], "history": "h"},
                            {"at": [L, WIDTH], "force": [0, 0, force / 2], "history": "h"}]},
        "analysis": an, "outputs": {"points": [{"name": "tip", "at": [L, WIDTH / 2]}]},
    })


def tip_history(scene, backend):
    result = run(scene, backend)
    return (np.array([h["t"] for h in result["history"]]),
            np.array([h["points"][0]["displacement"][2] for h in result["history"]]), result)


#: rho_inf -> measured max |q_n / q_0 - scheme| over 10 steps of 100 and of 10^4 periods
DECAY = {0.5: (1.8e-6, 1.5e-8), 0.8: (1.6e-5, 1.3e-8)}


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("rho", sorted(DECAY))
def test_high_frequency_decay_per_step_is_the_schemes(rho, backend):
    """Steps of 100 and 10^4 periods (Omega = 628, 62832): the tip's q_n / q_0 against the scheme's map of the
    first mode from the consistent start a_0 = -omega^2 q_0 (the load is off just after t = 0; the higher
    modes and the FE frequency make the measured difference).  At 10^4 periods the map's three roots are
    -rho_inf within 1e-3 (measured 9.9e-4: they split as Omega^(-2/3)), so the tip decays as
    n^2 rho_inf^n (the start excites the whole Jordan block).  Both back ends measure the same."""
    for periods, err in zip((100, 1e4), DECAY[rho], strict=True):
        _, uz, _ = tip_history(strip(end_time=10 * periods * PERIOD, time_step=periods * PERIOD, rho_inf=rho), backend)
        predicted = ti.free_decay(rho, 2 * math.pi * periods, 10)
        assert len(uz) == 11 and np.abs(uz / uz[0] - predicted).max() <= 10 * err
    roots = np.linalg.eigvals(ti.amplification(rho, 2 * math.pi * 1e4))
    assert np.abs(roots + rho).max() <= 2e-3


def test_the_scheme_reference_tends_to_rho_inf():
    for rho in (0.0, 0.5, 0.8, 1.0):
        assert ti.spectral_radius(rho, 1e9) == pytest.approx(rho, abs=1e-5)
    assert ti.spectral_radius(1.0, 0.3) == pytest.approx(1.0, abs=1e-14)  # the trapezoidal rule keeps amplitudes
    assert ti.spectral_radius(0.5, 0.3) < 1.0


def peaks(t, u):
    """(time, |value|) of the local extrema of |u|, refined by a parabola through the three samples."""
    i = np.flatnonzero((np.abs(u[1:-1]) >= np.abs(u[:-2])) & (np.abs(u[1:-1]) > np.abs(u[2:]))) + 1
    y0, y1, y2 = u[i - 1], u[i], u[i + 1]
    d = 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2)
    return t[i] + d * (t[1] - t[0]), np.abs(y1 - 0.25 * (y0 - y2) * d)


@pytest.mark.parametrize("integrator", ["generalized-alpha", "energy"])
@pytest.mark.parametrize("backend", BACKENDS)
def test_rayleigh_damping_gives_the_modal_damping_ratio(backend, integrator):
    """alpha / (2 omega1) = beta omega1 / 2 = 0.01 (the beta part damps the second mode 6 times faster, so
    after two periods the tip is the first mode): the decrement of the peaks over periods 2-6 gives zeta
    within 1.42e-3 relative of the formula (measured, both back ends), the frequency within 1.25e-3 of
    Euler-Bernoulli (the step's period error, Omega^2 / 12 at 50 steps per period).  The energy scheme (the
    midpoint rule with the discrete gradient) measures the same at this small amplitude."""
    alpha, beta = 2 * 0.01 * OMEGA1, 2 * 0.01 / OMEGA1
    t, uz, _ = tip_history(strip(end_time=6 * PERIOD, time_step=PERIOD / 50, rayleigh_alpha=alpha, rayleigh_beta=beta,
                                 integrator=integrator), backend)
    tp, up = peaks(t, uz)
    keep = tp > 2 * PERIOD
    slope = np.polyfit(tp[keep], np.log(up[keep]), 1)[0]  # -zeta omega
    omega_d = math.pi / np.mean(np.diff(tp[keep]))  # peaks of |u| are half a period apart
    omega = math.hypot(omega_d, slope)
    assert keep.sum() >= 7 and omega == pytest.approx(OMEGA1, rel=1.25e-2)
    assert -slope / omega == pytest.approx(ti.rayleigh_zeta(alpha, beta, omega), rel=1.4e-2)


SMOOTH = {"kind": "harmonic", "frequency": 1 / PERIOD, "amplitude": 0.5, "offset": 0.5, "phase": -math.pi / 2}


def forced(**analysis):
    """The strip (2 elements) from rest under f = (1 - cos 2 pi t / T) / 2 for one period, the tip every T/10."""
    return strip(nx=2, history=SMOOTH, initial="rest", end_time=PERIOD, output_interval=PERIOD / 10, rho_inf=0.8, **analysis)


@pytest.fixture(scope="module")
def fine_tip():
    """The fixed-step solution at T/640 (its own error: 2.6e-5 of the amplitude, against T/2560)."""
    return tip_history(forced(time_step=PERIOD / 640), "direct")[1]


#: tolerance -> a representative error / tolerance.  The step sequence from rest is decided where the error
#: estimate and its scale, |q_{n+1} - q_n|, are both near round-off, so a round-off change of the same
#: computation gives another sequence: measured 0.15-0.23 (72-264 steps) and 0.31-0.44 over the two back ends,
#: Debian 12 and 13, and the direct kernel's summation order before and after issue 15
ADAPTIVE = {1e-1: 0.2, 1e-2: 0.4}


@pytest.mark.parametrize("backend", BACKENDS)
def test_adaptive_steps_keep_the_error_below_the_tolerance(backend, fine_tip):
    """max |u_tip - u_fine| / max |u_fine| over the recorded times: below the tolerance (0.15-0.44 of it,
    measured, ADAPTIVE), and not far below it: within a factor 3 below to 2 above the representative ratio
    (the step control follows the tolerance, not a fixed step)."""
    errors = {}
    for tol, ratio in ADAPTIVE.items():
        t, uz, result = tip_history(forced(time_step=PERIOD / 10, adaptive=True, error_tolerance=tol), backend)
        assert len(t) == 11 and result["solver"]["rejected_steps"] > 0
        errors[tol] = np.abs(uz - fine_tip).max() / np.abs(fine_tip).max()
        assert ratio / 3 <= errors[tol] / tol <= min(1.0, 2 * ratio)
    assert errors[1e-2] < errors[1e-1] / 2
