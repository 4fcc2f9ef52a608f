"""The benchmarks' quick modes run and compare the same things (the numbers they time agree); no timing asserted."""

import numpy as np
import pytest

pytest.importorskip("dolfinx")

from verification.bench import assembly, compare_backends, exudyn_peer, kernels, orderings, static_solve  # noqa: E402
from verification.bench import case1 as bench_case1  # noqa: E402
from verification.bench import compile as bench_compile  # noqa: E402
from verification.paper import case1  # noqa: E402
from verification.peers import exudyn as peer_exudyn  # noqa: E402


def test_case1_benchmark_solves_the_paper_case():
    """The benchmarked solve is paper case 1: the tip the case reports, within 2 % of ABAQUS."""
    row = bench_case1.main(["--quick"])
    assert row["elements"] == 48 and row["newton_iterations"] > 0
    assert row["tip_uz"] == pytest.approx(case1.tip_deflection("exact", 48, "direct")[0], rel=1e-12)
    assert abs(row["tip_uz"] - case1.ABAQUS_TIP) <= 0.02 * abs(case1.ABAQUS_TIP)


def test_kernels_benchmark_times_the_same_numbers():
    """NumPy reference, Numba and Numba parallel kernels give the same energy, force and tangent (round-off)."""
    rows = kernels.main(["--sizes", "48,288", "--repeat", "1", "--kernels", "numpy,numba,numba-parallel"])
    assert [(r["elements"], r["kernel"]) for r in rows] == [(E, k) for E in (48, 288) for k in ("numpy", "numba", "numba-parallel")]
    assert all(r["rel_diff"] <= 1e-12 for r in rows)


def test_compare_backends_agree():
    """Statics: the same Newton iterations and factorizations; case 4 (dynamics, 50 steps): the same Newton
    iterations, the force-point histories within 2e-11 and the sensor voltages within 2e-9 (measured 1.7e-12
    and 1.9e-10)."""
    rows = compare_backends.main(["--quick"])
    assert [r["case"] for r in rows] == ["case1", "case3b", "case4"]
    for r in rows[:2]:
        assert r["ok"] and r["same_newton"] and r["same_factorizations"]
        assert r["rel_diff_u"] <= 3e-10  # measured 1.8e-12 (case 1), 3.1e-11 (case 3b)
    case4 = rows[2]
    assert case4["ok"] and case4["same_newton"] and case4["steps"] == 50
    assert case4["rel_diff_u"] <= 2e-11 and case4["rel_diff_V"] <= 2e-9


def test_assembly_back_ends_assemble_the_same_residual_and_tangent():
    rows = assembly.main(["--quick", "--repeat", "1", "--passes", "1"])
    assert [r["elements"] for r in rows] == [96, 288]
    for r in rows:
        assert r["residual_rel_diff"] <= 2e-13 and r["tangent_rel_diff"] <= 1e-13  # measured 1.7e-14 and 8.6e-15
        # the forms of before issue 15 (ufl.derivative, every term) and the written-out ones with every term:
        # measured 3.4e-16 and 0 from the scene's forms
        assert r["vs_before_rel_diff"] <= 5e-15 and r["vs_all_terms_rel_diff"] <= 1e-15


def test_static_solve_parallel_equals_serial_and_direct():
    rows = static_solve.main(["--quick"])
    assert len(rows) == 6 and all(r["ok"] for r in rows)
    for r in rows:
        if r["backend"] == "fenicsx":
            assert r["vs_direct"] <= 1e-8
        if r["backend"] == "fenicsx" and r["ranks"] == 2:
            assert r["vs_serial"] <= 1e-8 and len(r["peak_rss_mb"]) == 2


def test_compile_warm_is_a_cache_hit_with_the_same_forms():
    (row,) = bench_compile.main(["--quick"])
    assert row["cache_hit"]
    assert row["residual_norms"][0] == pytest.approx(row["residual_norms"][1], rel=1e-14)


def test_exudyn_peer_agrees_with_the_direct_back_end():
    if not peer_exudyn.available():
        pytest.skip("exudyn not installed")
    rows = exudyn_peer.main(["--quick"])
    assert len(rows) == 2
    for r in rows:  # different curvature measures, same mesh and load steps: measured 9.7e-7 (8 x 1) and 8.8e-6 (8 x 2)
        assert r["tip_rel_diff"] < 1e-4
        assert np.isfinite(r["ratio"])


def test_orderings_solve_the_same_systems():
    """Every MUMPS ordering the benchmark times is the one MUMPS used, and solves the plate tangent (relative
    residual <= 1e-6; measured 4e-9 at 756 and 7.9e-8 at 2 925 unknowns: a condition number ~1e12), with a fill
    within 25 % of PORD's (measured 0.83-1.0); PT-SCOTCH, where this MUMPS has none, is refused, not timed."""
    rows = orderings.main(["--quick"])
    assert {(r["grid"], r["matrix"]) for r in rows} == {(g, m) for g in ("12x6", "24x12") for m in ("direct", "fenicsx1", "fenicsx2")}
    for r in rows:
        if r["error"]:
            assert r["ordering"] == "ptscotch" and r["error"] == -38
            continue
        base = next(b for b in rows if (b["grid"], b["matrix"], b["ordering"]) == (r["grid"], r["matrix"], "pord"))
        assert r["used"] == r["ordering"] and r["rel_residual"] <= 1e-6
        assert 0.75 <= r["factor_entries"] / base["factor_entries"] <= 1.25
