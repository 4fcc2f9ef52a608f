"""The compiled element kernels (verification.direct.kernels_numba) equal the NumPy reference."""

import numpy as np
import pytest

from formulation.physics.scene import parse_scene
from meshes.structured import grid_mesh
from tests.scene_data import piezo_plate
from verification.direct import kernels_numba
from verification.direct.model import System, build_model, element_energies, element_kernels, strain_energy

pytest.importorskip("numba")

FORMS = ("exact", "simplified", "linear")
TOL = 1e-12


def reference(model, *args, **kw):
    """The NumPy kernel, whatever ANCF_KERNEL says outside the test."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("ANCF_KERNEL", "numpy")
        return element_kernels(model, *args, **kw)


def random_state(model, seed, amplitude=0.05):
    """Element coordinates and voltages of a random, strongly deformed state."""
    system = System(model, reduced=False)
    rng = np.random.default_rng(seed)
    u = system.initial()
    u[: system.nf] += amplitude * rng.standard_normal(system.nf)
    u[system.nf:] = 80.0 * rng.standard_normal(model.num_phi)
    return system.element_state(u)


def assert_same(ref, new):
    for name, r, n in zip(("energy", "force", "tangent"), ref, new, strict=True):
        if r is None:
            assert n is None
            continue
        assert n.shape == r.shape, name
        err = np.abs(n - r).max() / np.abs(r).max()
        assert err < TOL, f"{name}: relative difference {err:.2e}"


@pytest.fixture(scope="module")
def scene():
    # actuator + per-element sensor on p1, patch electrode on p2, a plain part
    return parse_scene(piezo_plate())


@pytest.fixture(scope="module")
def graded_mesh():
    return grid_mesh([0.0, 0.02, 0.1, 0.16, 0.2, 0.3], [0.0, 0.03, 0.1, 0.2])


@pytest.mark.parametrize("form", FORMS)
@pytest.mark.parametrize("graded", (False, True), ids=("uniform", "graded"))
def test_numba_equals_numpy(scene, graded_mesh, form, graded):
    model = build_model(scene, mesh=graded_mesh if graded else None, form=form)
    assert model.num_phi >= 2 and model.cs.shape[1] == 1
    assert np.any(model.n_act != 0) and np.any(model.sensor_dof < 0)
    for seed in (1, 2):
        qe, phie = random_state(model, seed)
        ref = reference(model, qe, phie, 0.7)
        assert_same(ref, kernels_numba.element_kernels(model, qe, phie, 0.7, parallel=False))
        assert_same(ref[:2] + (None,), kernels_numba.element_kernels(model, qe, phie, 0.7, tangent=False))


def test_two_sensor_layers_quadrature_and_act(scene):
    """S = 2 sensors per element, 3 x 3 Gauss points, and actuator resultants given by ``act``."""
    data = piezo_plate()
    data["patches"][0]["top"] = {"material": "pzt", "thickness": 0.4e-3, "role": "sensor"}
    data["patches"][1]["top"] = {"material": "pzt", "thickness": 0.2e-3, "role": "actuator", "voltage": -90.0}
    model = build_model(parse_scene(data), form="exact", quadrature=3)
    assert model.cs.shape[1] == 2 and model.W.shape[1] == 9
    qe, phie = random_state(model, 5)
    rng = np.random.default_rng(9)
    E = model.mesh.num_elements
    act = (rng.standard_normal((E, 3)), 1e-3 * rng.standard_normal((E, 3)), rng.standard_normal(E))
    assert_same(reference(model, qe, phie, 0.0, act=act), kernels_numba.element_kernels(model, qe, phie, 0.0, act=act))


def test_parallel_and_dispatch(scene, monkeypatch):
    model = build_model(scene, form="exact")
    qe, phie = random_state(model, 3)
    ref = reference(model, qe, phie, 1.0)
    assert_same(ref, kernels_numba.element_kernels(model, qe, phie, 1.0, parallel=True))
    monkeypatch.setenv("ANCF_KERNEL", "numba")
    assert kernels_numba.enabled()
    assert_same(ref, element_kernels(model, qe, phie, 1.0))
    monkeypatch.setenv("ANCF_KERNEL", "numpy")
    assert not kernels_numba.enabled()
    monkeypatch.setenv("ANCF_KERNEL", "fortran")
    with pytest.raises(ValueError, match="ANCF_KERNEL"):
        kernels_numba.choice()


def test_newton_residual_agrees_on_the_assembled_system(scene):
    """Through System.residual (sparse assembly, reduced numbering) both kernels agree."""
    model = build_model(scene, form="exact")
    system = System(model, reduced=True)
    rng = np.random.default_rng(4)
    u = system.initial()
    u[: system.nf] += 0.02 * rng.standard_normal(system.nf)
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("ANCF_KERNEL", "numpy")
        R0, K0 = system.residual(u, 0.5)
        e0 = system.energy(u, 0.5)
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("ANCF_KERNEL", "numba")
        R1, K1 = system.residual(u, 0.5)
        e1 = system.energy(u, 0.5)
    assert abs(e1 - e0) <= TOL * abs(e0)
    assert np.abs(R1 - R0).max() <= TOL * np.abs(R0).max()
    assert abs(K1 - K0).max() <= TOL * abs(K0).max()


@pytest.mark.parametrize("form", FORMS)
def test_energies_in_one_pass(scene, graded_mesh, form):
    """element_energies (the records' and the energy scheme's pass without forces): the NumPy reference's
    energy and strain energy, on two element sizes, with sensors and actuators."""
    model = build_model(scene, mesh=graded_mesh, form=form)
    assert len(model.dN_size) > 1
    qe, phie = random_state(model, 7)
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("ANCF_KERNEL", "numpy")
        ref = element_energies(model, qe, phie, 0.7)
    new = kernels_numba.element_energies(model, qe, phie, 0.7)
    assert np.abs(ref[0] - ref[1]).max() > 1e3 * TOL * np.abs(ref[1]).max()  # the piezo part shows at TOL
    for r, n in zip(ref, new, strict=True):
        assert np.abs(n - r).max() < TOL * np.abs(r).max()


@pytest.mark.parametrize("form", FORMS)
def test_strain_energy(scene, graded_mesh, form):
    model = build_model(scene, mesh=graded_mesh, form=form)
    qe, _ = random_state(model, 6)
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("ANCF_KERNEL", "numpy")
        ref = strain_energy(model, qe)
    new = kernels_numba.strain_energy(model, qe)
    assert np.abs(new - ref).max() < TOL * np.abs(ref).max()


def test_scatter_add_is_bincount(scene):
    """The compiled assembly sum (Assembler.matrix / vector) is np.bincount's, bitwise: the same sums in the
    same order, on the assembler's real slots (the tangent of a random state)."""
    model = build_model(scene, form="exact")
    system = System(model, reduced=True)
    qe, phie = random_state(model, 8)
    _, fe, Ke = kernels_numba.element_kernels(model, qe, phie, 0.7)
    a = system.assembler
    for slot, keep, values, size in ((a.slot, a.keep, Ke, len(a.indices)), (a.vslot, a.vkeep, fe, a.size)):
        ref = np.bincount(slot, weights=values.ravel()[keep], minlength=size)
        assert np.array_equal(kernels_numba.scatter_add(slot, keep, values.reshape(-1), size), ref)
