"""gmsh meshes that follow patch boundaries (issue #4): geometry, physical groups, patch test, convergence, back ends."""

import copy
import tomllib

import numpy as np
import pytest

from formulation import cli
from formulation.fields import read_vtu
from formulation.physics import shape
from formulation.physics.scene import SceneError, parse_scene
from formulation.show import has_pyvista
from meshes import mesh_for_scene
from meshes.gmsh_mesh import axis_division, cell_tags, gmsh_mesh, read_msh, tag_colours
from meshes.structured import element_patches, scene_mesh
from tests.cli_runner import run_cli
from verification.direct.model import System, build_model
from verification.direct.run import run_direct
from verification.paper import SCENES
from verification.studies.gmsh_convergence import CORNER, corner_deflections, moved_patch_scene

CASE3A = SCENES / "case3a.toml"
PZT = {"material": "pzt", "thickness": 0.5e-3}


def case3a_data():
    with open(CASE3A, "rb") as fh:
        return tomllib.load(fh)


def three_patch_data(**mesh):
    """Plate 0.6 x 0.4; an actuator, an overlapping bottom sensor and a thin strip, none on a uniform grid."""
    data = case3a_data()
    data["patches"] = [
        {"name": "act", "x": [0.13, 0.27], "y": [0.11, 0.29], "top": dict(PZT, role="actuator", voltage=200.0)},
        {"name": "sens", "x": [0.21, 0.43], "y": [0.05, 0.17], "bottom": dict(PZT, role="sensor")},
        {"name": "strip", "x": [0.35, 0.57], "y": [0.305, 0.335], "top": dict(PZT, role="actuator", voltage=-150.0)},
    ]
    data["mesh"] = {"mesher": "gmsh", "size": 0.04, "grading": [0.6, 1.4], **mesh}
    data["loads"] = {"point": [{"at": [0.47, 0.23], "force": [0.0, 0.0, -1.0]}]}
    data["outputs"] = {"points": [{"name": "corner", "at": [0.6, 0.4]}, {"name": "mid", "at": [0.3, 0.2]}]}
    data["analysis"].update(load_steps=1)
    return data


@pytest.fixture(scope="module")
def three():
    scene = parse_scene(three_patch_data())
    return scene, mesh_for_scene(scene)


def cell_boxes(mesh):
    """[x0, x1] x [y0, y1] of every cell from its node coordinates (not from origin/l/w)."""
    p = mesh.nodes[mesh.elements]
    return p[:, :, 0].min(1), p[:, :, 0].max(1), p[:, :, 1].min(1), p[:, :, 1].max(1)


# --------------------------------------------------------------------------- geometry and tags
def test_three_patches_off_any_uniform_grid_are_refused_by_the_structured_mesher(three):
    scene, _ = three
    data = three_patch_data()
    data["mesh"] = {"nx": 12, "ny": 8}
    with pytest.raises(SceneError, match=r"patches\[0\]\.x: 0\.13 is not on an element edge"):
        scene_mesh(parse_scene(data))


def test_element_edges_follow_every_patch_boundary_and_tags_match_the_geometry(three):
    scene, mesh = three
    x0, x1, y0, y1 = cell_boxes(mesh)
    cover = element_patches(mesh, scene.patches)
    assert mesh.num_elements > 50
    for p in scene.patches:
        ox = np.minimum(x1, p.x[1]) - np.maximum(x0, p.x[0])
        oy = np.minimum(y1, p.y[1]) - np.maximum(y0, p.y[0])
        overlap = np.clip(ox, 0, None) * np.clip(oy, 0, None)
        area = (x1 - x0) * (y1 - y0)
        inside = overlap > 0.5 * area
        # every cell lies wholly inside or wholly outside the patch: its boundary is made of cell edges
        assert np.all((np.abs(overlap - area) < 1e-12 * area) | (overlap < 1e-12 * area)), p.name
        # the inside cells tile the patch exactly
        assert area[inside].sum() == pytest.approx((p.x[1] - p.x[0]) * (p.y[1] - p.y[0]), rel=1e-12)
        # the physical group tags exactly those cells
        tagged = np.array([p.name in c for c in cover])
        assert np.array_equal(tagged, inside), p.name
        assert np.array_equal(tagged, np.array([p.name in c for c in mesh.cell_patches]))
    # the overlap of act (top) and sens (bottom) carries both, in scene order
    both = [c for c in cover if len(c) == 2]
    assert both and set(both) == {("act", "sens")}
    assert sum(area[[c == ("act", "sens") for c in cover]]) == pytest.approx(0.06 * 0.06, rel=1e-12)


