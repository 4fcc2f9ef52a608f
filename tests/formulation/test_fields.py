"""The field files (formulation.fields) and the finer sampling of the cubic field (formulation.physics.sampling).

The sampling is checked against a closed form: a position field in the span of the Adini element
(P3 + x^3 y + x y^3 per component) is reproduced exactly by its nodal values and slopes, so the sampled
displacement at every sub-point and the derivatives at every sub-cell centre equal the polynomial's
(to round-off, 1e-13 relative) on a graded mesh.  The writer is checked by reading its files back.
"""

from __future__ import annotations

import base64
import struct
import xml.etree.ElementTree as ET
import zlib

import meshio
import numpy as np
import pytest

from formulation.fields import (
    FieldFormat,
    Grid,
    cover_ids,
    frame_indices,
    mode_field_data,
    read_frames,
    read_vtu,
    write_grid,
    write_series,
)
from formulation.physics.sampling import default_subdivisions, sample_plate, subdivisions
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
    """About TARGET_SUBCELLS = 4000 sub-cells, 2 to 8 per element edge: sqrt(4000 / E) rounded down."""
    assert [default_subdivisions(e) for e in (1, 62, 96, 400, 1000, 10**6)] == [8, 8, 6, 3, 2, 2]
    assert subdivisions(400, 5) == 5 and subdivisions(400, None) == 3


