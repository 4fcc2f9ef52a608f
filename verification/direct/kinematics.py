"""Strains, curvatures and the energy density at quadrature points, with analytic derivatives.

Everything is vectorised over leading axes (element, Gauss point).  The local state at a point
is g = (r_x, r_y, r_xx, r_yy, r_xy), a 15-vector in that block order; each function returns its
value, its gradient d/dg (..., 3, 15) and, where needed, its Hessian (..., 3, 15, 15).  The
element layer (:mod:`verification.direct.element`) chains these to the 36 nodal coordinates.
Names follow the UFL variant: ``epsilon_m``, ``kappa``, ``psi``.
"""

from __future__ import annotations

import numpy as np

RX, RY, RXX, RYY, RXY = (slice(3 * k, 3 * k + 3) for k in range(5))
_SECOND = (RXX, RYY, RXY)
#: factor of each curvature component: kappa = [r_xx.n, r_yy.n, 2 r_xy.n] / nbar^p
_C = np.array([1.0, 1.0, 2.0])
_POWER = {"exact": 3, "simplified": 1}

_LEVI = np.zeros((3, 3, 3))
for _i, _j, _k in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
    _LEVI[_i, _j, _k], _LEVI[_i, _k, _j] = 1.0, -1.0

#: d2 n_k / dg dg for n = r_x x r_y (constant)
_HN = np.zeros((3, 15, 15))
_HN[:, RX, RY] = _LEVI
_HN[:, RY, RX] = np.transpose(_LEVI, (0, 2, 1))

#: d2 eps_m / dg dg (constant)
_HE = np.zeros((3, 15, 15))
_HE[0, RX, RX] = np.eye(3)
_HE[1, RY, RY] = np.eye(3)
_HE[2, RX, RY] = np.eye(3)
_HE[2, RY, RX] = np.eye(3)


def skew(a):
    """[a]x with [a]x b = a x b, for a (..., 3)."""
    z = np.zeros_like(a[..., 0])
    return np.stack(
        [np.stack([z, -a[..., 2], a[..., 1]], -1),
         np.stack([a[..., 2], z, -a[..., 0]], -1),
         np.stack([-a[..., 1], a[..., 0], z], -1)], -2)


def epsilon_m(g):
    """Green-Lagrange membrane strain [(r_x.r_x - 1)/2, (r_y.r_y - 1)/2, r_x.r_y] and d/dg."""
    rx, ry = g[..., RX], g[..., RY]
    eps = np.stack([0.5 * (np.sum(rx * rx, -1) - 1.0), 0.5 * (np.sum(ry * ry, -1) - 1.0), np.sum(rx * ry, -1)], -1)
    jac = np.zeros(g.shape[:-1] + (3, 15))
    jac[..., 0, RX] = rx
    jac[..., 1, RY] = ry
    jac[..., 2, RX] = ry
    jac[..., 2, RY] = rx
    return eps, jac, _HE


def normal(g):
    """n = r_x x r_y and dn/dg (..., 3, 15)."""
    rx, ry = g[..., RX], g[..., RY]
    jac = np.zeros(g.shape[:-1] + (3, 15))
    jac[..., RX] = -skew(ry)
    jac[..., RY] = skew(rx)
    return np.cross(rx, ry), jac


def kappa(g, form, n0=None):
    """Curvature in one of the three forms (DIGEST sec. 5) and its g-derivative (..., 3, 15).

    exact:      [r_xx.n, r_yy.n, 2 r_xy.n] / |n|^3      (paper eq. 29)
    simplified: [r_xx.n, r_yy.n, 2 r_xy.n] / |n|        (paper eq. 30)
    linear:     [n0.r_xx, n0.r_yy, 2 n0.r_xy], n0 the undeformed unit normal (eq. 31 read as a
                projection; linear in q).
    """
    shape = g.shape[:-1]
    jac = np.zeros(shape + (3, 15))
    if form == "linear":
        n0 = np.broadcast_to(n0, shape + (3,))
        kap = np.stack([_C[i] * np.sum(n0 * g[..., blk], -1) for i, blk in enumerate(_SECOND)], -1)
        for i, blk in enumerate(_SECOND):
            jac[..., i, blk] = _C[i] * n0
        return kap, jac
    p = _POWER[form]
    n, jn = normal(g)
    nbar = np.linalg.norm(n, axis=-1)
    ds = (n[..., None, :] @ jn)[..., 0, :] / nbar[..., None]  # d|n|/dg
    sp = nbar ** (-p)
    kap = np.empty(shape + (3,))
    for i, blk in enumerate(_SECOND):
        a = g[..., blk]
        t = np.sum(a * n, -1)
        dt = (a[..., None, :] @ jn)[..., 0, :]
        dt[..., blk] += n
        kap[..., i] = _C[i] * t * sp
        jac[..., i, :] = _C[i] * (dt * sp[..., None] - p * (t * sp / nbar)[..., None] * ds)
    return kap, jac


