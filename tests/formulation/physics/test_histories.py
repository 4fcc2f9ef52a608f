"""Every history kind at hand-picked times, including both sides of its kinks (formulation.physics.histories)."""

import math

import pytest

from formulation.physics.histories import CONSTANT, parse_history
from formulation.physics.scene import SceneError


def error(key, msg):
    raise SceneError(f"{key}: {msg}")


def history(**table):
    return parse_history("h", table, error)


def test_constant_and_default():
    assert [CONSTANT(t) for t in (-1.0, 0.0, 7.5)] == [1.0, 1.0, 1.0]
    assert history(kind="constant")(3.0) == 1.0


def test_step_switches_on_at_t0():
    step = history(kind="step", t0=0.5)
    assert [step(t) for t in (0.0, 0.4999999, 0.5, 2.0)] == [0.0, 0.0, 1.0, 1.0]
    assert [history(kind="step")(t) for t in (-1e-9, 0.0)] == [0.0, 1.0]  # t0 = 0 by default


def test_ramp_is_linear_then_flat():
    ramp = history(kind="ramp", t_ramp=0.2)
    assert [ramp(t) for t in (-1.0, 0.0, 0.05, 0.15, 0.2, 1.0)] == pytest.approx([0.0, 0.0, 0.25, 0.75, 1.0, 1.0], abs=1e-15)


def test_harmonic_with_every_parameter_and_the_defaults():
    harm = history(kind="harmonic", frequency=2.0, amplitude=3.0, phase=0.5, offset=0.25)
    for t in (0.0, 0.1, 0.37):
        assert harm(t) == pytest.approx(0.25 + 3.0 * math.sin(4.0 * math.pi * t + 0.5), abs=1e-15)
    plain = history(kind="harmonic", frequency=4.0)
    assert [plain(t) for t in (0.0, 1 / 16, 1 / 8, 3 / 16)] == pytest.approx([0.0, 1.0, 0.0, -1.0], abs=1e-15)


def test_table_interpolates_and_holds_its_end_values():
    tab = history(kind="table", t=[0.0, 1.0, 3.0], value=[0.0, 2.0, -1.0])
    assert [tab(t) for t in (-1.0, 0.0, 0.5, 1.0, 2.0, 3.0, 5.0)] == pytest.approx([0.0, 0.0, 1.0, 2.0, 0.5, -1.0, -1.0], abs=1e-15)


def test_release_is_one_at_zero_only():
    rel = history(kind="release")
    assert [rel(t) for t in (0.0, 1e-12, 0.5)] == [1.0, 0.0, 0.0]


@pytest.mark.parametrize("table,message", [
    ({"kind": "ramp"}, "t_ramp: missing"),
    ({"kind": "ramp", "t_ramp": 0.0}, "t_ramp: must be > 0"),
    ({"kind": "harmonic", "frequency": -1.0}, "frequency: must be > 0"),
    ({"kind": "table", "t": [0.0, 1.0, 2.0], "value": [1.0, 2.0]}, "value: needs as many entries as t"),
    ({"kind": "step", "t_ramp": 1.0}, "t_ramp: unknown key for a step history"),
    ({"kind": "pulse"}, "kind: must be one of"),
])
def test_bad_tables_are_refused_by_key(table, message):
    with pytest.raises(SceneError, match=message):
        parse_history("h", table, error)
