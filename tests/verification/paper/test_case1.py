"""Paper case 1 (verification.paper.case1) on the product (FEniCSx), against ABAQUS and the paper's
statements, and the direct back end's cross-check.  The verification script is imported, so what the README reports is what is tested."""

import pytest

from verification.paper import case1


@pytest.fixture(scope="module")
def case1_tips():
    return {form: case1.tip_deflection(form, 48)[0] for form in case1.FORMS}


def test_case1_exact_within_2_percent_of_abaqus(case1_tips):
    assert abs(case1_tips["exact"] - case1.ABAQUS_TIP) <= 0.02 * abs(case1.ABAQUS_TIP)


def test_case1_simplified_within_half_percent_of_exact(case1_tips):
    """The paper: the two forms agree (within 0.5 %).  Measured 7.9e-7 relative (the membrane strain of this
    strip stays below 1e-3, where |n|^-3 and |n|^-1 differ by 2 eps): held to 10x that."""
    assert abs(case1_tips["simplified"] - case1_tips["exact"]) <= 8e-6 * abs(case1_tips["exact"])


def test_case1_linear_curvature_deflects_more(case1_tips):
    """Paper: the linear form converges to a clearly larger deflection (here by more than 10%)."""
    assert case1_tips["linear"] < 1.1 * case1_tips["exact"] < 0


def test_case1_row_has_the_direct_back_end_beside_the_product():
    """A convergence row (coarse: 8 elements) holds both tips and their difference, at round-off."""
    row = case1.run("exact", 8)
    assert row["direct"]["tip_uz"] == pytest.approx(row["tip_uz"], rel=1e-8)
    assert row["difference"]["tip_uz"] == abs(row["tip_uz"] - row["direct"]["tip_uz"]) / abs(row["direct"]["tip_uz"])