def kappa_hessian(g, form, weights):
    """d2 (weights . kappa) / dg2, (..., 15, 15): the curvature's contribution to the tangent.

    With w_i = weights_i c_i, t_i = a_i.n (a = r_xx, r_yy, r_xy; c = 1, 1, 2), s = |n| and
    kappa_i = c_i t_i s^-p:
      sum_i weights_i d2kappa_i = s^-p sum w_i d2t_i - p s^-p-1 (dT ds + ds dT)
                                  + p (p+1) T s^-p-2 ds ds - p T s^-p-1 d2s,
    T = sum w_i t_i, dT = sum w_i dt_i.  Zero for the linear form.
    The second derivatives of kappa in (r_xx, r_yy, r_xy) alone vanish, so only the rows and
    columns of (r_x, r_y) are computed: a 6 x 6 block X and 6 x 3 blocks Y_i.
    """
    shape = g.shape[:-1]
    out = np.zeros(shape + (15, 15))
    if form == "linear":
        return out
    p = _POWER[form]
    w = weights * _C
    n, jn = normal(g)
    jn6 = jn[..., :6]  # dn/d(r_x, r_y)
    jn6T = np.swapaxes(jn6, -1, -2)
    nbar = np.linalg.norm(n, axis=-1)
    ds = (n[..., None, :] @ jn6)[..., 0, :] / nbar[..., None]
    dsds = ds[..., :, None] * ds[..., None, :]
    abar = sum(w[..., i, None] * g[..., blk] for i, blk in enumerate(_SECOND))
    T = sum(w[..., i] * np.sum(g[..., blk] * n, -1) for i, blk in enumerate(_SECOND))
    dT = (abar[..., None, :] @ jn6)[..., 0, :]

    def cross_block(v):
        """(v . d2n)[r_x, r_y] block: -[v]x in (r_x, r_y), [v]x in (r_y, r_x)."""
        m = np.zeros(shape + (6, 6))
        sk = skew(v)
        m[..., 0:3, 3:6] = -sk
        m[..., 3:6, 0:3] = sk
        return m

    sp = nbar ** (-p)
    c1, c2, c3 = p * sp / nbar, p * (p + 1) * T * sp / nbar**2, p * T * sp / nbar
    # d2s = (Jn^T Jn + n.Hn - ds ds) / s on (r_x, r_y)
    dds = (jn6T @ jn6 + cross_block(n) - dsds) / nbar[..., None, None]
    outer = dT[..., :, None] * ds[..., None, :]
    out[..., :6, :6] = (sp[..., None, None] * cross_block(abar) - c1[..., None, None] * (outer + np.swapaxes(outer, -1, -2))
                        + c2[..., None, None] * dsds - c3[..., None, None] * dds)
    for i, blk in enumerate(_SECOND):
        # d2/d(r_x, r_y) d a_i of w_i t_i s^-p: w_i s^-p dn/d(r_x, r_y) - c1 ds (w_i n)
        Y = w[..., i, None, None] * (sp[..., None, None] * jn6T - c1[..., None, None] * ds[..., :, None] * n[..., None, :])
        out[..., :6, blk] = Y
        out[..., blk, :6] = np.swapaxes(Y, -1, -2)
    return out


def psi(eps, kap, A, B, D, n_e, m_e):
    """Enthalpy density per unit area, without the pure electric term, and its resultants.

    psi = 1/2 eps.A eps - eps.B kappa + 1/2 kappa.D kappa - eps.N_E + kappa.M_E, with N_E, M_E the
    piezo resultants of all voltages (see :func:`formulation.physics.laminate.piezo_resultants`).
    Returns psi, N = dpsi/deps = A eps - B kappa - N_E, M = dpsi/dkappa = D kappa - B eps + M_E.
    """
    Ae = np.einsum("...ij,...j->...i", A, eps)
    Bk = np.einsum("...ij,...j->...i", B, kap)
    Be = np.einsum("...ij,...j->...i", B, eps)
    Dk = np.einsum("...ij,...j->...i", D, kap)
    N = Ae - Bk - n_e
    M = Dk - Be + m_e
    val = 0.5 * np.sum(eps * Ae, -1) - np.sum(eps * Bk, -1) + 0.5 * np.sum(kap * Dk, -1)
    val += -np.sum(eps * n_e, -1) + np.sum(kap * m_e, -1)
    return val, N, M
