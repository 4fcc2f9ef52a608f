"""The patch-overlap sweep (formulation.physics.scene.first_overlap, n log n) against the pairwise test,
and a verdict on 100 000 patches (issue 14: the pairwise check gave none in 5 minutes)."""

import copy
import random

import pytest

from formulation.physics.scene import SceneError, first_overlap, parse_scene
from tests.formulation.test_hostile_inputs import STATIC


def pairwise(rects):
    """All pairs (i < j) whose interiors intersect."""
    return {(i, j) for i, a in enumerate(rects) for j, b in enumerate(rects) if i < j
            and min(a[1], b[1]) > max(a[0], b[0]) and min(a[3], b[3]) > max(a[2], b[2])}


@pytest.mark.parametrize("seed", range(40))
def test_sweep_finds_an_overlap_exactly_when_the_pairwise_test_does(seed):
    rng = random.Random(seed)
    grid = rng.choice([4, 8, 16])  # corners on a grid: touching edges are frequent
    rects = []
    for _ in range(rng.randint(2, 25)):
        x0, y0 = rng.randrange(grid), rng.randrange(grid)
        rects.append((x0, rng.randint(x0 + 1, grid), y0, rng.randint(y0 + 1, grid)))
    found, expected = first_overlap(rects), pairwise(rects)
    assert (found is None) == (not expected)
    if found is not None:
        assert tuple(sorted(found)) in expected


def test_a_tiling_touches_but_does_not_overlap():
    rects = [(i, i + 1, j, j + 1) for i in range(30) for j in range(30)]
    assert first_overlap(rects) is None
    assert first_overlap(rects + [(10.5, 11.5, 3.5, 4.5)]) is not None


def test_a_verdict_on_100000_patches():
    data = copy.deepcopy(STATIC)
    data["plate"] = {"length": 1.0, "width": 1.0}
    data["loads"]["point"][0]["at"] = [1.0, 0.0]
    data["outputs"]["points"][0]["at"] = [1.0, 0.5]
    data["patches"] = [{"name": f"q{k}", "x": [(k % 316) / 316, (k % 316 + 1) / 316], "y": [(k // 316) / 317, (k // 316 + 1) / 317],
                        "top": {"material": "base", "thickness": 1e-4}} for k in range(100_000)]
    assert len(parse_scene(data).patches) == 100_000  # a tiling: no overlap
    data["patches"][-1].update(x=[0.0, 0.5], y=[0.0, 0.5])
    with pytest.raises(SceneError, match=r"patches: 'q0' and 'q99999' overlap and both put layers on the top"):
        parse_scene(data)
