"""The field files (formulation.fields) and the finer sampling of the cubic field (formulation.physics.sampling).

The sampling is checked against a closed form: a position field in the span of the Adini element
(P3 + x^3 y + x y^3 per component) is reproduced exactly by its nodal values and slopes, so the sampled
displacement at every sub-point and the derivatives at every sub-cell centre equal the polynomial's
(to round-off, 1e-13 relative) on a graded mesh.  The writer is checked by reading its files back.
"""

from __future__ import annotations

import numpy as np
import pytest

from formulation.fields import Grid, cover_ids, read_frames, read_vtu, write_grid, write_series
from formulation.physics.sampling import default_subdivisions, sample_plate
from meshes.structured import grid_mesh

XS, YS = [0.0, 0.1, 0.25, 0.3], [0.0, 0.07, 0.2]
C = (0.3, -0.7, 1.1, 0.4, -0.9, 0.6)


def position(x, y):
    """r(x, y) and its derivatives (r_x, r_y, r_xx, r_yy, r_xy): a polynomial in the Adini span."""
    a, b, c, d, e, f = C
    r = np.stack([x + a * x**3 * y, y + b * x * y**3, c * x**3 + d * x**2 * y + e * y**3 + f * x * y], -1)
    rx = np.stack([1 + 3 * a * x**2 * y, b * y**3, 3 * c * x**2 + 2 * d * x * y + f * y], -1)
    ry = np.stack([a * x**3, 1 + 3 * b * x * y**2, d * x**2 + 3 * e * y**2 + f * x], -1)
    rxx = np.stack([6 * a * x * y, 0 * x, 6 * c * x + 2 * d * y], -1)
    ryy = np.stack([0 * x, 6 * b * x * y, 6 * e * y], -1)
    rxy = np.stack([3 * a * x**2, 3 * b * y**2, 2 * d * x + f], -1)
    return r, (rx, ry, rxx, ryy, rxy)


def test_sampled_field_is_exact_for_a_field_in_the_element_span():
    mesh = grid_mesh(XS, YS)
    x, y = mesh.nodes[:, 0], mesh.nodes[:, 1]
    r, (rx, ry, *_) = position(x, y)
    nodal = np.concatenate([r, rx, ry], axis=1)
    sp = sample_plate(mesh.nodes, mesh.elements, 4)
    n = sp.subdivisions
    assert len(sp.points) == (3 * n + 1) * (2 * n + 1) and len(sp.cells) == 6 * n * n  # shared edges merged
    px, py = sp.points[:, 0], sp.points[:, 1]
    assert np.abs(sp.displacement(nodal) - (position(px, py)[0] - sp.points)).max() < 1e-13
    centres = sp.points[sp.cells].mean(axis=1)  # the sub-cells are rectangles: the mean of their corners
    want = np.concatenate(position(centres[:, 0], centres[:, 1])[1], axis=1)
    assert np.abs(sp.centre_state(nodal) - want).max() < 1e-12
    inside = mesh.nodes[mesh.elements[sp.element]]  # every sub-cell lies in its element
    assert np.all((centres[:, :2] >= inside.min(axis=1)) & (centres[:, :2] <= inside.max(axis=1)))
    area = np.cross(sp.points[sp.cells[:, 1]] - sp.points[sp.cells[:, 0]], sp.points[sp.cells[:, 3]] - sp.points[sp.cells[:, 0]])[:, 2]
    assert np.all(area > 0) and area.sum() == pytest.approx(0.3 * 0.2, rel=1e-12)  # counter-clockwise, tiling the plate


def test_default_subdivisions():
    assert [default_subdivisions(e) for e in (1, 625, 2500, 10000, 10**6)] == [8, 8, 4, 2, 2]


def test_grid_and_series_files_read_back_in_double_precision(tmp_path):
    grid = Grid(np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0], [2, 1, 0.0]]),
                np.array([[0, 1, 2, 3], [1, 4, 5, 2]]), {"element": np.array([0, 1])})
    u = np.arange(18.0).reshape(6, 3) / 3.0  # not representable in float32
    assert write_grid(tmp_path, "one", grid, {"displacement": u, "v": np.array([0.1, -0.2])}) == ["one.vtu"]
    points, cells, data, fdata = read_vtu(tmp_path / "one.vtu")
    assert np.array_equal(points, grid.points) and np.array_equal(cells, grid.cells)
    assert np.array_equal(data["displacement"], u) and np.array_equal(data["v"], [0.1, -0.2]) and fdata["TimeValue"] == 0.0
    assert 'type="Float32"' not in (tmp_path / "one.vtu").read_text()
    frames = [(0.5, {"displacement": u}), ("mode 2: 81.3 Hz", {"displacement": 2 * u})]
    assert write_series(tmp_path, "modes", grid, frames) == ["modes.pvd", "modes"]
    back = read_frames(tmp_path / "modes.pvd")
    assert [(t, name) for t, name, _ in back] == [(0.5, None), (1.0, "mode 2: 81.3 Hz")]
    assert np.array_equal(back[1][2][2]["displacement"], 2 * u) and back[1][2][3]["label"] == "mode 2: 81.3 Hz"
    with pytest.raises(ValueError, match="field 'bad': first axis 5, expected 6 \\(points\\) or 2 \\(cells\\)"):
        write_grid(tmp_path, "bad", grid, {"bad": np.zeros(5)})


def test_cover_ids_number_distinct_covers_in_sorted_order():
    assert cover_ids([(), ("b",), ("b", "a"), ("a", "b"), ("b",), []]).tolist() == [0, 2, 1, 1, 2, 0]
