"""Linear Kirchhoff plate and beam references for the supports, each computed here from its series.

- ``navier_centre``: simply supported square plate under a central point load, w = c P a^2 / D.
  Timoshenko & Woinowsky-Krieger, *Theory of plates and shells* (1959), sec. 35 (Navier) and the
  single series of sec. 36, w_max = P a^2 / (2 pi^3 D) sum_{m odd} (tanh a_m - a_m / cosh^2 a_m) / m^3,
  a_m = m pi / 2; both are summed here (c = 0.0116008; the book's table: 0.01160).
- ``clamped_centre``: clamped square plate under a central point load, by the book's method of
  superposition (sec. 43-44): the simply supported plate plus edge moments sum_n E_n sin(n pi s / a)
  on the four edges (Levy solutions), E_n from the zero-slope condition on the edges (a linear
  system, truncated at n_terms odd n; converged to 1e-12 at 25 terms).  c = 0.00561202 (the book's
  table: 0.00560; the FE benchmark literature, e.g. Batoz, Bathe & Ho 1980: 0.005612).
- ``navier_uniform`` (and ``navier_uniform_levy``, the single series) / ``clamped_centre(load="uniform")``:
  the same two plates under uniform pressure, w = alpha q a^4 / D: alpha = 0.00406235 (the book's table:
  0.00406) and 0.00126532 (the book's table: 0.00126, sec. 44; Taylor & Govindjee 2004: 0.00126532).
- ``navier_winkler``: the simply supported a x b plate on a Winkler foundation (modulus k) under uniform pressure,
  Navier's series with w_mn = q_mn / (D pi^4 ((m/a)^2 + (n/b)^2)^2 + k) at any point (k = 0: ``navier_uniform``).
- ``cantilever_uniform_tip``: a cantilever under its own weight, q L^4 / (8 EI).
- ``cantilever_tip`` / ``simply_supported_midspan``: Euler-Bernoulli beams under a point load,
  P L^3 / (3 EI) and P L^3 / (48 EI) (a nu = 0 strip under a line load is such a beam; the cubic
  deflection is in the element's span, so a mesh with a node at the load reproduces it).
- ``aitken``: the limit and order of a sequence on meshes h, h/2, h/4 (Richardson with the observed order).

The plate deflection coefficients do not depend on Poisson's ratio (w = 0 and the normal slope or
the normal moment vanish on straight edges, so nu leaves the boundary-value problem).
"""

from __future__ import annotations

import math

import numpy as np


def _sech(x):
    """1 / cosh(x) without overflow."""
    e = np.exp(-np.abs(x))
    return 2.0 * e / (1.0 + e * e)


def navier_centre(terms=20001):
    """c in w = c P a^2 / D at the centre of a simply supported square plate loaded there (single series)."""
    m = np.arange(1, terms, 2, dtype=float)
    a = m * math.pi / 2.0
    return float(np.sum((np.tanh(a) - a * _sech(a) ** 2) / m**3) / (2.0 * math.pi**3))


def navier_centre_double(terms=4001):
    """The same from Navier's double series, 4 / pi^4 sum_{m, n odd} 1 / (m^2 + n^2)^2 (converges like 1/terms^2)."""
    m = np.arange(1, terms, 2, dtype=float)
    return float(4.0 / math.pi**4 * np.sum(1.0 / (m[:, None] ** 2 + m[None, :] ** 2) ** 2))


def navier_uniform(terms=2001):
    """alpha in w = alpha q a^4 / D at the centre of a simply supported square plate under uniform pressure q:
    Navier's double series 16 / pi^6 sum_{m, n odd} (-1)^((m + n) / 2 - 1) / (m n (m^2 + n^2)^2) (sec. 30;
    the book's table: 0.00406)."""
    m = np.arange(1, terms, 2, dtype=float)
    sign = np.where(((m[:, None] + m[None, :]) / 2 - 1) % 2 == 0, 1.0, -1.0)
    return float(16.0 / math.pi**6 * np.sum(sign / (m[:, None] * m[None, :] * (m[:, None] ** 2 + m[None, :] ** 2) ** 2)))


def navier_uniform_levy(terms=2001):
    """The same from Levy's single series (sec. 30): 5/384 - 4/pi^5 sum_{m odd} (-1)^((m-1)/2) / m^5
    (a_m tanh a_m + 2) / (2 cosh a_m), a_m = m pi / 2."""
    m = np.arange(1, terms, 2, dtype=float)
    a = m * math.pi / 2.0
    sign = np.where(((m - 1) / 2) % 2 == 0, 1.0, -1.0)
    return float(5.0 / 384.0 - 4.0 / math.pi**5 * np.sum(sign / m**5 * (a * np.tanh(a) + 2.0) * _sech(a) / 2.0))


