"""The energy scheme (integrator = "energy") on the nu = 0 cantilever strip of test_dynamics, both back ends:
released from a large static deflection (P L^2 / EI = 0.5, w/L = 0.16) the total energy T + U stays
constant where generalized-alpha gains or loses percents; at small amplitude it is generalized-alpha at
rho_inf = 1 (the trapezoidal rule: the discrete gradient of a quadratic energy is the midpoint force); both
back ends give the same history.  (Its order 2 is tested on a hardening spring, tests/formulation/
algorithms/test_energy_scheme.py: on the released strip the undamped membrane modes, omega h >> 1, keep
both the energy scheme and the trapezoidal rule pre-asymptotic, with the same errors, reports/energy.md.)"""

import numpy as np
import pytest

from tests.backends import BACKENDS, run
from tests.verification.direct.test_dynamics import EI, PERIOD, L, strip


def energy_scene(alpha=0.5, nx=4, **analysis):
    """The strip released from P L^2 / EI = alpha with the energy scheme (no rho_inf), load in 10 steps."""
    return strip(nx=nx, force=-alpha * EI / L**2, integrator="energy", load_steps=10, **analysis)


def history(result):
    uz = np.array([h["points"][0]["displacement"][2] for h in result["history"]])
    energy = np.array([sum(h["energy"][k] for k in ("kinetic", "strain", "electric")) - h["energy"]["work"] for h in result["history"]])
    return uz, energy


def test_large_amplitude_release_keeps_the_energy():
    """5 periods at T/100 (4 elements, direct; w/L = 0.16): max |E - E0| / E0 <= 1e-7 (measured 7.9e-9, with 41
    cut-backs where Newton failed: the balance holds at any step)."""
    uz, energy = history(run(energy_scene(end_time=5 * PERIOD, time_step=PERIOD / 100), "direct"))
    assert abs(uz[0]) / L > 0.15
    assert np.abs(energy - energy[0]).max() <= 1e-7 * energy[0]


@pytest.mark.parametrize("backend", BACKENDS)
def test_small_amplitude_is_generalized_alpha_at_rho_one(backend):
    """w/L = 1e-5, 2 periods at T/50: the tip of the energy scheme against generalized-alpha at rho_inf = 1,
    max difference / max |u_z| measured 5.1e-9 in both back ends (5.1e-7 at w/L = 1e-4: it scales with the
    amplitude squared, the quartic membrane energy)."""
    uz_e, _ = history(run(strip(nx=4, force=-1e-4, end_time=2 * PERIOD, time_step=PERIOD / 50, integrator="energy"), backend))
    uz_g, _ = history(run(strip(nx=4, force=-1e-4, end_time=2 * PERIOD, time_step=PERIOD / 50), backend))
    assert np.abs(uz_e - uz_g).max() <= 5e-8 * np.abs(uz_g).max()


def test_both_back_ends_give_the_same_large_amplitude_history():
    """P L^2 / EI = 0.5, half a period at T/100: tip and energies of FEniCSx against direct within 1e-6 (measured
    2.7e-12 and 2.7e-12; the same 5 cut-backs and Newton iterations)."""
    pytest.importorskip("dolfinx")
    scene = energy_scene(end_time=0.5 * PERIOD, time_step=PERIOD / 100)
    uz_d, e_d = history(run(scene, "direct"))
    uz_f, e_f = history(run(scene, "fenicsx"))
    assert uz_f.shape == uz_d.shape
    assert np.abs(uz_f - uz_d).max() <= 1e-6 * np.abs(uz_d).max()
    assert np.abs(e_f - e_d).max() <= 1e-6 * e_d.max()
