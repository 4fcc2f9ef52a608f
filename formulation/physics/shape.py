"""The 12 shape functions of the ANCF thin-plate (Adini) rectangle, declared as data.

An element is the rectangle [0, l] x [0, w] with xi = x/l, eta = y/w in [0, 1] and nodes
1 (0,0), 2 (1,0), 3 (1,1), 4 (0,1) (DIGEST sec. 2).  Node k carries the coordinates
r, r_x, r_y, so the position field is

    r(xi, eta) = sum_{k=1..4} S_{3k-2} r_k + S_{3k-1} (r_x)_k + S_{3k} (r_y)_k.

The span is P3 + {xi^3 eta, xi eta^3}.  Instead of typing the twelve polynomials (the paper
prints S11 wrongly), the reference basis (l = w = 1) is computed from its degrees of freedom:
``DOFNAMES`` says what each DOF is, ``MONOMIALS`` spans the space, and the coefficients solve
the 12 x 12 nodality system.  The tests compare the result with the (corrected) printed S_i.
"""

from __future__ import annotations

import numpy as np

#: reference coordinates of the paper's nodes 1, 2, 3, 4
NODES = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])

#: what each of the 12 DOFs is, in the paper's order S1..S12: the value and the x, y derivatives at a node
#: (a comma marks a derivative; the nodal coordinates of the vector field: formulation.physics.dofnames)
DOFNAMES = tuple(name for _ in range(4) for name in ("u", "u,x", "u,y"))

#: exponents (a, b) of the monomials xi^a eta^b spanning the Adini element
MONOMIALS = np.array(
    [(a, b) for a in range(4) for b in range(4) if a + b <= 3] + [(3, 1), (1, 3)]
)

#: names of the derivative tables returned by :func:`tabulate`
DERIVATIVES = ("", "x", "y", "xx", "yy", "xy")
_ORDERS = {"": (0, 0), "x": (1, 0), "y": (0, 1), "xx": (2, 0), "yy": (0, 2), "xy": (1, 1)}


def _monomial_derivative(xi, eta, order):
    """d^(i+j)/dxi^i deta^j of every monomial at the points: shape (npts, 12)."""
    i, j = order
    xi = np.asarray(xi, dtype=float)[:, None]
    eta = np.asarray(eta, dtype=float)[:, None]
    a, b = MONOMIALS[:, 0], MONOMIALS[:, 1]

    def falling(p, k):
        out = np.ones_like(p, dtype=float)
        for m in range(k):
            out = out * (p - m)
        return out

    ca, cb = falling(a, i), falling(b, j)
    pa, pb = np.maximum(a - i, 0), np.maximum(b - j, 0)
    return ca * cb * xi**pa * eta**pb


def _coefficients():
    """Monomial coefficients of the reference basis: column k is S_{k+1} (l = w = 1)."""
    rows = []
    for node in NODES:
        x, y = node[:1], node[1:]
        rows.append(_monomial_derivative(x, y, (0, 0))[0])
        rows.append(_monomial_derivative(x, y, (1, 0))[0])
        rows.append(_monomial_derivative(x, y, (0, 1))[0])
    # rows: DOF functionals applied to monomials; solve so that DOF_i(S_k) = delta_ik
    return np.linalg.solve(np.array(rows), np.eye(12))


COEFFICIENTS = _coefficients()


def reference_basis(xi, eta, derivative=""):
    """Reference basis (l = w = 1) or its xi/eta derivative at points: shape (npts, 12)."""
    return _monomial_derivative(xi, eta, _ORDERS[derivative]) @ COEFFICIENTS


def dof_scaling(l, w):
    """Per-element factors turning reference slope DOFs into physical ones: shape (nel, 12).

    S_{3k-1} = l * (reference d/dxi function) and S_{3k} = w * (reference d/deta function).
    """
    l = np.atleast_1d(np.asarray(l, dtype=float))
    w = np.atleast_1d(np.asarray(w, dtype=float))
    one = np.ones_like(l)
    return np.tile(np.stack([one, l, w], axis=1), (1, 4))


def tabulate(xi, eta, l, w):
    """Physical shape functions and x/y derivatives for elements of sizes l, w.

    Returns a dict name -> array (nel, npts, 12), names as in ``DERIVATIVES``
    ("" = values, "x" = d/dx, "xy" = d2/dxdy, ...), with d/dx = (1/l) d/dxi.
    """
    l = np.atleast_1d(np.asarray(l, dtype=float))
    w = np.atleast_1d(np.asarray(w, dtype=float))
    scale = dof_scaling(l, w)[:, None, :]
    out = {}
    for name, (i, j) in _ORDERS.items():
        ref = reference_basis(xi, eta, name)[None, :, :]
        jac = (l ** -i * w ** -j)[:, None, None]
        out[name] = ref * scale * jac
    return out


def gauss_legendre_01(n):
    """n-point Gauss-Legendre rule on [0, 1]: points and weights."""
    if n < 1:
        raise ValueError(f"quadrature: need at least 1 Gauss point, got {n}")
    x, wts = np.polynomial.legendre.leggauss(n)
    return 0.5 * (x + 1.0), 0.5 * wts


def gauss_rule_square(n):
    """Tensor n x n Gauss rule on the unit square: xi, eta, weights (each n*n)."""
    x, wts = gauss_legendre_01(n)
    xi, eta = np.meshgrid(x, x, indexing="ij")
    wxy = np.outer(wts, wts)
    return xi.ravel(), eta.ravel(), wxy.ravel()
