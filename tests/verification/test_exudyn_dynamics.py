"""The dynamic peer: small-amplitude free vibration of the 8 x 1 strip against Exudyn's ObjectANCFThinPlate
(optional extra; skipped without it).  Exudyn's generalized-alpha is the Arnold-Bruls form (residual at
t_{n+1}, a pseudo-acceleration); on a linear system it is the same map as ours, so the histories agree to
Exudyn's Newton floor, and only with the load off in the initial acceleration at rho_inf < 1 (before:
1.9e-3 at T/100)."""

import numpy as np
import pytest

from verification.checks import exudyn_dynamic_histories
from verification.peers import exudyn as peer_exudyn

pytestmark = pytest.mark.skipif(not peer_exudyn.available(), reason="exudyn not installed")


def test_release_at_rho_09_matches_exudyn():
    """rho_inf = 0.9, T/50, one period, w/L = 1e-5: max |u_z Exudyn - u_z ours| / max |u_z| measured 1.1e-9."""
    _, peer, uz, _, _ = exudyn_dynamic_histories(0.9, 50)
    assert np.abs(peer - uz).max() <= 1e-8 * np.abs(uz).max()
