"""The paper's static examples with the direct back end, against ABAQUS, the paper's statements and
symmetry.  The verification scripts are imported, so what the README reports is what is tested."""

import numpy as np
import pytest

from formulation.physics.scene import load_scene
from verification.direct.run import run_direct
from verification.paper import case1, case3a

SCENES = "verification/paper/scenes"


@pytest.fixture(scope="module")
def case1_tips():
    return {form: case1.tip_deflection(form, 48)[0] for form in case1.FORMS}


def test_case1_exact_within_2_percent_of_abaqus(case1_tips):
    assert abs(case1_tips["exact"] - case1.ABAQUS_TIP) <= 0.02 * abs(case1.ABAQUS_TIP)


def test_case1_simplified_within_half_percent_of_exact(case1_tips):
    assert abs(case1_tips["simplified"] - case1_tips["exact"]) <= 0.005 * abs(case1_tips["exact"])


def test_case1_linear_curvature_deflects_more(case1_tips):
    """Paper: the linear form converges to a clearly larger deflection (here by more than 10%)."""
    assert case1_tips["linear"] < 1.1 * case1_tips["exact"] < 0


def run(case, **overrides):
    result, ok = run_direct(load_scene(f"{SCENES}/{case}.toml", overrides), progress=False)
    assert ok, result["solver"]["message"]
    return result


def corner_uz(force, form):
    loads = {"point": [{"at": [0.6, 0.4], "force": [0.0, 0.0, -force]}]}
    return run("case2", loads=loads, analysis={"load_steps": 3, "curvature": form})["steps"][-1]["points"][0]["displacement"][2]


def test_case2_linear_form_departs_from_exact_as_the_force_grows():
    """Paper sec. 3.2 / Fig. 7: at moderate force linear and exact curvature agree within 1 %; with
    growing force the linear form departs, deflecting more (the paper puts the 1 % limit at 30 N;
    here it is passed near 22 N: see README)."""
    gap = {f: (corner_uz(f, "linear") - corner_uz(f, "exact")) / corner_uz(f, "exact") for f in (10.0, 30.0)}
    assert 0 < gap[10.0] < 0.01
    assert gap[30.0] > 3 * gap[10.0]


def test_case2_sensor_voltages_vanish_without_load_and_scale_at_small_load():
    """Open-circuit sensor voltages are linear in a small load: V(2 F) = 2 V(F) to 1e-3."""
    small = {"analysis": {"load_steps": 1}}
    v1 = run("case2", loads={"point": [{"at": [0.6, 0.4], "force": [0, 0, -1e-3]}]}, **small)["sensor_voltages"]
    v2 = run("case2", loads={"point": [{"at": [0.6, 0.4], "force": [0, 0, -2e-3]}]}, **small)["sensor_voltages"]
    a, b = (np.array(next(iter(v.values()))["voltages"]) for v in (v1, v2))
    assert np.abs(b - 2 * a).max() <= 1e-3 * np.abs(b).max()


def test_case3a_signs_follow_the_field_convention():
    """Width-first reading: E3 = -V/h gives Table 1's (+) and Table 2's (-) signs; E3 = +V/h flips both."""
    good = case3a.displacements(case3a.scene_for("width-first", "width-first", "E3=-V/h", "sensor"))
    assert all(u > 0 for u in good["node13"]) and all(u < 0 for u in good["node35"])
    bad = case3a.displacements(case3a.scene_for("width-first", "width-first", "E3=+V/h", "sensor"))
    assert all(u < 0 for u in bad["node13"]) and all(u > 0 for u in bad["node35"])


def test_case3a_small_voltage_is_linear_and_curvature_forms_agree():
    """At 1 V the response is linear: exact and linear curvature forms agree to 1e-3."""
    over = {"analysis": {"load_steps": 1}, "patches": [{"name": "p", "x": [0.1, 0.2], "y": [0.1, 0.3],
            "top": {"material": "pzt", "thickness": 0.5e-3, "role": "actuator", "voltage": 1.0},
            "bottom": {"material": "pzt", "thickness": 0.5e-3, "role": "sensor"}}]}
    ex = run("case3a", **over)["steps"][-1]["points"][1]["displacement"][2]
    li = run("case3a", patches=over["patches"], analysis={"load_steps": 1, "curvature": "linear"})["steps"][-1]["points"][1]["displacement"][2]
    assert abs(ex - li) <= 1e-3 * abs(ex)


def test_case3b_coarse_is_symmetric_about_the_centre_line():
    """Loads and supports are symmetric in y: the corners (0.6, 0) and (0.6, 0.4) move alike."""
    res = run("case3b", mesh={"nx": 12, "ny": 4}, analysis={"load_steps": 5},
              outputs={"points": [{"name": "A", "at": [0.6, 0.4]}, {"name": "B", "at": [0.6, 0.0]}]})
    a, b = (np.array(p["displacement"]) for p in res["steps"][-1]["points"])
    assert abs(a[2] - b[2]) <= 1e-8 * abs(a[2]) and a[2] < 0
    assert abs(a[1] + b[1]) <= 1e-8 * abs(a[2])


def test_case3c_coarse_corners_deflect_more_than_mid_edge_with_a_central_dent():
    """Paper Fig. 12: not a roll about y: the free corners deflect far more than the middle of the free
    edge, and the plate's centre moves the other way (the dent)."""
    res = run("case3c", mesh={"nx": 12, "ny": 6}, analysis={"load_steps": 5})
    pts = {p["name"]: p["displacement"][2] for p in res["steps"][-1]["points"]}
    assert abs(pts["corner"]) > 5 * abs(pts["mid_free_edge"])
    assert pts["corner"] < 0 < pts["centre"]
