"""Modal analysis and linear buckling against beam and plate theory, in both back ends, and the back ends
against each other (verification.studies.modal has the scenes, verification.analytic.modal the references).

Measured errors (the tolerances are about 10x these):
- cantilever strip 16 x 2, bending modes 1-3 against Euler-Bernoulli: 1.1e-7, 4.5e-6, 3.5e-5;
- square plates 16 x 16 (modes 1-4): simply supported against Navier -2.1e-3, -3.3e-3 (x2), -8.1e-3;
  clamped against Leissa's table -4.1e-3, -5.4e-3 (x2), -1.2e-2 (Leissa's Ritz values are upper bounds, ~2e-4 high);
- open against short electrodes, bimorph strip 32 x 2: k^2 of modes 1-3 off the laminate value by 1.5e-3, 6.4e-4, 4.3e-4
  (the clamp holds the anticlastic curvature near the root; element electrodes average the voltage);
- about a static state: cantilever under a dead axial tip tension of 50 N, modes 1-3 against the beam-column
  determinant 3.7e-5, 3.0e-5, 5.4e-5; clamped-clamped strip with actuators on both faces at -+30 V (axial force
  -N_E W): 1.5e-5, 3.8e-5, 1.4e-4; the cantilever with the same actuators moves by the free strain only
  (|df/f| <= 8.2 eps_free);
- buckling: cantilever under axial compression against Euler pi^2 EI / (4 L^2), 16 x 1, linear curvature, modes 1-3
  (1, 9, 25): 2.3e-7, 1.8e-5, 1.3e-4; about the static state at half that load: 9e-7;
  simply supported square plate under equal biaxial actuator compression against 2 pi^2 D / a^2: -2.9e-3 at 16 x 16;
- back ends: frequencies and factors agree to 1e-8 .. 2e-8 (relative).
"""

import math

import numpy as np
import pytest

from tests.backends import BACKENDS, PlateProblem, run
from verification.analytic import modal as ref
from verification.peers import exudyn_modal
from verification.studies import modal as st


def frequencies(result):
    return [m["frequency"] for m in result["modes"]]


def rel(a, b):
    return np.abs(np.asarray(a) - np.asarray(b)) / np.abs(np.asarray(b))


def test_beam_reference_matches_closed_forms():
    """The determinant reference reproduces the classical roots and the string-beam formula (pinned-pinned)."""
    roots = [math.sqrt(w) for w in ref.beam_frequencies(1.0, 1.0, 1.0, 0.0, "CF", 3)]
    assert np.allclose(roots, [1.8751040687119611, 4.694091132974175, 7.854757438237613], rtol=1e-12)
    T = 30.0
    w = ref.beam_frequencies(1.0, 1.0, 1.0, T, "SS", 3)
    assert np.allclose(np.square(w), [(n * math.pi) ** 4 + (n * math.pi) ** 2 * T for n in (1, 2, 3)], rtol=1e-12)


def test_cantilever_strip_bending_modes_against_euler_bernoulli():
    freqs, _ = st.bending_modes(st.strip_scene(16, modes=8))
    assert np.all(rel(freqs, st.strip_reference("CF")) < [1.5e-6, 5e-5, 4e-4])  # measured 1.1e-7, 4.5e-6, 3.5e-5


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("supports, tol", [("SS", [2e-2, 3e-2, 3e-2, 8e-2]), ("CC", [4e-2, 5e-2, 5e-2, 0.12])])
def test_square_plate_against_navier_and_leissa(backend, supports, tol):
    """16 x 16: measured SS -2.1e-3 .. -8.1e-3 (Navier), CC -4.1e-3 .. -1.2e-2 (Leissa); both converge at order 2 (below)."""
    result = run(st.plate_scene(16, supports, modes=4), backend)
    assert np.all(rel(frequencies(result), st.plate_reference(supports)) < tol)


def test_square_plate_converges_at_order_two():
    """Simply supported, 4 / 8 / 16 per side: the error of mode 1 falls by 3.7x, then 3.9x (order 2)."""
    reference = st.plate_reference("SS", 1)[0]
    errs = [abs(st.plate_frequencies(n, "SS", modes=1)[0][0] - reference) for n in (4, 8, 16)]
    assert 3.2 < errs[0] / errs[1] < 4.5 and 3.5 < errs[1] / errs[2] < 4.5


def test_open_circuit_stiffens_by_the_laminate_coupling():
    """Bimorph strip, element electrodes: f_oc > f_sc, and k^2 = (f_oc^2 - f_sc^2) / f_sc^2 of bending modes
    1-3 against the laminate's constants (verification.analytic.modal.strip_coupling), measured 1.5e-3, 6.4e-4, 4.3e-4."""
    f = {el: st.bending_modes(st.strip_scene(32, modes=8, patches=[st.bimorph_patch()], electrodes=el))[0]
         for el in ("open", "short")}
    sec = st.section(st.strip_scene(1, patches=[st.bimorph_patch()]), ["bimorph"])
    k2 = ref.strip_coupling(sec.A, sec.B, sec.D, sec.sensors)
    assert k2 > 0.02
    oc, sc = np.array(f["open"]), np.array(f["short"])
    assert np.all(oc > sc)
    assert np.all(rel((oc**2 - sc**2) / sc**2, k2) < 1.5e-2)


