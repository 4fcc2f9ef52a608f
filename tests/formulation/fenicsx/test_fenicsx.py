"""The FEniCSx back end against the direct (NumPy) one: element, quadrature, residual and tangent,
static solves of the paper scenes (coarse), outputs, failures.  The direct back end is the
independent reference: the two share the scene and the physics definitions (formulation.physics),
not the mesh, numbering, supports, loads, electrodes, kinematics or assembly.  States are carried
from one numbering to the other by the vertex coordinates (verification.crosscheck).

Compiled forms: one residual + one tangent per curvature form and form contents (sensor slots,
actuators, B; all scene data are DG0/Constant coefficients), plus small ones (energy, displacement
output, quadrature and patch-test probes).
"""

import json
import math

import numpy as np
import pytest

pytest.importorskip("dolfinx")

import scipy.sparse as sp  # noqa: E402
import ufl  # noqa: E402
from dolfinx import fem  # noqa: E402
from mpi4py import MPI  # noqa: E402

from formulation.cli import main as cli_main  # noqa: E402
from formulation.fenicsx import fem_compat as fc  # noqa: E402
from formulation.fenicsx import ufl_plate as up  # noqa: E402
from formulation.fenicsx.mesh import check_cells  # noqa: E402
from formulation.fenicsx.output import field_grid, frame_fields, gather_plate, gather_state, local_state  # noqa: E402
from formulation.fenicsx.problem import PlateProblem  # noqa: E402
from formulation.fenicsx.run import parse_petsc_options, run_fenicsx  # noqa: E402
from formulation.physics import shape  # noqa: E402
from formulation.physics.scene import SceneError, load_scene, parse_scene  # noqa: E402
from tests.scene_data import piezo_plate  # noqa: E402
from verification.crosscheck import direct_index  # noqa: E402
from verification.direct.model import System, build_model  # noqa: E402
from verification.direct.post import field_grid as direct_field_grid  # noqa: E402
from verification.direct.post import state_fields  # noqa: E402
from verification.direct.run import run_direct  # noqa: E402

SCENES = "verification/paper/scenes"
FORMS = ("exact", "simplified", "linear")
#: coarse versions of the static paper scenes (mesh as coarse as the patches allow, few load steps)
COARSE = {
    "case1": {"mesh": {"nx": 4, "ny": 1}, "analysis": {"load_steps": 3}},
    "case2": {"mesh": {"nx": 3, "ny": 2}, "analysis": {"load_steps": 4}},
    "case3a": {"analysis": {"load_steps": 2}},  # 6 x 4: the patch needs it
    "case3b": {"mesh": {"nx": 6, "ny": 1}, "analysis": {"load_steps": 4}},
    "case3c": {"mesh": {"nx": 6, "ny": 1}, "analysis": {"load_steps": 2}},
}
DISP_RTOL, DISP_ATOL, VOLT_RTOL = 1e-8, 1e-12, 1e-8


def coarse(case, form=None):
    over = {k: dict(v) for k, v in COARSE[case].items()}
    if form:
        over.setdefault("analysis", {})["curvature"] = form
    return load_scene(f"{SCENES}/{case}.toml", over)


def assert_same_solution(rd, rf):
    """Same load steps and Newton iterations; displacements and voltages within the tolerances."""
    assert [s["load_factor"] for s in rf["steps"]] == pytest.approx([s["load_factor"] for s in rd["steps"]], abs=1e-15)
    assert rf["solver"]["newton_iterations"] == rd["solver"]["newton_iterations"]
    for sd, sf in zip(rd["steps"], rf["steps"], strict=True):
        for pd, pf in zip(sd["points"], sf["points"], strict=True):
            a, b = np.array(pd["displacement"]), np.array(pf["displacement"])
            assert np.linalg.norm(b - a) <= max(DISP_RTOL * np.linalg.norm(a), DISP_ATOL), (pd["name"], a, b)
    assert rf["sensor_voltages"].keys() == rd["sensor_voltages"].keys()
    for layer, sd in rd["sensor_voltages"].items():
        a, b = np.array(sd["voltages"]), np.array(rf["sensor_voltages"][layer]["voltages"])
        assert rf["sensor_voltages"][layer]["elements"] == sd["elements"]
        assert np.abs(b - a).max() <= VOLT_RTOL * np.abs(a).max(), layer


