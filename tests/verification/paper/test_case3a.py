"""Paper case 3a (verification.paper.case3a) on the product: the field convention's signs, the linearity at
small voltage, and the direct back end's cross-check."""

from formulation.physics.scene import load_scene
from verification.paper import CROSS_CHECK, case3a, solve
from verification.solving import relative_difference


def test_case3a_signs_follow_the_field_convention():
    """Width-first reading: E3 = -V/h gives Table 1's (+) and Table 2's (-) signs; E3 = +V/h flips both."""
    good = case3a.displacements(case3a.scene_for("width-first", "width-first", "E3=-V/h", "sensor"))
    assert all(u > 0 for u in good["node13"]) and all(u < 0 for u in good["node35"])
    bad = case3a.displacements(case3a.scene_for("width-first", "width-first", "E3=+V/h", "sensor"))
    assert all(u < 0 for u in bad["node13"]) and all(u > 0 for u in bad["node35"])


def test_case3a_small_voltage_is_linear_and_curvature_forms_agree():
    """At 1 V the response is linear: exact and linear curvature forms agree (measured 5.0e-8 relative)."""
    patches = [{"name": "p", "x": [0.1, 0.2], "y": [0.1, 0.3],
                "top": {"material": "pzt", "thickness": 0.5e-3, "role": "actuator", "voltage": 1.0},
                "bottom": {"material": "pzt", "thickness": 0.5e-3, "role": "sensor"}}]
    uz = {form: solve(load_scene(case3a.SCENE, {"patches": patches, "analysis": {"load_steps": 1, "curvature": form}}))
          .points["node35"][2] for form in ("exact", "linear")}
    assert abs(uz["exact"] - uz["linear"]) <= 5e-7 * abs(uz["exact"])


def test_case3a_default_reading_matches_the_cross_check():
    """The product's u_z of nodes 13 and 35 at every voltage against the direct back end's (round-off)."""
    scene = case3a.scene_for("width-first", "width-first", "E3=-V/h", "sensor")
    assert relative_difference(case3a.displacements(scene), case3a.displacements(scene, CROSS_CHECK)) <= 1e-8