def test_cover_comes_from_the_physical_groups_not_from_geometry(three):
    """Swap the group names of two patches: the solver's cover follows the names."""
    scene, mesh = three
    swap = {"act": "strip", "strip": "act"}
    from dataclasses import replace
    fake = replace(mesh, cell_patches=tuple(tuple(swap.get(n, n) for n in c) for c in mesh.cell_patches))
    cover = element_patches(fake, scene.patches)
    x0, x1, _, _ = cell_boxes(mesh)
    act = np.array(["act" in c for c in cover])
    assert act.any() and np.all(x0[act] >= 0.35 - 1e-12)  # the strip's cells, now named act
    model = build_model(scene, mesh=fake)
    assert model.element_cover == cover


def test_grid_lines_graded_and_points_snapped_to_nodes(three):
    scene, mesh = three
    xs = np.unique(mesh.nodes[:, 0])
    ys = np.unique(mesh.nodes[:, 1])
    assert len(xs) * len(ys) == mesh.num_nodes  # a tensor grid
    for v in (0.13, 0.21, 0.27, 0.35, 0.43, 0.47, 0.57, 0.3):  # patch edges and snapped point x
        assert np.min(np.abs(xs - v)) == 0.0
    for v in (0.05, 0.11, 0.17, 0.23, 0.29, 0.305, 0.335, 0.2):
        assert np.min(np.abs(ys - v)) == 0.0
    # grading [0.6, 1.4]: target size h(x) = 0.04 * 0.6^(x / 0.6), h(y) = 0.04 * 1.4^(y / 0.4); no cell is larger
    dx, dy = np.diff(xs), np.diff(ys)
    assert np.all(dx <= 1.02 * 0.04 * 0.6 ** (0.5 * (xs[1:] + xs[:-1]) / 0.6))
    assert np.all(dy <= 1.02 * 0.04 * 1.4 ** (0.5 * (ys[1:] + ys[:-1]) / 0.4))
    assert dx[:3].min() > 1.25 * dx[-3:].max()  # graded: ~0.04 near x = 0, ~0.024 near x = L
    for key, at in (("loads.point[0]", (0.47, 0.23)), ("outputs.points[0]", (0.6, 0.4)), ("outputs.points[1]", (0.3, 0.2))):
        assert np.array_equal(mesh.nodes[mesh.points[key]], at)
    # axis_division counts: each interval gets ceil(int dx / h) elements
    lines, counts, ratios = axis_division(scene, 0)
    assert counts.sum() == len(xs) - 1 and np.all(ratios < 1.0)


def test_orientation_edges_and_conformity(three):
    scene, mesh = three
    mesh.check_orientation()
    p = mesh.nodes[mesh.elements]
    assert np.all(p[:, 1, 0] > p[:, 0, 0]) and np.all(p[:, 3, 1] > p[:, 0, 1])  # xi along +x, eta along +y
    # cells numbered row by row like the structured mesh, no two cells alike
    c = mesh.centers()
    assert np.all(np.lexsort((c[:, 0], c[:, 1])) == np.arange(mesh.num_elements))
    # edge groups: exactly the nodes on each plate edge (checked geometrically here)
    for edge, (a, v) in {"x=0": (0, 0.0), "x=L": (0, 0.6), "y=0": (1, 0.0), "y=W": (1, 0.4)}.items():
        assert np.array_equal(mesh.nodes_on_edge(edge, 0.6, 0.4), np.flatnonzero(mesh.nodes[:, a] == v))
    # conforming: every interior edge in two cells, total area = plate
    assert float(np.sum(mesh.l * mesh.w)) == pytest.approx(0.24, rel=1e-13)