def to_scipy(mat):
    ai, aj, av = mat.getValuesCSR()
    return sp.csr_matrix((av, aj, ai), shape=mat.getSize())


def vec(problem, values):
    v = problem.new_residual_vector()
    v.setArray(np.asarray(values, dtype=float))
    return v


# --------------------------------------------------------------------------- element and quadrature
def test_custom_element_is_the_paper_adini_basis():
    """Tabulated basis (values and first derivatives) = formulation.physics.shape's S_i in basix order."""
    import basix

    e = fc.basix_element(up.adini_element())
    pts = np.random.default_rng(0).random((20, 2))
    tab = np.asarray(e.tabulate(1, pts))[:, :, :, 0]  # (derivative, point, dof)
    order = [3 * node + kind for node in up.BASIX_TO_PAPER for kind in range(3)]
    for d, name in enumerate(("", "x", "y")):
        ref = shape.reference_basis(pts[:, 0], pts[:, 1], name)[:, order]
        assert np.abs(tab[d] - ref).max() < 1e-13, name
    assert e.dim == 12 and e.discontinuous and e.cell_type == basix.CellType.quadrilateral


@pytest.mark.parametrize("n", [3, 5])
def test_quadrature_degree_2n_minus_1_is_the_n_point_gauss_rule(n):
    """int x^2n y^2n over the unit square with UFL's degree 2n-1: exactly the n x n Gauss-Legendre value
    (fewer points give a different value, more points the exact 1/(2n+1)^2)."""
    dm = fc.create_rectangle(MPI.COMM_WORLD, 1.0, 1.0, 1, 1)
    x = ufl.SpatialCoordinate(dm)
    form, _ = fc.compile_form(x[0] ** (2 * n) * x[1] ** (2 * n) * up.gauss_measure(dm, n))
    val = MPI.COMM_WORLD.allreduce(fem.assemble_scalar(form), op=MPI.SUM)
    g, w = shape.gauss_legendre_01(n)
    gl = (w @ g ** (2 * n)) ** 2
    assert val == pytest.approx(gl, rel=1e-14)
    assert abs(gl - 1.0 / (2 * n + 1) ** 2) > 1e-6 * gl


def cubic(x, y):
    """Three functions of the Adini span P3 + {x^3 y, x y^3} and their derivatives (value, x, y, xx, xy, yy)."""
    f = [x**3 + 2 * x**2 * y - x * y**2 + y**3 + 3 * x * y - x + 0.5,
         x**3 * y - 2 * x * y + y**2,
         x * y**3 - 2 * x**2 + y]
    fx = [3 * x**2 + 4 * x * y - y**2 + 3 * y - 1, 3 * x**2 * y - 2 * y, y**3 - 4 * x]
    fy = [2 * x**2 - 2 * x * y + 3 * y**2 + 3 * x, x**3 - 2 * x + 2 * y, 3 * x * y**2 + 1]
    fxx = [6 * x + 4 * y, 6 * x * y, -4 + 0 * x]
    fxy = [4 * x - 2 * y + 3, 3 * x**2 - 2, 3 * y**2]
    fyy = [-2 * x + 6 * y, 2 + 0 * x, 6 * x * y]
    return [np.stack(v, -1) for v in (f, fx, fy, fxx, fxy, fyy)]


