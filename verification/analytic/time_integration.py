"""The generalized-alpha scheme on one damped mode, written here from the paper and not from the product.

Chung & Hulbert, J. Appl. Mech. 60 (1993) 371-375, eqs. (3)-(5), (17), (25): for the mode
q'' + 2 zeta omega q' + omega^2 q = 0 and a step h (Omega = omega h), with the spectral radius at
infinite frequency rho_inf,

    (1 - a_m) a_{n+1} + a_m a_n + 2 zeta omega [(1 - a_f) v_{n+1} + a_f v_n] + omega^2 [(1 - a_f) q_{n+1} + a_f q_n] = 0,
    q_{n+1} = q_n + h v_n + h^2 ((1/2 - beta) a_n + beta a_{n+1}),   v_{n+1} = v_n + h ((1 - gamma) a_n + gamma a_{n+1}),
    a_m = (2 rho_inf - 1) / (rho_inf + 1),  a_f = rho_inf / (rho_inf + 1),
    gamma = 1/2 - a_m + a_f,  beta = (1 - a_m + a_f)^2 / 4.

``amplification`` is the one-step map of (q, h v, h^2 a); its spectral radius tends to rho_inf as
Omega -> infinity.  ``rayleigh_zeta``: the modal damping ratio of C = alpha M + beta K.
"""

from __future__ import annotations

import numpy as np


def amplification(rho_inf, Omega, zeta=0.0):
    """3 x 3 one-step map of (q, h v, h^2 a) for the mode at Omega = omega h (omega = 1 units)."""
    am = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0)
    af = rho_inf / (rho_inf + 1.0)
    gamma = 0.5 - am + af
    beta = 0.25 * (1.0 - am + af) ** 2
    c, k = 2.0 * zeta * Omega, Omega**2  # h^2 (2 zeta omega / h) and h^2 omega^2 in the scaled variables
    # rows: the q and v updates, then the equation of motion, for x_{n+1} = (q, h v, h^2 a)_{n+1}
    lhs = np.array([[1.0, 0.0, -beta], [0.0, 1.0, -gamma], [k * (1.0 - af), c * (1.0 - af), 1.0 - am]])
    rhs = np.array([[1.0, 1.0, 0.5 - beta], [0.0, 1.0, 1.0 - gamma], [-k * af, -c * af, -am]])
    return np.linalg.solve(lhs, rhs)


def spectral_radius(rho_inf, Omega, zeta=0.0):
    return float(np.abs(np.linalg.eigvals(amplification(rho_inf, Omega, zeta))).max())


def free_decay(rho_inf, Omega, steps, zeta=0.0):
    """q_n / q_0 for n = 0..steps from rest (v_0 = 0) with the consistent start a_0 = -omega^2 q_0 (released
    from a static state, the load is off just after t = 0: h^2 a_0 = -Omega^2 q_0)."""
    A = amplification(rho_inf, Omega, zeta)
    x = np.array([1.0, 0.0, -Omega**2])
    out = [1.0]
    for _ in range(steps):
        x = A @ x
        out.append(x[0])
    return np.array(out)


def rayleigh_zeta(alpha, beta, omega):
    """zeta = alpha / (2 omega) + beta omega / 2 of the mode at omega, for C = alpha M + beta K."""
    return alpha / (2.0 * omega) + beta * omega / 2.0


def modal_energies(M, K, q0, rho_inf, h, steps):
    """Total energy E_n / E_0, n = 0..steps, of the linear system M q'' + K q = 0 under the scheme, released
    from q0 at rest with a_0 = -M^-1 K q0: each mode (K phi = omega^2 M phi, phi.M phi = 1) follows
    ``amplification`` at its own Omega = omega h, and E = sum_i ((h v_i)^2 + Omega_i^2 q_i^2) / (2 h^2)."""
    import scipy.linalg

    w2, phi = scipy.linalg.eigh(K, M)
    Omega = np.sqrt(np.maximum(w2, 0.0)) * h
    x = np.zeros((len(w2), 3))
    x[:, 0] = phi.T @ (M @ q0)
    x[:, 2] = -(Omega**2) * x[:, 0]
    maps = [amplification(rho_inf, Om) for Om in Omega]
    out = []
    for _ in range(steps + 1):
        out.append(float(np.sum(x[:, 1] ** 2 + Omega**2 * x[:, 0] ** 2)))
        x = np.array([A @ xi for A, xi in zip(maps, x, strict=True)])
    return np.array(out) / out[0]