@pytest.mark.parametrize("backend", BACKENDS)
def test_axial_tension_raises_the_frequencies_as_the_beam_column(backend):
    """Cantilever under a dead axial tip tension (point forces on the tip corners): +300% on mode 1, against the
    beam-column determinant with a dead-load free end (measured 3.7e-5, 3.0e-5, 5.4e-5 at 16 x 2)."""
    T = 50.0
    result = run(st.strip_scene(16, modes=3, about="static", tip_force=T, load_steps=2), backend)
    assert np.all(rel(frequencies(result), st.strip_reference("CF", T)) < 5e-4)
    assert frequencies(result)[0] > 3.0 * st.strip_reference("CF")[0]


def actuated(ends, voltage, nx=16):
    scene = st.strip_scene(nx, ends=ends, modes=3, about="static", patches=[st.actuator_patch(voltage)], load_steps=2)
    return scene, st.section(scene, ["act"])


@pytest.mark.parametrize("voltage", [-30.0, 30.0])
def test_actuator_voltage_moves_a_clamped_strip_and_not_a_cantilever(voltage):
    """Actuators on both faces (a membrane resultant N_E, no moment).  Clamped at both ends the free strain is
    prevented: the axial force is -N_E W exactly (nu = 0: the mean axial strain is zero), and the frequencies
    follow the beam-column determinant (tension for V < 0, compression for V > 0).  A cantilever expands freely:
    its frequencies stay put but for the free strain's geometric effect (measured |df/f| <= 8 eps_free)."""
    scene, sec = actuated("CC", voltage)
    n_e = sec.actuator_totals()[0][0]
    EI, rho_A = sec.D[0, 0] * st.W_STRIP, sec.mass_per_area * st.W_STRIP
    expect = [w / (2 * math.pi) for w in ref.beam_frequencies(EI, rho_A, st.L_STRIP, -n_e * st.W_STRIP, "CC", 3)]
    still = [w / (2 * math.pi) for w in ref.beam_frequencies(EI, rho_A, st.L_STRIP, 0.0, "CC", 3)]
    got = frequencies(run(scene, "direct"))
    assert np.all(rel(expect, still) > 0.05)  # a large shift
    assert np.all(rel(got, expect) < 1.5e-3)  # measured 1.5e-5, 3.8e-5, 1.4e-4
    scene, _ = actuated("CF", voltage)
    free_strain = abs(n_e / sec.A[0, 0])
    base = frequencies(run(st.strip_scene(16, modes=3, patches=[st.actuator_patch(0.0)]), "direct"))
    assert np.all(rel(frequencies(run(scene, "direct")), base) < 20 * free_strain)


@pytest.mark.parametrize("backend", BACKENDS)
def test_compressed_cantilever_buckles_at_the_euler_load(backend):
    """Axial tip force P = pi^2 EI / (4 L^2): factors 1, 9, 25 (measured 2.3e-7, 1.8e-5, 1.3e-4 at 16 x 1, linear curvature)."""
    P = ref.euler_column(st.EI_STRIP, st.L_STRIP)
    result = run(st.strip_scene(16, kind="buckling", modes=3, tip_force=-P, ny=1, form="linear"), backend)
    got = [m["load_factor"] for m in result["modes"]]
    assert np.all(rel(got, [1.0, 9.0, 25.0]) < [3e-6, 2e-4, 1.5e-3])


def test_buckling_about_a_static_state_keeps_the_critical_load():
    """Linearised about the static state at half the Euler load, the estimate of the critical factor stays 2
    (the pre-buckling path is nearly linear: measured 9e-7)."""
    P = ref.euler_column(st.EI_STRIP, st.L_STRIP)
    result = run(st.strip_scene(16, kind="buckling", modes=1, tip_force=-P / 2, ny=1, about="static", load_steps=1), "direct")
    assert abs(result["modes"][0]["load_factor"] - 2.0) < 1e-5


@pytest.mark.parametrize("backend", BACKENDS)
def test_simply_supported_plate_buckles_under_biaxial_actuator_compression(backend):
    """Pinned on all edges, actuators on both faces: eps = 0 and N = -lam N_E (equal biaxial) exactly; the critical
    factor against 2 pi^2 D / a^2 / N_E (measured -2.9e-3 at 16 x 16; -7.4e-3 at 8 x 8)."""
    scene = st.plate_scene(16, "SS", kind="buckling", modes=1, voltage=100.0)
    sec = st.section(scene, ["act"])
    expect = ref.biaxial_buckling(sec.D[0, 0], st.A_PLATE) / sec.actuator_totals()[0][0]
    assert abs(run(scene, backend)["modes"][0]["load_factor"] / expect - 1.0) < 3e-2


