"""Paper case 3b (verification.paper.case3b): two-sided actuators, 0-1000 V, on a coarse 12 x 8 mesh."""

import numpy as np
import pytest

from formulation.physics.scene import load_scene
from verification.paper import case3b, solve


@pytest.fixture(scope="module")
def sweep():
    """10 load steps of 100 V."""
    return case3b.run(mesh=(12, 8), load_steps=10)


def test_deflection_grows_monotonically_and_saturates(sweep):
    """Fig. 10 is nonlinear: |u_z(A)| rises at every step, ever less than the linear response
    (the ratio falls at every step), ending below half of it (0.32 here, 0.34 on 24 x 12)."""
    uz, linear = np.array(sweep["uz_m"]), np.array(sweep["linear_response_m"])
    assert sweep["voltage_V"][-1] == pytest.approx(1000.0, rel=1e-14) and np.all(uz < 0)
    assert np.all(np.diff(uz) < 0)
    ratio = uz / linear
    assert np.all(np.diff(ratio) < 0) and 0 < ratio[-1] < 0.5
    assert sweep["ratio_to_linear_response"] == ratio[-1]


def test_the_direct_back_end_cross_checks_the_curve(sweep):
    """The direct back end's curve beside the product's, the same load steps, within round-off."""
    assert len(sweep["direct"]["uz_m"]) == len(sweep["uz_m"]) and sweep["difference"]["uz_m"] <= 1e-8


def test_small_voltage_solve_is_the_linear_response():
    """The nonlinear solve at 1 V and 10 V against linear theory (one solve with the flat plate's
    tangent): departure 2.6e-6 at 1 V, growing as V^2 (the response is odd in V): ratio 100.04."""
    runs = case3b.voltage_sweep((1.0, 10.0), mesh=(12, 8), load_steps=1)
    dev = {v: 1.0 - r["ratio_to_linear_response"] for v, r in zip((1.0, 10.0), runs, strict=True)}
    assert 0 < dev[1.0] < 3e-5
    assert dev[10.0] / dev[1.0] == pytest.approx(100.0, rel=4e-3)


def test_corners_move_alike_about_the_centre_line():
    """Loads and supports are symmetric in y: the corners (0.6, 0) and (0.6, 0.4) move alike, to round-off."""
    scene = load_scene(case3b.SCENE, {"mesh": {"nx": 12, "ny": 4}, "analysis": {"load_steps": 5},
                                      "outputs": {"points": [{"name": "A", "at": [0.6, 0.4]}, {"name": "B", "at": [0.6, 0.0]}]}})
    points = solve(scene).points
    a, b = points["A"], points["B"]
    assert abs(a[2] - b[2]) <= 1e-8 * abs(a[2]) and a[2] < 0
    assert abs(a[1] + b[1]) <= 1e-8 * abs(a[2])
