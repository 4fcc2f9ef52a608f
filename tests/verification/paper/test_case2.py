"""Paper case 2 (verification.paper.case2): linear against exact curvature under a corner force,
on the paper's 6 x 4 mesh."""

import json

import numpy as np
import pytest

from verification.paper import case2


@pytest.fixture(scope="module")
def sweep():
    """Both forms at 10, 20 and 30 N (3 load steps)."""
    return case2.run(force=30.0, load_steps=3)


def test_linear_and_exact_agree_within_1_percent_at_10_N(sweep):
    """Paper sec. 3.2: within 1 % up to 30 N.  Here 0.22 % at 10 N; the 1 % is passed near 22 N (README)."""
    gap = dict(zip(sweep["gap"]["force_N"], sweep["gap"]["relative"], strict=True))
    assert 0 < gap[10.0] < 0.01


def test_the_gap_grows_with_the_force(sweep):
    """The linear form departs as the force grows (the paper's Fig. 7): the gap rises at every step."""
    forces, gap = sweep["gap"]["force_N"], sweep["gap"]["relative"]
    assert forces == [10.0, 20.0, 30.0]
    assert np.all(np.diff(gap) > 0) and gap[-1] > 3 * gap[0]
    assert 10.0 < sweep["one_percent_force_N"] < 30.0


def test_the_direct_back_end_cross_checks_both_forms(sweep):
    """Each form's curve and sensor voltages on the product beside the direct back end's, within round-off."""
    for form in case2.FORMS:
        assert max(sweep[form]["difference"].values()) <= 1e-8


def test_small_load_response_is_linear():
    """Linear theory at 1 and 2 mN: u_z and the open-circuit sensor voltages double with the load
    (measured departures 2e-8 and 1e-5, the quadratic membrane terms)."""
    a, b = (case2.run(force=f, load_steps=1, forms=("exact",))["exact"] for f in (1e-3, 2e-3))
    assert abs(b["uz_m"][-1] - 2 * a["uz_m"][-1]) <= 2e-7 * abs(b["uz_m"][-1])
    va, vb = np.array(a["sensor_voltages_V"]), np.array(b["sensor_voltages_V"])
    assert len(va) == 24 and np.abs(vb - 2 * va).max() <= 1e-4 * np.abs(vb).max()


def test_crossing_interpolates_between_samples():
    assert case2.crossing([10.0, 20.0, 30.0], [0.002, 0.008, 0.02], 0.01) == pytest.approx(20.0 + 10.0 / 6.0, rel=1e-14)
    assert case2.crossing([10.0, 20.0], [0.002, 0.008], 0.01) is None


def test_main_writes_the_figure_and_the_numbers(tmp_path):
    data = case2.main(["--out", str(tmp_path)])
    assert (tmp_path / case2.PNG).stat().st_size > 0
    saved = json.loads((tmp_path / "case2.json").read_text())
    assert saved["exact"]["force_N"] == data["exact"]["force_N"] and len(saved["exact"]["force_N"]) == 20
    assert saved["exact"]["force_N"][-1] == 100.0