@pytest.mark.skipif(PlateProblem is None, reason="no dolfinx")
@pytest.mark.parametrize("scene", [
    st.strip_scene(8, modes=4, patches=[st.bimorph_patch()]),
    st.strip_scene(8, modes=4, patches=[st.bimorph_patch(electrode="patch")], electrodes="open"),
    st.strip_scene(8, modes=4, patches=[st.bimorph_patch()], electrodes="short"),
    st.strip_scene(8, modes=3, about="static", tip_force=50.0, load_steps=2),
    st.strip_scene(8, kind="buckling", modes=3, tip_force=-1.0, form="exact"),
    st.plate_scene(6, "SS", kind="buckling", modes=2, voltage=100.0),
    st.strip_scene(8, kind="buckling", modes=2, tip_force=-1.0, patches=[st.bimorph_patch()], form="linear"),
    st.strip_scene(8, kind="buckling", modes=2, tip_force=-1.0, patches=[st.bimorph_patch(electrode="patch")], form="linear"),
    st.strip_scene(8, kind="buckling", modes=2, tip_force=-1.0, patches=[st.bimorph_patch()], electrodes="short", form="linear"),
], ids=["open", "patch-electrode", "short", "static-tension", "buckling-exact", "buckling-plate", "buckling-open", "buckling-patch",
        "buckling-short"])
def test_back_ends_agree(scene):
    """Frequencies and buckling factors of the two back ends to 1e-6 (measured <= 2e-8)."""
    key = "frequency" if scene.analysis.kind == "modal" else "load_factor"
    a = [m[key] for m in run(scene, "direct")["modes"]]
    b = [m[key] for m in run(scene, "fenicsx")["modes"]]
    assert len(a) == len(b) == scene.analysis.modes
    assert np.all(rel(b, a) < 1e-6)


@pytest.mark.parametrize("prescribed", [False, True], ids=["line-force", "prescribed-end"])
@pytest.mark.parametrize("backend", BACKENDS)
def test_string_beam_under_a_line_force(backend, prescribed):
    """Simply supported strip pulled by a line force on its end (N_xx uniform): omega_n^2 = ((n pi/L)^4 EI +
    (n pi/L)^2 T) / rho_A, the string-beam formula; T = 200 N raises mode 1 five-fold (measured -1.1e-5, -1.2e-5,
    2.0e-6 at 16 x 2: the static strain's geometric effect, T / EA = 2e-5); the same with the end moved by T L / EA."""
    got = frequencies(run(st.string_beam_scene(16, 200.0, prescribed=prescribed), backend))
    assert np.all(rel(got, st.string_beam(200.0)) < 1.5e-4)
    assert got[0] > 4.5 * st.string_beam(0.0)[0]


@pytest.mark.parametrize("backend", BACKENDS)
def test_simply_supported_plate_under_uniaxial_compression(backend):
    """Line force on x = L, in-plane free but for x = 0 and a corner: critical factors of N = 4 pi^2 D / b^2
    against 1 and (2 + 1/2)^2 / 4 (modes m = 1, 2; measured -4.0e-3, -6.3e-3 at 16 x 16, order 2 from 8 x 8)."""
    N = ref.uniaxial_buckling(st.D_PLATE, st.A_PLATE)
    got = [m["load_factor"] for m in run(st.uniaxial_plate_scene(16, N, modes=2), backend)["modes"]]
    assert np.all(rel(got, [1.0, 6.25 / 4.0]) < [4e-2, 6e-2])


@pytest.mark.parametrize("backend", BACKENDS)
def test_compressed_bimorph_buckles_higher_with_open_sensors(backend):
    """Bimorph cantilever under its short-circuit Euler load (EI_sc from the laminate's compliance): short electrodes
    buckle at factor 1, open ones at 1 + k^2 (the open-circuit bending stiffness; measured 5.5e-6 and, for k^2,
    7.4e-4 at 16 x 2, linear curvature)."""
    sec = st.section(st.strip_scene(1, patches=[st.bimorph_patch()]), ["bimorph"])
    k2 = ref.strip_coupling(sec.A, sec.B, sec.D, sec.sensors)
    EI = st.W_STRIP / np.linalg.inv(np.block([[sec.A, -sec.B], [-sec.B, sec.D]]))[3, 3]
    P = ref.euler_column(EI, st.L_STRIP)
    lam = {el: run(st.strip_scene(16, kind="buckling", modes=1, tip_force=-P, patches=[st.bimorph_patch()], electrodes=el,
                                  form="linear"), backend)["modes"][0]["load_factor"] for el in ("short", "open")}
    assert abs(lam["short"] - 1.0) < 5e-5
    assert abs((lam["open"] / lam["short"] - 1.0) / k2 - 1.0) < 1e-2


@pytest.mark.skipif(not exudyn_modal.available(), reason="Exudyn not installed (optional peer)")
@pytest.mark.parametrize("scene", [st.strip_scene(16, modes=6), st.plate_scene(8, "SS", modes=6)], ids=["strip", "plate-SS"])
def test_exudyn_eigenfrequencies_agree(scene):
    """Exudyn's ANCF thin plate on the same mesh, about the reference: modes 1-6 to 1e-8 (measured 2e-10, 4e-13)."""
    peer, _ = exudyn_modal.frequencies_exudyn(scene, 6)
    assert np.all(rel(peer, frequencies(run(scene, "direct"))) < 1e-8)