def test_patch_test_cubic_on_graded_mesh():
    """Vertex unknowns set from (f, f_x, f_y) on a strongly graded gmsh mesh (cells of every orientation
    dolfinx gives): the UFL field r and its first and second derivatives reproduce the cubic exactly at
    interior points of every cell (the DOF map's slope scaling e1 . grad, e2 . grad per cell)."""
    pytest.importorskip("gmsh")
    data = piezo_plate()
    data["mesh"] = {"mesher": "gmsh", "size": 0.06, "grading": [0.3, 2.5]}
    problem = PlateProblem(parse_scene(data))
    nv = problem.layout.n_vertices
    xy = problem.V9.tabulate_dof_coordinates()[:nv, :2]
    f, fx, fy = cubic(xy[:, 0], xy[:, 1])[:3]
    u = np.zeros(problem.n_local)
    u[: 9 * nv] = np.concatenate([f, fx, fy], axis=1).ravel()  # 9 vertex + 3 kind + component
    problem.set_state(vec(problem, u), 0.0)

    r, _ = up.position(problem.u)
    probe = ufl.as_vector([r[i].dx(*d) if d else r[i] for d in ((), (0,), (1,), (0, 0), (0, 1), (1, 1)) for i in range(3)])
    pts = np.array([[0.21, 0.33], [0.5, 0.5], [0.87, 0.12], [0.06, 0.94]])
    expr = fc.expression_at(probe, pts)
    C = problem.mesh.num_owned
    vals = fc.eval_expression(expr, problem.dmesh, np.arange(C, dtype=np.int32)).reshape(C, len(pts), 6, 3)
    X = problem.mesh.corners
    phys = X[:, None, 0] + pts[None, :, 0, None] * (X[:, 1] - X[:, 0])[:, None] + pts[None, :, 1, None] * (X[:, 2] - X[:, 0])[:, None]
    exact = np.stack(cubic(phys[..., 0], phys[..., 1]), axis=2)  # (cells, points, 6, 3)
    sizes = np.abs(X[:, 1] - X[:, 0]).max(axis=1)
    assert sizes.max() > 3 * sizes.min()  # graded
    assert np.abs(vals - exact).max() <= 1e-10 * np.abs(exact).max()  # measured 1.1e-11 (second derivatives on 4 mm cells)


# --------------------------------------------------------------------------- residual and tangent
@pytest.mark.parametrize("form", FORMS)
def test_residual_tangent_energy_match_direct_at_random_state(form):
    """Random deformed state, sensor voltages and actuators on (lam = 0.7), B != 0, a patch electrode:
    R, K and Pi of the two back ends agree to 1e-10 relative on the free unknowns (the FEniCSx supports
    are identity rows with zero residual)."""
    scene = parse_scene(piezo_plate(mesh={"nx": 6, "ny": 4}, analysis={"curvature": form}))
    model = build_model(scene)
    assert any(not el.per_element for el in model.electrodes) and np.abs(model.B).max() > 0
    system = System(model, reduced=False)
    problem = PlateProblem(scene)
    index, free = direct_index(problem, model)
    rng = np.random.default_rng(7)
    u = system.initial() + np.concatenate([0.01 * rng.standard_normal(system.nf), 50.0 * rng.standard_normal(model.num_phi)])
    u[model.fixed] = model.q0[model.fixed]  # supports at their reference values
    lam = 0.7
    Rd, Kd = system.residual(u, lam)
    uv = vec(problem, u[index])
    Rf = problem.residual(uv, lam, problem.new_residual_vector()).getArray()
    Kf = to_scipy(problem.tangent(uv, lam))
    k = index[free]
    assert np.abs(Rf[free] - Rd[k]).max() <= 1e-10 * np.abs(Rd).max()
    assert abs(Kf[free][:, free] - Kd[k][:, k]).max() <= 1e-10 * abs(Kd).max()
    assert np.all(Rf[~free] == 0.0) and np.all(Kf[~free][:, ~free].toarray() == np.eye(int((~free).sum())))
    assert problem.energy(uv, lam) == pytest.approx(system.energy(u, lam), rel=1e-10)