def _edge_slope_of_simply_supported(n, terms, load="point"):
    """Sine coefficients (in s) of the slope dw/dx at x = a of the simply supported plate (a = 1, D = 1) under
    a central point load P = 1 or a uniform pressure q = 1 (the x-derivative of Navier's series at x = a)."""
    m = np.arange(1, terms, 2, dtype=float)
    if load == "uniform":  # w = 16 / pi^6 sum sin(m pi x) sin(n pi y) / (m n (m^2 + n^2)^2)
        return np.array([-16.0 / (math.pi**5 * k) * np.sum(1.0 / (m**2 + k**2) ** 2) for k in n])
    sm = np.sin(m * math.pi / 2.0)
    return np.array([-(4.0 / math.pi**3) * math.sin(k * math.pi / 2.0) * np.sum(m * sm / (m**2 + k**2) ** 2) for k in n])


def clamped_centre(n_terms=25, slope_terms=20001, load="point"):
    """c in w = c P a^2 / D (load = "point", central) or w = c q a^4 / D (load = "uniform") at the centre of a
    clamped square plate (superposition, see the module docstring).

    Edge moments on x = 0, a: w1 = sum_n sin(n pi y) X_n(x) with X_n'''' - 2 al^2 X_n'' + al^4 X_n = 0
    (al = n pi, a = 1), X_n = 0 and X_n'' = -E_n at the edges; its slope at the edge is -E_n g_n,
    g_n = tanh(al/2) / (2 al) + 1 / (4 cosh^2(al/2)); its centre value E_n tanh(al/2) / (4 al cosh(al/2));
    its slope on the other edges has the sine coefficients -4 m n E_m / (pi^2 (m^2 + n^2)^2).  The same
    moments on y = 0, a (symmetry) and the simply supported plate's slope s0_n give, on every edge,
    g_n E_n + 4 / pi^2 sum_m m n E_m / (m^2 + n^2)^2 = s0_n.
    """
    n = np.arange(1, 2 * n_terms, 2, dtype=float)
    al = n * math.pi
    g = np.tanh(al / 2.0) / (2.0 * al) + 0.25 * _sech(al / 2.0) ** 2
    coupling = 4.0 / math.pi**2 * n[:, None] * n[None, :] / (n[:, None] ** 2 + n[None, :] ** 2) ** 2
    E = np.linalg.solve(np.diag(g) + coupling, _edge_slope_of_simply_supported(n, slope_terms, load))
    centre = E * np.tanh(al / 2.0) * _sech(al / 2.0) / (4.0 * al)
    simply = navier_uniform() if load == "uniform" else navier_centre()
    return simply + 2.0 * float(np.sum(np.sin(n * math.pi / 2.0) * centre))


def navier_winkler(a, b, D, k, q, x, y, terms=401):
    """Deflection w(x, y) of a simply supported a x b plate on a Winkler foundation (modulus k, N/m^3) under a
    uniform pressure q: D lap^2 w + k w = q, w = w_xx = 0 on x = 0, a and w = w_yy = 0 on y = 0, b.

    Each term sin(m pi x / a) sin(n pi y / b) meets the edge conditions, and lap^2 of it is
    pi^4 ((m/a)^2 + (n/b)^2)^2 times it; the load's coefficients are q_mn = 16 q / (pi^2 m n) (m, n odd; 0 for
    even), so w_mn = q_mn / (D pi^4 ((m/a)^2 + (n/b)^2)^2 + k) (Navier's series with the foundation: Timoshenko &
    Woinowsky-Krieger, ch. 8, plates on an elastic foundation; k = 0 gives navier_uniform: alpha q a^4 / D at the centre of a square).
    ``terms``: the odd m, n below it (the centre value converges like 1/terms^5 at k = 0)."""
    m = np.arange(1, terms, 2, dtype=float)
    M, N = m[:, None], m[None, :]
    w_mn = 16.0 * q / (math.pi**2 * M * N) / (D * math.pi**4 * ((M / a) ** 2 + (N / b) ** 2) ** 2 + k)
    return float(np.sum(w_mn * np.sin(M * math.pi * x / a) * np.sin(N * math.pi * y / b)))


def plate_rigidity(youngs_modulus, poisson_ratio, thickness):
    """D = E h^3 / (12 (1 - nu^2))."""
    return youngs_modulus * thickness**3 / (12.0 * (1.0 - poisson_ratio**2))


def cantilever_tip(force, length, EI):
    """Tip deflection of a cantilever under a tip point load."""
    return force * length**3 / (3.0 * EI)


def cantilever_uniform_tip(q, length, EI):
    """Tip deflection of a cantilever under a uniform load q per length (its own weight): q L^4 / (8 EI)."""
    return q * length**4 / (8.0 * EI)


def simply_supported_midspan(force, length, EI):
    """Midspan deflection of a simply supported beam under a midspan point load."""
    return force * length**3 / (48.0 * EI)


def aitken(values):
    """(limit, order) from values on meshes h, h/2, h/4: p = log2((v0 - v1) / (v1 - v2)), limit = v2 - (v1 - v2) / (2^p - 1)."""
    v0, v1, v2 = values[-3:]
    p = math.log2((v0 - v1) / (v1 - v2))
    return v2 - (v1 - v2) / (2.0**p - 1.0), p
