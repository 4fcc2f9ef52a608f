"""The verification package: its analytic references against published values, and quick checks."""

import math

import numpy as np
import pytest

from verification import checks
from verification.analytic import references as analytic


@pytest.mark.parametrize("alpha,w_ref,x_ref", [(1.0, 0.30172, 0.94357), (2.0, 0.49346, 0.83936), (10.0, 0.81061, 0.44500)])
def test_elastica_against_bisshopp_drucker_table(alpha, w_ref, x_ref):
    """Tip deflection and horizontal position of the elastica (Bisshopp & Drucker 1945, table: 5 digits)."""
    x, w, _ = analytic.elastica_tip(alpha)
    assert w == pytest.approx(w_ref, abs=2e-5)
    assert x == pytest.approx(x_ref, abs=2e-5)


def test_elastica_small_load_is_the_linear_beam():
    x, w, theta = analytic.elastica_tip(1e-4)
    assert w == pytest.approx(1e-4 / 3, rel=1e-6) and theta == pytest.approx(1e-4 / 2, rel=1e-6)


def test_roll_up_full_circle_returns_to_the_root():
    x, z = analytic.roll_up_tip(2 * math.pi / 0.5, 0.5)
    assert abs(x) < 1e-15 and abs(z) < 1e-15


def test_bimorph_curvature_by_hand():
    """Opposite drive, B = 0: kappa = -M_E / D with M_E = 2 e31 (-V/h) h z per direction (nu = 0)."""
    scene = checks.bimorph_scene(1.0, 1)
    eps, kap = checks.free_curvature(scene)
    e31, h, z = -10.0, 0.25e-3, 0.25e-3 + 0.125e-3
    m_e = 2 * e31 * (-1.0 / h) * h * z
    d = 1e9 * (0.5e-3) ** 3 / 12 + 2 * 2e9 * ((0.5e-3) ** 3 - (0.25e-3) ** 3) / 3
    assert kap[0] == pytest.approx(-m_e / d, rel=1e-12) and np.abs(eps).max() < 1e-18


@pytest.mark.parametrize("fn", [checks.roll_up_quick, checks.small_voltage_laminate_theory])
def test_quick_checks_pass(fn):
    results = fn()
    assert results and all(c.passed for c in results), [(c.case, c.quantity, c.error, c.tolerance) for c in results]