def test_sorted_whole_row_insertion_only_where_rows_are_whole():
    """The tangent's MAT_SORTED_FULL insertion (each cell's element matrix fills whole rows): on for the
    cell-wise plate space, where it assembles bitwise the matrix of the usual insertion; off for a
    continuous space, whose rows gather several cells (the option would keep only the last cell's)."""
    from formulation.fenicsx.problem import whole_sorted_rows

    problem = PlateProblem(parse_scene(piezo_plate(mesh={"nx": 6, "ny": 4})))
    assert problem.sorted_rows
    rng = np.random.default_rng(3)
    u = problem.initial()
    u.array[:] += 1e-3 * rng.standard_normal(u.array.size)
    problem.tangent(u, 1.0)
    ref = fem.petsc.create_matrix(problem.K_form)
    fem.petsc.assemble_matrix(ref, problem.K_form)
    ref.assemble()
    assert np.array_equal(to_scipy(problem._A).toarray(), to_scipy(ref).toarray())
    P1 = fc.function_space(problem.dmesh, fc.standard_element("Lagrange", 1))
    mass = fc.compile_form(ufl.TrialFunction(P1) * ufl.TestFunction(P1) * ufl.dx)[0]
    assert not whole_sorted_rows(MPI.COMM_WORLD, P1, mass)


# --------------------------------------------------------------------------- static solves
@pytest.mark.parametrize("form", FORMS)
@pytest.mark.parametrize("case", sorted(COARSE))
def test_static_scene_matches_direct(case, form):
    scene = coarse(case, form)
    rd, okd = run_direct(scene, progress=False)
    rf, okf = run_fenicsx(scene, progress=False)
    assert okd and okf
    assert rf["backend"] == "fenicsx" and rf["curvature"] == form
    assert_same_solution(rd, rf)
    assert {"jit", "total", "assembly", "linear_solve"} <= rf["timing"].keys()


def test_patch_electrode_and_off_node_load_match_direct():
    """A patch electrode (one voltage over several elements) next to per-element electrodes; a point load
    and an output point inside an element (the load distributed by the shape functions)."""
    inside = [0.27, 0.13]
    scene = parse_scene(piezo_plate(mesh={"nx": 6, "ny": 4},
                                    loads={"point": [{"at": inside, "force": [0.0, 1.0, -5.0]}]},
                                    outputs={"points": [{"name": "corner", "at": [0.3, 0.2]}, {"name": "in", "at": inside}]}))
    assert not np.any(np.all(np.isclose(build_model(scene).mesh.nodes, inside), axis=1))  # off the nodes
    rd, _ = run_direct(scene, progress=False)
    rf, ok = run_fenicsx(scene, progress=False)
    assert ok
    assert rd["sensor_voltages"]["p2/bottom/0"]["electrode"] == "patch"
    assert_same_solution(rd, rf)


def test_graded_gmsh_mesh_matches_direct():
    """A graded gmsh mesh (cells of different sizes side by side): the slope scaling per cell matters."""
    pytest.importorskip("gmsh")
    data = piezo_plate()
    data["mesh"] = {"mesher": "gmsh", "size": 0.06, "grading": [0.4, 2.0]}
    scene = parse_scene(data)
    mesh = build_model(scene).mesh
    assert mesh.l.max() > 1.5 * mesh.l.min() and mesh.w.max() > 1.5 * mesh.w.min()
    rd, _ = run_direct(scene, progress=False)
    rf, ok = run_fenicsx(scene, progress=False)
    assert ok
    assert_same_solution(rd, rf)


