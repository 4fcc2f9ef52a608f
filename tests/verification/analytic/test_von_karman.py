"""The von Karman finite-difference reference (verification.analytic.von_karman) against closed forms and itself.

- Small load: the centre deflection of the clamped and simply supported square plate tends to Timoshenko's
  (verification.analytic.plates: superposition, Navier) at second order.
- Q = 300: the values on 8 and 16 cells per half side approach the stored limit (CENTRE_Q300, from 32 - 128
  cells) at the measured order.
- Buckling: the simply supported square's 4 (uniaxial) and 2 (biaxial) exactly, the clamped square's 10.07
  (uniaxial; Timoshenko & Gere 1961, sec. 9.9) and 5.30 (equal biaxial), by Richardson from 16, 32, 64 cells.
"""

import pytest

from verification.analytic import plates
from verification.analytic import von_karman as vk

NU = 0.3


@pytest.mark.parametrize("support", ["clamped", "simply"])
def test_small_load_tends_to_the_linear_plate_at_second_order(support):
    """w / h / Q against 12 (1 - nu^2) alpha: errors 0.126, 0.0332, 0.00842 (clamped), -1.87e-3, -4.49e-4, -1.11e-4
    (simply supported) on 4, 8, 16 cells per half side; order 1.90 and 2.07, Richardson limits within 6.2e-4 and
    5.6e-6 (measured)."""
    alpha = plates.clamped_centre(load="uniform") if support == "clamped" else plates.navier_uniform()
    Q = 1e-3
    values = [vk.centre_deflection(Q, M, support, NU, steps=1) / Q / (12 * (1 - NU**2) * alpha) for M in (4, 8, 16)]
    limit, order = vk.richardson(values)
    assert 1.8 < order < 2.2
    assert abs(limit - 1.0) < {"clamped": 6e-3, "simply": 6e-5}[support]


@pytest.mark.parametrize("support", ["clamped", "simply"])
def test_large_deflection_approaches_the_stored_limit(support):
    """Q = 300 on 8 and 16 cells per half side: 2.344e-2 and 6.462e-3 above the stored limit (clamped, ratio 3.63),
    2.695e-3 and 6.727e-4 (simply supported, ratio 4.01), to 1 % of the measured error."""
    expect = {"clamped": (2.3437e-2, 6.4622e-3), "simply": (2.6945e-3, 6.7273e-4)}[support]
    for M, err in zip((8, 16), expect, strict=True):
        got = vk.centre_deflection(300.0, M, support, NU, steps=3) / vk.CENTRE_Q300[support] - 1.0
        assert got == pytest.approx(err, rel=1e-2)


@pytest.mark.parametrize("support, kx, ky, expect, tol", [
    ("simply", 1.0, 0.0, 4.0, 1e-5), ("simply", 1.0, 1.0, 2.0, 1e-5),
    ("clamped", 1.0, 0.0, 10.07, 1e-3), ("clamped", 1.0, 1.0, 5.30, 1e-3)])
def test_buckling_coefficients_match_the_classical_values(support, kx, ky, expect, tol):
    """k = N b^2 / (pi^2 D), Richardson from 16, 32, 64 cells: 4.000001, 2.0000005 (exact 4, 2), 10.0746 (the
    literature's 10.07), 5.3037 (5.30; order 1.94 and 1.97)."""
    limit, order = vk.richardson([vk.buckling_coefficient(n, support, kx, ky) for n in (16, 32, 64)])
    assert 1.9 < order < 2.1
    assert abs(limit / expect - 1.0) < tol
