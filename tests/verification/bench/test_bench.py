"""The benchmarks' quick modes run and compare the same things (the numbers they time agree); no timing asserted."""

import numpy as np
import pytest

pytest.importorskip("dolfinx")


def test_assembly_back_ends_assemble_the_same_residual_and_tangent():
    from verification.bench import assembly

    rows = assembly.main(["--quick", "--repeat", "1"])
    assert [r["elements"] for r in rows] == [96, 288]
    for r in rows:
        assert r["residual_rel_diff"] <= 1e-10 and r["tangent_rel_diff"] <= 1e-10
        assert all(v > 0 for v in (*r["direct"].values(), *r["fenicsx"].values()))


def test_static_solve_parallel_equals_serial_and_direct():
    from verification.bench import static_solve

    rows = static_solve.main(["--quick"])
    assert len(rows) == 6 and all(r["ok"] for r in rows)
    for r in rows:
        if r["backend"] == "fenicsx":
            assert r["vs_direct"] <= 1e-8
        if r["backend"] == "fenicsx" and r["ranks"] == 2:
            assert r["vs_serial"] <= 1e-8 and len(r["peak_rss_mb"]) == 2


def test_compile_warm_is_a_cache_hit_with_the_same_forms():
    from verification.bench import compile as bench_compile

    (row,) = bench_compile.main(["--quick"])
    assert row["cache_hit"]
    assert row["residual_norms"][0] == pytest.approx(row["residual_norms"][1], rel=1e-14)


def test_exudyn_peer_agrees_with_the_direct_back_end():
    from verification.bench import exudyn_peer
    from verification.peers import exudyn as peer_exudyn

    if not peer_exudyn.available():
        pytest.skip("exudyn not installed")
    rows = exudyn_peer.main(["--quick"])
    assert len(rows) == 2
    for r in rows:  # discretisation-level agreement (different curvature measures), same mesh and load steps
        assert r["tip_rel_diff"] < 1e-3
        assert np.isfinite(r["ratio"])