def test_one_compiled_form_per_form_contents(tmp_path):
    """Scenes with the same form contents (other meshes, laminates, sensors, loads) add no compiled module
    to a fresh JIT cache; a purely mechanical scene compiles its own forms, without sensor slots."""
    jit = {"cache_dir": str(tmp_path)}

    def modules():
        return sorted(p.name for p in tmp_path.glob("*.so"))

    first = PlateProblem(coarse("case2", "linear"), jit_options=jit)
    assert first.contents == up.FormContents("linear", 1, True, False)  # a sensor, actuators, B = 0
    known = modules()
    assert len(known) >= 2  # residual and tangent (and their elements)
    for case in ("case3a", "case3c"):
        assert PlateProblem(coarse(case, "linear"), jit_options=jit).contents == first.contents
        assert modules() == known
    mechanical = PlateProblem(coarse("case1", "linear"), jit_options=jit)
    assert mechanical.contents == up.FormContents("linear", 0, False, False) and mechanical.num_phi == 0
    assert len(modules()) > len(known)


@pytest.mark.parametrize("case", ["case1", "case3b", "case3c"])
def test_left_out_terms_change_no_number(case):
    """The forms of what a scene contains (no sensor slots, no actuator or B terms where the scene has
    none) give the residual, tangent and energy of the forms with every term, at a random state."""
    scene = coarse(case, "exact")
    lean = PlateProblem(scene)
    full = PlateProblem(scene, contents=up.FormContents.full("exact", lean.slots))
    assert lean.contents != full.contents
    rng = np.random.default_rng(3)
    u = lean.initial()
    u.setArray(u.getArray() + 1e-2 * rng.standard_normal(u.getLocalSize()))
    R = [p.residual(u, 0.6, p.new_residual_vector()).getArray() for p in (lean, full)]
    K = [to_scipy(p.tangent(u, 0.6)) for p in (lean, full)]
    assert np.abs(R[0] - R[1]).max() <= 1e-13 * np.abs(R[1]).max()  # measured: bitwise equal
    assert abs(K[0] - K[1]).max() <= 1e-13 * abs(K[1]).max()
    assert lean.energy(u, 0.6) == pytest.approx(full.energy(u, 0.6), rel=1e-13)


def test_failing_solve_stops_like_direct_and_keeps_last_step(tmp_path):
    """Too few Newton iterations allowed: both back ends record the same converged step, then fail with
    the same message; result.json is written without NaNs."""
    scene = load_scene(f"{SCENES}/case3b.toml", {"mesh": {"nx": 6, "ny": 1},
                                                 "analysis": {"load_steps": 4, "max_iterations": 6, "max_cutbacks": 1}})
    rd, okd = run_direct(scene, progress=False)
    rf, okf = run_fenicsx(scene, out=tmp_path, progress=False)
    assert not okd and not okf
    assert len(rf["steps"]) == len(rd["steps"]) == 1
    assert rf["solver"]["message"] == rd["solver"]["message"]
    assert "last converged load factor 0.125000" in rf["solver"]["message"]
    assert_same_solution(rd, rf)
    saved = json.loads((tmp_path / "result.json").read_text())
    assert saved["solver"]["converged"] is False and all(math.isfinite(v) for v in saved["steps"][-1]["points"][0]["displacement"])
    assert (tmp_path / "plate.vtu").exists() and (tmp_path / "plate.bp").exists() == fc.has_vtx()


def test_petsc_options_reach_snes():
    """snes_max_it = 1 overrides the scene's limit: the solve fails; GMRES + LU still gives the answer."""
    scene = coarse("case3a")
    _, ok = run_fenicsx(scene, progress=False, petsc_options={"snes_max_it": 1})
    assert not ok
    rd, _ = run_direct(scene, progress=False)
    rf, ok = run_fenicsx(scene, progress=False, petsc_options=parse_petsc_options("-ksp_type gmres -pc_type lu"))
    assert ok
    assert_same_solution(rd, rf)


def test_parse_petsc_options():
    assert parse_petsc_options("-ksp_type gmres -ksp_rtol 1e-12 -snes_monitor -x -1.5") == {
        "ksp_type": "gmres", "ksp_rtol": "1e-12", "snes_monitor": "", "x": "-1.5"}
    with pytest.raises(SceneError, match="--petsc-options: expected an option name"):
        parse_petsc_options("ksp_type gmres")