def test_cell_tags_and_msh_round_trip(three, tmp_path):
    scene, mesh = three
    values, names = cell_tags(mesh, scene.patches)
    assert names["plate"] == 1 and names["act"] == 2 and names["sens"] == 3 and names["strip"] == 4 and names["act+sens"] == 5
    cover = element_patches(mesh, scene.patches)
    for e in range(mesh.num_elements):
        assert values[e] == names["+".join(cover[e]) if cover[e] else "plate"]
    written = gmsh_mesh(scene, msh=tmp_path / "m.msh")
    back = read_msh(tmp_path / "m.msh")
    assert np.abs(back.nodes - written.nodes).max() < 1e-15 and np.array_equal(back.elements, written.elements)
    assert back.cell_patches == written.cell_patches == mesh.cell_patches
    assert {k: v.tolist() for k, v in back.edges.items()} == {k: v.tolist() for k, v in mesh.edges.items()}


def test_cli_mesh_writes_msh_vtu_png(tmp_path):
    data = three_patch_data()
    path = tmp_path / "three.toml"
    path.write_text(_toml(data))
    out = tmp_path / "out" / "three.msh"
    done = run_cli(["mesh", path, "-o", out], cpu_seconds=120)  # a fresh interpreter: the picture's text (VTK) aborts
    assert done.code == 0, done.stderr[-2000:]                  # where dolfinx 0.5.2 is loaded (tests/formulation/test_show.py)
    assert cli.main(["check", str(path)]) == 0
    points, _, fields, _ = read_vtu(out.with_suffix(".vtu"))
    scene = parse_scene(data)
    mesh = mesh_for_scene(scene)
    values, names = cell_tags(mesh, scene.patches)
    assert np.array_equal(fields["patch_tag"], values)
    assert np.allclose(points[:, :2], mesh.nodes, rtol=0, atol=1e-15)
    if has_pyvista():  # the picture is optional (tools/setup.sh installs pyvista); the msh and vtu are not
        _assert_mesh_picture(out.with_suffix(".png"), tag_colours(values), names)
    else:
        assert not out.with_suffix(".png").exists() and "three.png" not in done.stdout
    assert read_msh(out).num_elements == mesh.num_elements
    # a structured scene goes through gmsh on the same grid
    assert run_cli(["mesh", CASE3A, "-o", tmp_path / "s.msh"], cpu_seconds=120).code == 0
    ref = scene_mesh(parse_scene(case3a_data()))
    back = read_msh(tmp_path / "s.msh")
    assert np.abs(back.nodes - ref.nodes).max() < 1e-15 and np.array_equal(back.elements, ref.elements)


def _assert_mesh_picture(png, colours, names):
    """The top view of plot_mesh (window 1000 x 800, the 0.6 x 0.4 plate filling 70 % of the fit): the pixels
    at a point of each patch stack have that stack's colour (the most common of 7 x 7 pixels: cell edges are black)."""
    imageio = pytest.importorskip("imageio.v3")
    img = imageio.imread(png)[..., :3].astype(float) / 255
    h, w = img.shape[:2]
    half_h = max(0.4, 0.6 * h / w) / (2 * 0.7)
    for (x, y), stack in (((0.05, 0.05), "plate"), ((0.16, 0.25), "act"), ((0.35, 0.08), "sens"), ((0.24, 0.14), "act+sens"),
                          ((0.40, 0.32), "strip")):
        col, row = int(round(w / 2 + (x - 0.3) / (2 * half_h) * h)), int(round(h / 2 - (y - 0.2) / (2 * half_h) * h))
        patch, count = np.unique(img[row - 3:row + 4, col - 3:col + 4].reshape(-1, 3), axis=0, return_counts=True)
        seen = patch[np.argmax(count)]
        assert np.abs(seen - colours[names[stack]]).max() < 0.01, (stack, seen)  # 8-bit rounding: 0.002


