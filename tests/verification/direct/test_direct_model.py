"""Direct ANCF model: rigid motions, FD checks of force and tangent, laminate constants, sensors."""

import numpy as np
import pytest

from formulation.physics.laminate import laminate_abd, place_layers, sensor_voltage_closed_form
from formulation.physics.scene import parse_scene
from tests.scene_data import piezo_plate
from verification.direct.kinematics import kappa, kappa_hessian
from verification.direct.model import System, build_model

FORMS = ("exact", "simplified", "linear")


def rotation(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


@pytest.fixture(scope="module")
def scene():
    return parse_scene(piezo_plate())


@pytest.mark.parametrize("form", FORMS)
def test_rigid_motion_gives_zero_energy_and_force(scene, form):
    """A large rotation plus translation of the flat plate: no strain, no internal force (piezo off)."""
    model = build_model(scene, form=form)
    model.n_act[:] = 0.0
    model.m_act[:] = 0.0
    model.w_act[:] = 0.0
    system = System(model, reduced=False)
    Q = rotation([0.3, -1.0, 0.5], 1.3)
    q = model.q0.reshape(-1, 3, 3).copy()  # node, kind, comp
    q[:, 0] = q[:, 0] @ Q.T + np.array([0.4, -0.2, 1.1])
    q[:, 1:] = q[:, 1:] @ Q.T
    u = np.concatenate([q.ravel(), np.zeros(model.num_phi)])
    R, K = system.residual(u, 0.0)  # lam = 0: no external load
    scale = np.abs(K).max()
    assert abs(system.energy(u, 0.0)) < 1e-12 * scale
    assert np.abs(R).max() < 1e-9 * scale * 1e-3


@pytest.mark.parametrize("form", FORMS)
def test_force_and_tangent_are_derivatives(scene, form):
    """R = dPi/du and K = dR/du by central differences at a random deformed state, piezo on."""
    model = build_model(scene, form=form)
    system = System(model, reduced=False)
    rng = np.random.default_rng(7)
    u = system.initial()
    u[: system.nf] += 2e-3 * rng.standard_normal(system.nf)
    u[system.nf:] = 50.0 * rng.standard_normal(model.num_phi)
    lam = 0.8
    R, K = system.residual(u, lam)
    d = rng.standard_normal(system.size)
    d[system.nf:] *= 1e3  # voltages move on their own scale
    errs = []
    for h in (1e-6, 5e-7):
        dE = (system.energy(u + h * d, lam) - system.energy(u - h * d, lam)) / (2 * h)
        dR = (system.residual(u + h * d, lam, False)[0] - system.residual(u - h * d, lam, False)[0]) / (2 * h)
        errs.append((abs(dE - R @ d) / abs(dE), np.abs(dR - K @ d).max() / np.abs(dR).max()))
    (e1, k1), (e2, k2) = errs
    assert e2 < 1e-6 and k2 < 1e-6
    # the error falls like h^2 (or is at round-off): a real derivative, not a coincidence
    assert e2 < 0.5 * e1 or e2 < 1e-9
    assert k2 < 0.5 * k1 or k2 < 1e-9


@pytest.mark.parametrize("form", ("exact", "simplified"))
def test_curvature_hessian_by_finite_differences(form):
    rng = np.random.default_rng(3)
    g = np.concatenate([[1, 0.1, 0.2], [0.05, 0.9, -0.1], rng.standard_normal(9)]) + 0.1 * rng.standard_normal(15)
    w = rng.standard_normal(3)
    H = kappa_hessian(g, form, w)
    h = 1e-6
    fd = np.array([(w @ kappa(g + h * e, form)[1] - w @ kappa(g - h * e, form)[1]) / (2 * h) for e in np.eye(15)])
    assert np.abs(fd - H).max() < 1e-7 * np.abs(H).max()


def test_laminate_constants_by_hand():
    """Two materials, three layers: base 1 mm (E1), top 0.5 mm (E2), bottom 0.25 mm (E2), nu = 0.25."""
    E1, E2, nu = 70e9, 100e9, 0.25
    mat = lambda E: dict(youngs_modulus=E, poisson_ratio=nu, density=1.0, role="passive")  # noqa: E731
    layers = place_layers(dict(name="b", thickness=1e-3, **mat(E1)), [dict(name="t", thickness=0.5e-3, **mat(E2))],
                          [dict(name="s", thickness=0.25e-3, **mat(E2))])
    A, B, D = laminate_abd(layers)
    q = 1.0 / (1 - nu**2)
    # by hand: z in [-0.5, 0.5] mm (E1), [0.5, 1.0] mm (E2), [-0.75, -0.5] mm (E2)
    a = q * (E1 * 1e-3 + E2 * 0.5e-3 + E2 * 0.25e-3)
    b = q * (E2 * (1.0**2 - 0.5**2) / 2 * 1e-6 + E2 * (0.5**2 - 0.75**2) / 2 * 1e-6)
    d = q * (E1 * (0.5**3 + 0.5**3) / 3 * 1e-9 + E2 * (1.0**3 - 0.5**3) / 3 * 1e-9 + E2 * (-0.5**3 + 0.75**3) / 3 * 1e-9)
    assert A[0, 0] == pytest.approx(a, rel=1e-14)
    assert B[0, 0] == pytest.approx(b, rel=1e-14)
    assert D[0, 0] == pytest.approx(d, rel=1e-14)
    assert A[0, 1] == pytest.approx(nu * a, rel=1e-14) and A[2, 2] == pytest.approx((1 - nu) / 2 * a, rel=1e-14)
    # the paper's section constants (eq. 44) are the same integrals for a symmetric stack
    hp, ha = 1e-3, 0.5e-3
    sym = place_layers(dict(name="b", thickness=hp, **mat(E1)), [dict(name="t", thickness=ha, **mat(E2))],
                       [dict(name="s", thickness=ha, **mat(E2))])
    A2, B2, D2 = laminate_abd(sym)
    h1 = ha * (hp / 2 + ha / 2) ** 2 + ha**3 / 12
    assert D2[0, 0] == pytest.approx(q * (E1 * hp**3 / 12 + 2 * E2 * h1), rel=1e-13)
    assert np.abs(B2).max() < 1e-12 * np.abs(A2).max() * hp


@pytest.mark.parametrize("form,tol", [("linear", 1e-9), ("exact", 1e-6)])  # eps_m = (|r_x|^2 - 1)/2 cancels: 1e-10
def test_sensor_voltage_of_uniform_bending(form, tol):
    """Impose w = k0 x^2 / 2 (exact in the Adini span); the open-circuit voltage from dPi/dphi = 0
    equals the closed form V = -s h e31 m.(eps_m - z kappa) / permittivity of the element means."""
    sc = parse_scene(piezo_plate(loads={"point": []}, patches=[piezo_plate()["patches"][0]]))
    model = build_model(sc, form=form)
    system = System(model, reduced=False)
    k0 = 1e-3
    q = model.q0.reshape(-1, 3, 3).copy()
    x = model.mesh.nodes[:, 0]
    q[:, 0, 2] = 0.5 * k0 * x**2
    q[:, 1, 2] = k0 * x
    u = np.concatenate([q.ravel(), np.zeros(model.num_phi)])
    R, K = system.residual(u, 0.0)
    phi = -R[system.nf:] / K.diagonal()[system.nf:]
    layer = model.sections[("p1",)].sensors[0]
    for k, el in enumerate(model.electrodes):
        e = el.elements[0]
        x0, l = model.mesh.origin[e, 0], model.mesh.l[e]
        mean_x2 = ((x0 + l) ** 3 - x0**3) / (3 * l)
        eps = np.array([0.5 * k0**2 * mean_x2, 0.0, 0.0])
        kap = np.array([k0, 0.0, 0.0])
        ref = sensor_voltage_closed_form(layer, eps, kap, model.sign)
        assert phi[k] == pytest.approx(ref, rel=tol)
    # by hand, element x in [0.1, 0.2]: h = 0.5 mm, z = -0.75 mm, e31 = -6.5, perm = 3e-8, s = -1:
    # V = h e31 (eps_xx + 0.75e-3 k0) / perm, eps_xx = k0^2 mean(x^2) / 2, mean(x^2) = 0.07 / 3
    assert phi[0] == pytest.approx(0.5e-3 * -6.5 * (0.5 * k0**2 * 0.07 / 3 + 0.75e-3 * k0) / 3e-8, rel=1e-6)


def test_symmetric_stack_has_zero_B_and_unsymmetric_not(scene):
    model = build_model(scene)
    sym_elems = [e for e, c in enumerate(model.element_cover) if not c]
    assert np.abs(model.B[sym_elems]).max() == 0.0
    assert np.abs(model.B[model.element_cover.index(("p1",))]).max() > 1e3


def test_scene_without_piezo_builds_no_electric_unknowns():
    data = piezo_plate(patches=[])
    model = build_model(parse_scene(data))
    assert model.num_phi == 0 and model.cs.shape[1] == 0 and not model.n_act.any()
    assert all(not c for c in model.element_cover)


def test_electrodes_per_element_and_per_patch(scene):
    model = build_model(scene)
    per_el = [e for e in model.electrodes if e.per_element]
    patch = [e for e in model.electrodes if not e.per_element]
    assert len(per_el) == 1 and len(patch) == 1  # p1 covers one element; p2's electrode spans its element(s)
    assert patch[0].elements == [int(e) for e in np.flatnonzero([c == ("p2",) for c in model.element_cover])]


def test_linear_solver_paths_agree():
    """Banded LU, SuperLU and MUMPS solve the same Newton system (indefinite, with sensors): backward
    error at round-off (1e-12) and the same step to 1e-6 (the system's condition number is ~1e10)."""
    import scipy.sparse.linalg as spla

    from verification.direct.static import LinearSolver, mumps_available

    scene = parse_scene(piezo_plate(mesh={"nx": 6, "ny": 2}))
    system = System(build_model(scene))
    u = system.initial()
    u[: system.nf] += 1e-4 * np.random.default_rng(2).standard_normal(system.nf)
    R, K = system.residual(u, 1.0)
    ref = spla.spsolve(K.tocsc(), -R)
    banded = LinearSolver()
    superlu = LinearSolver(mumps_from=10**9)
    superlu.MAX_BAND = 0  # a wide band: SuperLU below mumps_from
    solvers = [banded, superlu]
    if mumps_available():
        mumps = LinearSolver()
        mumps.MAX_BAND = 0  # a wide band: MUMPS
        solvers.append(mumps)
    for solver in solvers:
        x = solver.solve(K, -R)
        assert np.linalg.norm(K @ x + R) <= 1e-12 * np.linalg.norm(R)
        assert np.abs(x - ref).max() <= 1e-6 * np.abs(ref).max()
        # new values on the same pattern (MUMPS keeps its analysis and refactors): 2K x = -R gives x / 2
        x2 = solver.solve(2.0 * K, -R)
        assert np.abs(x2 - ref / 2).max() <= 1e-6 * np.abs(ref).max()
    assert banded.band <= banded.MAX_BAND  # the banded path was taken
    assert superlu.mumps is None  # the SuperLU path was taken
    if mumps_available():
        assert mumps.mumps is not None  # the MUMPS path was taken