def _vtk_zlib_decode(text):
    """An independent reading of VTK's compressed inline layout: base64(UInt64 header [blocks, block size, last
    block size, compressed sizes...]) + base64(zlib blocks)."""
    blocks = struct.unpack("<Q", base64.b64decode(text[:12])[:8])[0]
    head = 4 * -(-8 * (3 + blocks) // 3)
    header = struct.unpack(f"<{3 + blocks}Q", base64.b64decode(text[:head]))
    data, pos, out = base64.b64decode(text[head:]), 0, b""
    for size in header[3:]:
        out += zlib.decompress(data[pos:pos + size])
        pos += size
    assert len(out) == (blocks - 1) * header[1] + header[2]  # the last block's size as the header says
    return out


def test_compressed_files_decode_independently_and_in_meshio(tmp_path):
    """zlib blocks (a 3-block array) decoded without formulation.fields, and by meshio; float32 halves the values."""
    n = 3000  # 3000 x 3 doubles = 72 000 bytes: 3 blocks of 32 768
    pts = np.column_stack([np.arange(n + 1.0), np.zeros(n + 1), np.zeros(n + 1)])
    grid = Grid(np.vstack([pts, pts + [0, 1, 0]]), np.array([[i, i + 1, n + 2 + i, n + 1 + i] for i in range(n)]))
    u = np.sin(np.arange(3.0 * (2 * n + 2))).reshape(-1, 3)
    write_grid(tmp_path, "z", grid, {"displacement": u})
    root = ET.parse(tmp_path / "z.vtu").getroot()
    assert root.get("compressor") == "vtkZLibDataCompressor"
    el = root.find(".//PointData/DataArray[@Name='displacement']")
    assert np.array_equal(np.frombuffer(_vtk_zlib_decode(el.text), "<f8").reshape(-1, 3), u)
    mesh = meshio.read(tmp_path / "z.vtu")
    assert np.array_equal(mesh.point_data["displacement"], u) and np.array_equal(mesh.cells[0].data, grid.cells)
    write_grid(tmp_path, "f", grid, {"displacement": u}, fmt=FieldFormat(precision="float32"))
    back = read_vtu(tmp_path / "f.vtu")[2]["displacement"]
    assert back.dtype == np.float32 and np.abs(back - u).max() <= 6e-8  # float32's half ulp at 1
    assert meshio.read(tmp_path / "f.vtu").point_data["displacement"].dtype == np.float32


def test_frame_indices_keep_the_first_and_last_and_thin_by_interval():
    t = np.arange(1001) * 1e-3  # case 4: 1000 steps of 1 ms
    assert frame_indices(t) == list(range(0, 1001, 10))  # MAX_FRAMES = 101: every 10th
    assert frame_indices(t[:51]) == list(range(51))
    assert frame_indices(t[:11], interval=0.0045) == [0, 5, 10]
    assert frame_indices(t[:12], interval=0.005) == [0, 5, 10, 11]  # the last recorded time always


def test_field_files_of_400_elements_and_51_frames_fit_in_30_mb(tmp_path):
    """The default sampling (3 x 3 per element at 400 elements) and zlib: measured 18.1 MB (the former 8 x 8,
    uncompressed: 309 MB) for case 4 at 20 x 20 over 50 steps; here the same sizes with a smooth synthetic field."""
    mesh = grid_mesh(np.linspace(0, 0.6, 21), np.linspace(0, 0.4, 21))
    sp = sample_plate(mesh.nodes, mesh.elements, subdivisions(len(mesh.elements)))
    grid = Grid(sp.points, sp.cells, {"element": sp.element, "laminated": np.ones(len(sp.cells)),
                                      "has_sensor": np.ones(len(sp.cells)), "cover": np.ones(len(sp.cells), dtype=np.int64)})
    x, y = mesh.nodes[:, 0], mesh.nodes[:, 1]
    frames = []
    for k in range(51):
        r, (rx, ry, *_) = position(x * (1 + 1e-3 * k), y)
        nodal = np.concatenate([r, rx, ry], axis=1)
        g = sp.centre_state(nodal)
        frames.append((1e-3 * k, {"displacement": sp.displacement(nodal), "sensor_voltage": g[:, 2],
                                  "membrane_strain": g[:, :3], "curvature": g[:, 9:12]}))
    write_series(tmp_path, "plate", grid, frames)
    size = sum(f.stat().st_size for f in tmp_path.rglob("*") if f.is_file())
    assert size <= 30e6, size  # measured 17.4 MB


def test_grid_and_series_files_read_back_in_double_precision(tmp_path):
    grid = Grid(np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0], [2, 1, 0.0]]),
                np.array([[0, 1, 2, 3], [1, 4, 5, 2]]), {"element": np.array([0, 1])})
    u = np.arange(18.0).reshape(6, 3) / 3.0  # not representable in float32
    assert write_grid(tmp_path, "one", grid, {"displacement": u, "v": np.array([0.1, -0.2])}) == ["one.vtu"]
    points, cells, data, fdata = read_vtu(tmp_path / "one.vtu")
    assert np.array_equal(points, grid.points) and np.array_equal(cells, grid.cells)
    assert np.array_equal(data["displacement"], u) and np.array_equal(data["v"], [0.1, -0.2]) and fdata["TimeValue"] == 0.0
    assert 'type="Float32"' not in (tmp_path / "one.vtu").read_text()
    assert write_grid(tmp_path, "raw", grid, {"displacement": u}, fmt=FieldFormat(compress=False)) == ["raw.vtu"]
    assert "compressor" not in (tmp_path / "raw.vtu").read_text() and np.array_equal(read_vtu(tmp_path / "raw.vtu")[2]["displacement"], u)
    frames = [(0.5, {"displacement": u}), ("mode 2: 81.3 Hz", {"displacement": 2 * u})]
    assert write_series(tmp_path, "modes", grid, frames) == ["modes.pvd", "modes"]
    back = read_frames(tmp_path / "modes.pvd")
    assert [(t, name) for t, name, _ in back] == [(0.5, None), (1.0, "mode 2: 81.3 Hz")]
    assert np.array_equal(back[1][2][2]["displacement"], 2 * u) and back[1][2][3]["label"] == "mode 2: 81.3 Hz"
    modes = [{"index": 1, "frequency": 12.5, "omega": 78.5}, {"index": 2, "load_factor": -3.0}]
    write_series(tmp_path, "m", grid, [(1.0, {"displacement": u}), (2.0, {"displacement": u})], field_data=mode_field_data(modes))
    fd = [f[2][3] for f in read_frames(tmp_path / "m.pvd")]
    assert (fd[0]["frequency"], fd[0]["omega"], fd[0]["mode"], fd[1]["load_factor"]) == (12.5, 78.5, 1.0, -3.0)
    with pytest.raises(ValueError, match="field 'bad': first axis 5, expected 6 \\(points\\) or 2 \\(cells\\)"):
        write_grid(tmp_path, "bad", grid, {"bad": np.zeros(5)})


def test_cover_ids_number_distinct_covers_in_sorted_order():
    assert cover_ids([(), ("b",), ("b", "a"), ("a", "b"), ("b",), []]).tolist() == [0, 2, 1, 1, 2, 0]
