"""A plate with no support, in both back ends: dynamics from rest or from an initial velocity, and free-free modes.

- Free fall: under gravity alone every point follows r = X + v0 t + g t^2 / 2 (a rigid translation has no strain,
  and both time integrators are exact for a constant acceleration), so the history matches it to round-off; the
  kinetic energy is m |v0 + g t|^2 / 2.
- Free-free modes: the first six are the rigid-body modes (omega ~ 0), the seventh the twisting mode of the free
  square plate, lambda = omega a^2 sqrt(rho h / D) = 13.468 at nu = 0.3 (Leissa 1969, verification.analytic.modal).
"""

import math

import numpy as np
import pytest

from formulation.physics.scene import parse_scene
from tests.backends import BACKENDS, run
from verification.analytic import modal as ref

E, NU, H, RHO = 70e9, 0.3, 2e-3, 2700.0
G = (0.0, 0.0, -9.81)


def free_plate(analysis, loads=None, a=0.2, b=0.1, n=(2, 2)):
    return parse_scene({
        "title": "free plate", "plate": {"length": a, "width": b},
        "materials": {"al": {"youngs_modulus": E, "poisson_ratio": NU, "density": RHO}},
        "laminate": {"base": {"material": "al", "thickness": H}}, "mesh": {"nx": n[0], "ny": n[1]},
        "loads": loads or {}, "analysis": analysis, "outputs": {"points": [{"name": "p", "at": [0.15, 0.03]}]},
    })


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("integrator", ["generalized-alpha", "energy"])
@pytest.mark.parametrize("v0", [(0.0, 0.0, 0.0), (0.3, -0.2, 1.5)], ids=["rest", "moving"])
def test_a_free_plate_falls_as_a_rigid_body(backend, integrator, v0):
    """20 steps of 0.01 s: the point's displacement within 1e-14 m of v0 t + g t^2 / 2 (measured <= 4.4e-16 m of
    0.2 m), the kinetic energy within 1e-12 of m |v0 + g t|^2 / 2."""
    analysis = {"kind": "dynamic", "end_time": 0.2, "time_step": 0.01, "integrator": integrator}
    if any(v0):
        analysis["initial_velocity"] = list(v0)
    if integrator == "generalized-alpha":
        analysis["rho_inf"] = 0.8
    result = run(free_plate(analysis, {"gravity": list(G)}), backend)
    mass = RHO * H * 0.2 * 0.1
    for rec in result["history"]:
        t = rec["t"]
        v = np.array(v0) + np.array(G) * t
        assert np.abs(np.array(rec["points"][0]["displacement"]) - (np.array(v0) * t + np.array(G) * t**2 / 2)).max() < 1e-14
        assert rec["energy"]["kinetic"] == pytest.approx(0.5 * mass * v @ v, rel=1e-12, abs=1e-15)
    assert len(result["history"]) == 21


@pytest.mark.parametrize("backend", BACKENDS)
def test_free_free_plate_has_six_rigid_modes_then_the_twisting_mode(backend):
    """The 0.5 m square, 8 x 8 and 16 x 16: modes 1-6 at lambda <= 2.2e-4 (1.6e-5 of mode 7; the eigensolver's
    tolerance), mode 7 +1.330e-3 and +3.858e-4 from Leissa's 13.468 (order 1.79; the Richardson limit 1e-5 from it):
    each within 1.1x, the rigid ones below 2e-4 of mode 7."""
    a = 0.5
    D = E * H**3 / (12 * (1 - NU**2))
    errors = []
    for n in (8, 16):
        modes = run(free_plate({"kind": "modal", "modes": 7}, a=a, b=a, n=(n, n)), backend)["modes"]
        lam = np.array([2 * math.pi * m["frequency"] * a**2 * math.sqrt(RHO * H / D) for m in modes])
        assert np.all(lam[:6] < 2e-4 * lam[6])
        errors.append(lam[6] / ref.LEISSA_FFFF[0] - 1.0)
    assert 0 < errors[0] < 1.1 * 1.330e-3 and 0 < errors[1] < 1.1 * 3.858e-4
