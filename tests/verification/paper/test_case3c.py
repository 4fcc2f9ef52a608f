"""Paper case 3c (verification.paper.case3c): segmented patches at 500 V, on a coarse 12 x 6 mesh."""

import numpy as np
import pytest

from verification.paper import case3c

NX, NY = 12, 6


@pytest.fixture(scope="module")
def plate():
    return case3c.run(mesh=(NX, NY), load_steps=5)


def mirror_nodes(nodes, width):
    """Index of the node at (x, W - y) for every node (x, y)."""
    key = {(round(x, 9), round(y, 9)): i for i, (x, y) in enumerate(nodes)}
    return np.array([key[(round(x, 9), round(width - y, 9))] for x, y in nodes])


def test_deformed_plate_is_symmetric_about_the_centre_line(plate):
    """Patches, voltages and the clamp are symmetric about y = W/2, so is the solution:
    u_x(x, W - y) = u_x, u_y(x, W - y) = -u_y, u_z(x, W - y) = u_z at every node, to round-off
    (measured 1.2e-12 of max |u|)."""
    nodes, u = np.array(plate["nodes"]), np.array(plate["nodal_displacement"])
    m = mirror_nodes(nodes, 0.4)
    assert not np.array_equal(m, np.arange(len(m)))
    assert np.abs(u[m] * [1.0, -1.0, 1.0] - u).max() <= 1e-11 * np.abs(u).max()


def mirror_asymmetry(voltages, elements):
    """max |V(i, NY - 1 - j) - V(i, j)| / max |V| over the sensor elements (i, j)."""
    volts = {e: v for layer, vs in voltages.items() for e, v in zip(elements[layer], vs, strict=True)}
    assert len(volts) == 2 * 2 * NY  # two patches, two element columns each
    mirror = {e: (NY - 1 - e // NX) * NX + e % NX for e in volts}
    return max(abs(volts[mirror[e]] - v) for e, v in volts.items()) / max(abs(v) for v in volts.values())


def test_sensor_voltages_are_symmetric_about_the_centre_line(plate):
    """The sensor voltages of elements (i, j) and (i, NY - 1 - j) are equal, to round-off: measured 1.3e-10 of
    max |V| on the product (its Newton stop), 5.5e-12 on the direct back end."""
    assert mirror_asymmetry(plate["sensor_voltages"], plate["sensor_elements"]) <= 1e-9
    assert mirror_asymmetry(plate["direct"]["sensor_voltages"], plate["sensor_elements"]) <= 5e-11


def test_corners_deflect_more_than_mid_edge_with_a_central_dent(plate):
    """Paper Fig. 12: not a roll about y: the free corners deflect far more than the middle of the free
    edge, and the plate's centre moves the other way (the dent)."""
    uz = {name: u[2] for name, u in plate["points"].items()}
    assert abs(uz["corner"]) > 5 * abs(uz["mid_free_edge"])
    assert uz["corner"] < 0 < uz["centre"]
    assert plate["corner_uz_m"] == pytest.approx(plate["direct"]["points"]["corner"][2], rel=1e-12)


def test_the_direct_back_end_cross_checks_the_points_and_voltages(plate):
    """The product's output points and sensor voltages beside the direct back end's, within round-off."""
    assert plate["difference"]["points"] <= 1e-8 and plate["difference"]["sensor_voltages"] <= 1e-8


def test_figure_surface_is_the_solution_and_is_drawn(plate, tmp_path):
    """The figure's sampled surface (4 x 4 per element, shared edges merged; the direct back end's field) passes
    through that back end's output points' displacements (located and interpolated independently,
    verification.direct.post); the picture shows it."""
    surf = plate["surface"]
    assert len(surf["points"]) == (4 * NX + 1) * (4 * NY + 1) and len(surf["cells"]) == 16 * NX * NY
    for name, at in (("corner", (0.6, 0.4)), ("centre", plate["centre_at"])):
        k = np.argmin(np.hypot(surf["points"][:, 0] - at[0], surf["points"][:, 1] - at[1]))
        assert surf["displacement"][k] == pytest.approx(plate["direct"]["points"][name], rel=1e-10,
                                                        abs=1e-12 * np.abs(surf["displacement"]).max())
    pytest.importorskip("pyvista")
    imageio = pytest.importorskip("imageio.v3")
    case3c.plot(plate, tmp_path / case3c.PNG)
    img = imageio.imread(tmp_path / case3c.PNG)[..., :3].astype(float)
    plate_px = np.any(np.abs(img - img[0, 0]) > 3, axis=-1)
    assert 0.1 < plate_px.mean() < 0.8 and len(np.unique(img[plate_px], axis=0)) > 50
