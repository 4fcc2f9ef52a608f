"""The plate series of verification.analytic.plates against each other and the tabulated values."""

import pytest

from verification.analytic import plates


def test_navier_single_and_double_series_agree_with_the_table():
    """Levy's single series and Navier's double series (4001 terms per direction: its tail ~ 1/terms^2) agree
    to 3.5e-8 (measured); Timoshenko & Woinowsky-Krieger tabulate 0.01160."""
    c = plates.navier_centre()
    assert c == pytest.approx(0.01160083976, rel=1e-9)
    assert plates.navier_centre_double() == pytest.approx(c, rel=4e-7)
    assert abs(c - 0.01160) <= 0.5e-5  # the table's last digit


def test_clamped_superposition_converges_to_the_literature_value():
    """Superposition with 10 and 25 edge-moment terms agree to 1.8e-8 (measured; 25 and 50 to 5e-13); the value 0.00561202 matches
    the FE benchmark literature's 0.005612 (Batoz, Bathe & Ho 1980) to its digits and Timoshenko's table
    (0.00560, an older three-digit value) to 0.25 %."""
    c = plates.clamped_centre()
    assert plates.clamped_centre(n_terms=10) == pytest.approx(c, rel=2e-7)
    assert abs(c - 0.005612) <= 0.5e-6
    assert c == pytest.approx(0.00560, rel=2.5e-3)
    assert c < plates.navier_centre() / 2  # clamping halves the deflection (0.484 of it)


def test_beam_formulas():
    assert plates.cantilever_tip(3.0, 2.0, 4.0) == 2.0 and plates.simply_supported_midspan(48.0, 1.0, 1.0) == 1.0
    assert plates.plate_rigidity(12.0, 0.0, 1.0) == 1.0


def test_aitken_recovers_a_power_law():
    limit, order = plates.aitken([1.0 + 0.5 * h**1.7 for h in (1.0, 0.5, 0.25)])
    assert limit == pytest.approx(1.0, rel=1e-12) and order == pytest.approx(1.7, rel=1e-12)
