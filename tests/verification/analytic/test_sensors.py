"""Open-circuit sensor voltages in full solves, in both back ends, against closed forms by hand.

- A bimorph strip (actuator on top, sensor below, nu = 0, 0.5 m x 1 mm, one element across) under its
  actuator voltage bends uniformly away from the clamp: classical laminate theory with the sensor's
  charge balance (the sensor stiffens the strip: its voltage is an unknown),
      A11 e = n_a + c V,   D11 k = -(m_a + c z V),   2 c (e - z k) + (perm / h) V = 0
  (isotropic e = eps_xx = eps_yy, k = kappa_xx = kappa_yy, c = sign e31), and
  formulation.physics.laminate.sensor_voltage_closed_form of (e, k) gives the same V.
- A cantilever strip under a small tip force with a sensor patch on its outer half (weak coupling:
  e31 = -0.3, a passive layer on top for B = 0), on a graded gmsh mesh: the patch electrode's voltage is
  the area-weighted mean of the per-element voltages of the same strip with element electrodes
  (the charge balance is linear and local), and each element's voltage away from the patch ends follows
  the bending moment P (L - x) through the same charge balance (hand constants, 5 x 5 system).
"""

import numpy as np
import pytest

from formulation.physics.laminate import place_layers, sensor_voltage_closed_form
from formulation.physics.scene import parse_scene
from meshes import mesh_for_scene
from tests.backends import BACKENDS, run

L, W = 0.5, 1e-3
EB, EP, HB, HP, PERM = 1e9, 2e9, 0.5e-3, 0.25e-3, 1e-8
SIGN = -1.0  # E3 = -V/h
ZS = -(HB / 2 + HP / 2)  # sensor mid-height
A11 = EB * HB + 2 * EP * HP  # nu = 0: A = diag(A11, A11, A11 / 2), B = 0 (the two piezo layers alike)
D11 = EB * HB**3 / 12 + 2 * EP * ((HB / 2 + HP) ** 3 - (HB / 2) ** 3) / 3


def strip(patch, mesh, loads=(), e31=-10.0):
    return parse_scene({
        "title": "sensor strip", "plate": {"length": L, "width": W},
        "materials": {"base": {"youngs_modulus": EB, "poisson_ratio": 0.0},
                      "pzt": {"youngs_modulus": EP, "poisson_ratio": 0.0, "e31": e31, "permittivity": PERM}},
        "laminate": {"base": {"material": "base", "thickness": HB}}, "patches": [patch],
        "mesh": mesh, "boundary": {"clamped": ["x=0"]}, "analysis": {"load_steps": 1},
        "loads": {"point": [{"at": list(at), "force": [0.0, 0.0, f]} for at, f in loads]},
        "outputs": {"points": [{"name": "tip", "at": [L, W / 2]}]},
    })


def layer_voltages(result, layer="piezo/bottom/0"):
    entry = result["sensor_voltages"][layer]
    return entry["electrode"], np.array(entry["elements"]), np.array(entry["voltages"])


def bimorph_by_hand(volt, e31=-10.0):
    """(e, k, V) of the free bimorph with its open-circuit sensor."""
    c, ks = SIGN * e31, PERM / HP
    n_a = e31 * (SIGN * volt / HP) * HP
    m_a = n_a * (HB / 2 + HP / 2)
    system = np.array([[A11, 0.0, -c], [0.0, D11, c * ZS], [2 * c, -2 * c * ZS, ks]])
    return np.linalg.solve(system, [n_a, -m_a, 0.0])


