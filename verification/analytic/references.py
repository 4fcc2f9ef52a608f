"""Analytic references, computed here (not typed in), each with its source.

- ``elastica_tip``: inextensible Euler elastica of a cantilever under a dead transverse tip load
  (Bisshopp & Drucker, Q. Appl. Math. 3, 1945): theta'' = -alpha cos(theta) on s in [0, 1],
  theta(0) = 0, theta'(1) = 0, alpha = P L^2 / EI; solved by shooting to 1e-12.
- ``roll_up_tip``: a strip under a uniform moment bends into a circular arc of curvature k
  (Euler-Bernoulli, exact for inextensible bending): tip at (sin(kL)/k, (1 - cos(kL))/k).
- ``laminate_free_curvature``: classical laminate theory for a free laminate under piezo
  resultants: A eps - B kappa = N_E, D kappa - B eps = -M_E (the stationarity of psi in
  formulation.physics.laminate), giving the mid-plane strain and curvature of a bimorph or unimorph.
- ``euler_bernoulli_frequency``: first bending frequency of a cantilever, 1.8751^2 sqrt(EI/(rho A L^4)).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

BETA1 = 1.8751040687119611  # first root of cos(b) cosh(b) = -1


def _shoot(alpha, m0):
    """Integrate theta' = m, m' = -alpha cos(theta), x' = cos, z' = sin from s = 0 to 1."""
    sol = solve_ivp(lambda s, y: [y[1], -alpha * math.cos(y[0]), math.cos(y[0]), math.sin(y[0])],
                    (0.0, 1.0), [0.0, m0, 0.0, 0.0], rtol=1e-12, atol=1e-14)
    return sol.y[:, -1]


def elastica_tip(alpha):
    """(x_tip / L, w_tip / L, tip angle) of the elastica under a transverse dead tip load, alpha = P L^2 / EI."""
    if alpha == 0:
        return 1.0, 0.0, 0.0
    # the root moment m0 = theta'(0) = alpha * x_tip lies in (0, alpha]; at large alpha the shooting
    # function has further roots (looped shapes), so bracket the physical one, theta < pi/2 on [0, 1]
    grid = np.linspace(1e-9, alpha, 81)
    vals = [_shoot(alpha, m)[1] for m in grid]
    for a, b, fa, fb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:], strict=True):
        if fa * fb <= 0:
            m0 = brentq(lambda m: _shoot(alpha, m)[1], a, b, xtol=1e-15, rtol=1e-14)
            theta, _, x, z = _shoot(alpha, m0)
            if 0 <= theta < math.pi / 2:
                return x, z, theta
    raise ValueError(f"elastica: no monotone solution found for alpha = {alpha}")


def roll_up_tip(k, length):
    """Tip (x, z) of a strip of length L bent into an arc of curvature k (a full circle at k L = 2 pi)."""
    if k == 0:
        return length, 0.0
    return math.sin(k * length) / k, (1.0 - math.cos(k * length)) / k


def laminate_free_curvature(A, B, D, n_e, m_e):
    """Mid-plane strain and curvature of a free laminate loaded only by piezo resultants."""
    K = np.block([[A, -B], [-B, D]])
    sol = np.linalg.solve(K, np.concatenate([n_e, -m_e]))
    return sol[:3], sol[3:]


def euler_bernoulli_frequency(EI, rho_A, length):
    """First bending angular frequency (rad/s) of a clamped-free Euler-Bernoulli beam."""
    return BETA1**2 * math.sqrt(EI / (rho_A * length**4))