# --------------------------------------------------------------------------- outputs
def test_field_files_of_both_back_ends_are_the_same_grid_and_numbers():
    """A random state sampled for the field files: the FEniCSx back end's gathered grid, displacement, sensor
    voltage, membrane strain and curvature (its UFL kinematics) = the direct back end's, to round-off."""
    scene = coarse("case3a")
    model = build_model(scene)
    system = System(model, reduced=False)
    problem = PlateProblem(scene)
    index, _ = direct_index(problem, model)
    rng = np.random.default_rng(3)
    u = system.initial() + np.concatenate([0.01 * rng.standard_normal(system.nf), rng.standard_normal(model.num_phi)])
    plate = gather_plate(problem)
    sp_f, grid_f = field_grid(plate)
    got = frame_fields(sp_f, *gather_state(problem, plate, local_state(problem, vec(problem, u[index]))))
    sp_d, grid_d = direct_field_grid(model)
    want = state_fields(model, sp_d, *system.split(u))
    assert np.abs(grid_f.points - grid_d.points).max() < 1e-15 and np.array_equal(grid_f.cells, grid_d.cells)
    assert all(np.array_equal(grid_f.constant[k], grid_d.constant[k]) for k in ("element", "laminated", "has_sensor", "cover"))
    assert np.abs(got["displacement"] - want["displacement"]).max() < 1e-14
    assert np.array_equal(got["sensor_voltage"], want["sensor_voltage"]) and grid_d.constant["has_sensor"].sum() == 2 * sp_d.subdivisions**2
    for name in ("membrane_strain", "curvature"):  # UFL at the sub-cell centres = the direct kinematics
        assert np.abs(got[name] - want[name]).max() < 1e-12 * np.abs(want[name]).max(), name  # measured 7e-14


def test_cli_fenicsx_backend(tmp_path, capsys):
    code = cli_main(["run", f"{SCENES}/case3a.toml", "--backend", "fenicsx", "--out", str(tmp_path), "--quiet",
                     "--petsc-options", "-ksp_type preonly"])
    assert code == 0
    res = json.loads((tmp_path / "result.json").read_text())
    rd, _ = run_direct(load_scene(f"{SCENES}/case3a.toml"), progress=False)
    assert res["backend"] == "fenicsx" and res["mpi"]["ranks"] == 1
    assert_same_solution(rd, res)
    assert "[fenicsx, exact curvature]" in capsys.readouterr().out


# --------------------------------------------------------------------------- bad meshes
@pytest.mark.parametrize("shift", [(0.0, 0.01), (0.01, 0.0)], ids=["sheared", "trapezoid"])
def test_cells_that_are_not_axis_aligned_rectangles_are_refused(shift):
    """The Adini slope map needs axis-aligned rectangles: one moved vertex is refused by name."""
    corners = np.array([[[0.0, 0.0], [0.1, 0.0], [0.0, 0.1], [0.1, 0.1]]] * 3)
    check_cells(MPI.COMM_WORLD, corners, 1.0)  # rectangles pass
    corners[1, 3] += shift
    with pytest.raises(SceneError, match=r"mesh: 1 cell\(s\) are not axis-aligned rectangles"):
        check_cells(MPI.COMM_WORLD, corners, 1.0)


def test_cell_orientation_does_not_matter():
    """dolfinx's rectangle mesh has reference xi along +y, the direct mesh along +x: the same answer
    (the DOF map reads each cell's orientation; a mirrored reading would move the tip by O(1))."""
    problem = PlateProblem(coarse("case1"))
    e1 = problem.mesh.corners[:, 1] - problem.mesh.corners[:, 0]
    assert np.all(np.abs(e1[:, 0]) == 0.0)  # xi along y in every cell
    rd, _ = run_direct(coarse("case1"), progress=False)
    rf, _ = run_fenicsx(coarse("case1"), progress=False)
    assert_same_solution(rd, rf)