@pytest.mark.parametrize("backend", [*BACKENDS, "direct-numpy"])
def test_bimorph_sensor_voltage_under_uniform_bending(backend, monkeypatch):
    """The last 4 of 16 elements (x >= 3 L / 4; the clamp's disturbance decays by ~3 per element): measured
    1.5e-6 relative at most (both back ends, and the direct back end's NumPy kernel)."""
    if backend == "direct-numpy":
        monkeypatch.setenv("ANCF_KERNEL", "numpy")
        backend = "direct"
    top = {"material": "pzt", "thickness": HP, "role": "actuator", "voltage": 1.0}
    bottom = {"material": "pzt", "thickness": HP, "role": "sensor"}
    patch = {"name": "piezo", "x": [0.0, L], "y": [0.0, W], "top": top, "bottom": bottom}
    kind, elements, volts = layer_voltages(run(strip(patch, {"nx": 16, "ny": 1}), backend))
    e, k, v_ref = bimorph_by_hand(1.0)
    layer = place_layers({"name": "base", "role": "base", "thickness": HB, "youngs_modulus": EB, "poisson_ratio": 0.0, "density": None},
                         bottom=[{"name": "s", "role": "sensor", "thickness": HP, "youngs_modulus": EP, "poisson_ratio": 0.0,
                                  "density": None, "e31": -10.0, "permittivity": PERM}])[1]
    assert sensor_voltage_closed_form(layer, [e, e, 0.0], [k, k, 0.0], SIGN) == pytest.approx(v_ref, rel=1e-14)
    assert kind == "element" and list(elements) == list(range(16)) and v_ref > 0.1
    assert np.abs(volts[12:] / v_ref - 1).max() <= 1.5e-5


E31_WEAK, FORCE = -0.3, -1e-7  # coupling 2e-4 of the bending stiffness; tip rotation 1e-5 rad (linear)
GRADED = {"mesher": "gmsh", "nx": 16, "ny": 1, "grading": [0.3, 1.0]}


def sensor_patch(electrode):
    return {"name": "piezo", "x": [0.25, L], "y": [0.0, W], "top": {"material": "pzt", "thickness": HP},
            "bottom": {"material": "pzt", "thickness": HP, "role": "sensor", "electrode": electrode}}


def moment_gain():
    """V per unit bending moment M_xx (N m / m) of the sensor patch's stack: (eps_x, eps_y, k_x, k_y, V) from
    N = 0, M = (M_xx, 0) and the charge balance (nu = 0, B = 0)."""
    c, ks = SIGN * E31_WEAK, PERM / HP
    system = np.array([[A11, 0, 0, 0, -c], [0, A11, 0, 0, -c], [0, 0, D11, 0, c * ZS], [0, 0, 0, D11, c * ZS],
                       [-c, -c, c * ZS, c * ZS, -ks]])
    return np.linalg.solve(system, [0.0, 0.0, 1.0, 0.0, 0.0])[4]


@pytest.mark.parametrize("backend", BACKENDS)
def test_patch_electrode_is_the_area_weighted_mean_of_element_electrodes(backend):
    """Measured: patch vs area-weighted mean 1.26e-5 relative (both back ends; gmsh makes 11 x 2 cells of the
    patch, 17 to 29 mm long); cells 2 or more columns from the patch ends against the moment's charge
    balance 2.1e-5 at most (2.3e-4 at the ends)."""
    pytest.importorskip("gmsh")
    tip = [((L, 0.0), FORCE / 2), ((L, W), FORCE / 2)]
    per_element = strip(sensor_patch("element"), GRADED, tip, E31_WEAK)
    _, elements, volts = layer_voltages(run(per_element, backend))
    mesh = mesh_for_scene(per_element)
    area, centre = mesh.l[elements] * mesh.w[elements], mesh.origin[elements, 0] + mesh.l[elements] / 2
    assert mesh.l[elements].max() > 1.7 * mesh.l[elements].min()  # graded: the weights matter
    kind, patch_elements, (v_patch,) = layer_voltages(run(strip(sensor_patch("patch"), GRADED, tip, E31_WEAK), backend))
    assert kind == "patch" and sorted(patch_elements) == sorted(elements)
    assert v_patch == pytest.approx(np.sum(area * volts) / np.sum(area), rel=1.3e-4)
    ref = moment_gain() * FORCE * (L - centre) / W
    inner = np.argsort(centre)[4:-4]  # two cells per column
    assert np.abs(volts[inner] / ref[inner] - 1).max() <= 2e-4