def _toml(data):
    """A minimal TOML writer for the scene dicts used here."""
    def val(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return '"' + v.replace('"', '\\"') + '"'
        if isinstance(v, list):
            return "[" + ", ".join(val(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{k} = {val(x)}" for k, x in v.items()) + " }"
        return repr(v)

    lines = [f"title = {val(data['title'])}"]
    for key in ("plate", "laminate", "mesh", "boundary", "analysis"):
        lines += [f"[{key}]"] + [f"{k} = {val(v)}" for k, v in data[key].items()]
    for name, mat in data["materials"].items():
        lines += [f"[materials.{name}]"] + [f"{k} = {val(v)}" for k, v in mat.items()]
    for p in data.get("patches", []):
        lines += ["[[patches]]"] + [f"{k} = {val(v)}" for k, v in p.items()]
    for ld in data.get("loads", {}).get("point", []):
        lines += ["[[loads.point]]"] + [f"{k} = {val(v)}" for k, v in ld.items()]
    for op in data.get("outputs", {}).get("points", []):
        lines += ["[[outputs.points]]"] + [f"{k} = {val(v)}" for k, v in op.items()]
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------- errors
def bad(patches=None, **mesh):
    data = three_patch_data(**mesh)
    if patches is not None:
        data["patches"] = patches
    return data


BAD = [
    (bad([{"name": "a", "x": [0.1, 0.2], "y": [0.0, 0.1], "top": dict(PZT)},
          {"name": "b", "x": [0.2004, 0.3], "y": [0.0, 0.1], "top": dict(PZT)}]),
     r"^patches\[1\]\.x: x = 0\.2004 is 0\.0004 m from patches\[0\]\.x \(x = 0\.2\), a sliver below mesh\.sliver_fraction = 0\.1"),
    (bad([{"name": "s", "x": [0.1, 0.5], "y": [0.2, 0.201], "top": dict(PZT)}]),
     r"^patches\[0\]\.y: y = 0\.201 is 0\.001 m from patches\[0\]\.y \(y = 0\.2\), a sliver"),
    (bad([{"name": "a", "x": [0.1, 0.4699], "y": [0.0, 0.1], "top": dict(PZT)}]),
     r"^loads\.point\[0\]\.at: x = 0\.47 is 0\.0001 m from patches\[0\]\.x \(x = 0\.4699\), .*or set mesh\.snap_points = false$"),
    (bad([{"name": "a", "x": [0.0003, 0.2], "y": [0.0, 0.1], "top": dict(PZT)}]), r"^patches\[0\]\.x: x = 0\.0003 is 0\.0003 m from plate "),
    (bad([{"name": "plate", "x": [0.1, 0.2], "y": [0.0, 0.1], "top": dict(PZT)}]), r"^patches\[0\]\.name: 'plate' is the plate's physical group"),
]


@pytest.mark.parametrize("data,message", BAD)
def test_mesher_errors_name_the_keys_and_the_gap(data, message):
    with pytest.raises(SceneError, match=message) as info:
        mesh_for_scene(parse_scene(data))
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("mesh,message", [
    ({"mesher": "gmsh", "size": 0.1, "nx": 6}, r"^mesh\.size: give either size or nx and ny, not both$"),
    ({"mesher": "gmsh"}, r"^mesh\.size: missing"),
    ({"mesher": "gmsh", "nx": 6}, r"^mesh\.ny: missing"),
    ({"mesher": "gmsh", "size": -0.1}, r"^mesh\.size: must be > 0"),
    ({"mesher": "gmsh", "size": 0.1, "grading": [1.0, 0.0]}, r"^mesh\.grading: each ratio must lie in \[0\.01, 100\]"),
    ({"mesher": "gmsh", "size": 0.1, "snap_points": "no"}, r"^mesh\.snap_points: must be true or false"),
    ({"mesher": "gmsh", "size": 0.1, "sliver_fraction": 1.5}, r"^mesh\.sliver_fraction: must lie in \(0, 1\)"),
    ({"nx": 6, "ny": 4, "size": 0.1}, r'^mesh\.size: only used with mesher = "gmsh"'),
    ({"nx": 6}, r"^mesh\.ny: missing"),
    ({"mesher": "delaunay", "nx": 6, "ny": 4}, r"^mesh\.mesher: must be one of 'structured', 'gmsh'"),
])
def test_mesh_keys_are_validated(mesh, message):
    data = case3a_data()
    data["mesh"] = mesh
    with pytest.raises(SceneError, match=message):
        parse_scene(data)


def test_unsnapped_points_are_interpolated_and_the_sliver_goes_away():
    data = bad([{"name": "a", "x": [0.1, 0.4699], "y": [0.0, 0.1], "top": dict(PZT, role="actuator", voltage=100.0)}], snap_points=False)
    scene = parse_scene(data)
    mesh = mesh_for_scene(scene)
    assert not mesh.points
    assert np.min(np.abs(mesh.nodes - np.array([0.47, 0.23])).sum(1)) > 1e-3  # not a node
    model = build_model(scene, mesh=mesh)
    f = model.f_ext.reshape(-1, 3, 3)
    assert np.allclose(f[:, 0].sum(0), [0.0, 0.0, -1.0], rtol=0, atol=1e-14)  # consistent nodal forces


# --------------------------------------------------------------------------- the direct back end on gmsh meshes
def f_cubic(x, y):
    """x^3 + x^2 y + y^3 + x y + x^3 y and its derivatives (f, f_x, f_y, f_xx, f_yy, f_xy): in the Adini span."""
    return (x**3 + x**2 * y + y**3 + x * y + x**3 * y, 3 * x**2 + 2 * x * y + y + 3 * x**2 * y, x**2 + 3 * y**2 + x + x**3,
            6 * x + 2 * y + 6 * x * y, 6 * y, 2 * x + 1 + 3 * x**2)


def f_outside(x, y):
    """x^2 y^2: not in the span (control: the patch test must be able to fail)."""
    return (x**2 * y**2, 2 * x * y**2, 2 * x**2 * y, 2 * y**2, 2 * x**2, 4 * x * y)


@pytest.mark.parametrize("func,reproduced", [(f_cubic, True), (f_outside, False)])
def test_patch_test_cubic_on_graded_gmsh_mesh(three, func, reproduced):
    scene, mesh = three
    assert np.ptp(mesh.l) > 0.01 and np.ptp(mesh.w) > 0.01  # graded in both directions
    model = build_model(scene, mesh=mesh)
    x, y = mesh.nodes[:, 0], mesh.nodes[:, 1]
    F = func(x, y)
    q = model.q0.reshape(-1, 3, 3).copy()  # node, kind (r, r_x, r_y), component
    q[:, 0, 2], q[:, 1, 2], q[:, 2, 2] = F[0], F[1], F[2]
    qe = q.reshape(-1)[model.element_dofs()].reshape(-1, 12, 3)
    xi, eta, _ = shape.gauss_rule_square(scene.analysis.quadrature)
    X = mesh.origin[:, None, 0] + xi[None] * mesh.l[:, None]
    Y = mesh.origin[:, None, 1] + eta[None] * mesh.w[:, None]
    exact = func(X, Y)
    r = model.N @ qe  # (E, G, 3)
    errs = [np.abs(r[..., 2] - exact[0]).max()]
    for k in range(5):  # x, y, xx, yy, xy
        errs.append(np.abs((model.dN[:, :, k] @ qe)[..., 2] - exact[k + 1]).max())
    assert np.abs(r[..., 0] - X).max() < 1e-14 and np.abs(r[..., 1] - Y).max() < 1e-14
    if reproduced:  # round-off grows like 1 / h^2 in the second derivatives
        assert max(errs[:3]) < 1e-13 and max(errs[3:]) < 2e-11
    else:
        assert errs[0] > 1e-8 and max(errs[1:3]) > 1e-6 and max(errs[3:]) > 1e-4


def test_rigid_motion_gives_zero_internal_force_on_graded_gmsh_mesh(three):
    scene, mesh = three
    model = build_model(scene, mesh=mesh)
    model.n_act[:] = 0.0
    model.m_act[:] = 0.0
    model.w_act[:] = 0.0
    system = System(model, reduced=False)
    axis = np.array([0.3, -1.0, 0.5]) / np.linalg.norm([0.3, -1.0, 0.5])
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    Q = np.eye(3) + np.sin(1.1) * K + (1 - np.cos(1.1)) * K @ K
    q = model.q0.reshape(-1, 3, 3).copy()
    q[:, 0] = q[:, 0] @ Q.T + np.array([0.4, -0.2, 1.1])
    q[:, 1:] = q[:, 1:] @ Q.T
    u = np.concatenate([q.ravel(), np.zeros(model.num_phi)])
    R, Kt = system.residual(u, 0.0)
    scale = np.abs(Kt).max()
    assert np.abs(R).max() < 1e-12 * scale
    # and a non-rigid motion is not force-free (the check can fail)
    q[:, 0, 2] += 1e-3 * mesh.nodes[:, 0] ** 2
    R2, _ = system.residual(np.concatenate([q.ravel(), np.zeros(model.num_phi)]), 0.0, tangent=False)
    assert np.abs(R2).max() > 1e-6 * scale


def test_convergence_of_the_moved_patch_corner_deflection():
    """Case 3a, patch at [0.13, 0.27] x [0.11, 0.29], nested gmsh meshes (20, 80, 320 elements)."""
    rows = corner_deflections(size=0.2, levels=3)
    w = np.array([r[4] for r in rows])
    d = np.abs(np.diff(w))
    assert [r[1] for r in rows] == [20, 80, 320]
    assert d[1] < 0.6 * d[0]  # differences shrink (observed ratio ~2.6, order ~1.4)
    assert np.all(w < 0) and abs(d[1] / w[-1]) < 0.03


def test_case3a_paper_layout_gmsh_equals_structured():
    data = case3a_data()
    structured = parse_scene(data)
    data["mesh"] = {"mesher": "gmsh", "nx": 6, "ny": 4}
    gm = parse_scene(data)
    mesh = mesh_for_scene(gm)
    ref = scene_mesh(structured)
    assert np.array_equal(mesh.elements, ref.elements) and np.abs(mesh.nodes - ref.nodes).max() < 1e-15
    a, ok_a = run_direct(structured, progress=False)
    b, ok_b = run_direct(gm, progress=False)
    assert ok_a and ok_b and len(a["steps"]) == len(b["steps"]) == 4
    for sa, sb in zip(a["steps"], b["steps"], strict=True):
        for pa, pb in zip(sa["points"], sb["points"], strict=True):
            ua, ub = np.array(pa["displacement"]), np.array(pb["displacement"])
            assert np.abs(ua - ub).max() <= 1e-10 * np.abs(ua).max()
    for layer, sv in a["sensor_voltages"].items():
        va, vb = np.array(sv["voltages"]), np.array(b["sensor_voltages"][layer]["voltages"])
        assert np.abs(va - vb).max() <= 1e-10 * np.abs(va).max()


def test_both_back_ends_agree_on_a_graded_gmsh_mesh():
    fenicsx = pytest.importorskip("formulation.fenicsx", reason="FEniCSx back end not importable")
    if not hasattr(fenicsx, "run_fenicsx"):
        pytest.skip("formulation.fenicsx.run_fenicsx not there")
    scene = moved_patch_scene(0.1, grading=[0.7, 1.3])
    a, ok_a = run_direct(scene, progress=False)
    b, ok_b = fenicsx.run_fenicsx(scene, progress=False)
    assert ok_a and ok_b
    for pa, pb in zip(a["steps"][-1]["points"], b["steps"][-1]["points"], strict=True):
        ua, ub = np.array(pa["displacement"]), np.array(pb["displacement"])
        assert np.abs(ua - ub).max() <= 1e-8 * np.abs(ua).max()


def test_moved_patch_scene_is_off_grid_and_corner_is_a_node():
    scene = moved_patch_scene(0.1)
    mesh = mesh_for_scene(scene)
    assert mesh.points["outputs.points[1]"] == int(np.flatnonzero((mesh.nodes == CORNER).all(1))[0])
    with pytest.raises(SceneError):
        scene_mesh(parse_scene(copy.deepcopy(dict(scene.raw, mesh={"nx": 6, "ny": 4}))))
