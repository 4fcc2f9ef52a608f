"""The 12 Adini/ANCF shape functions: nodality, partition of unity, span, FD derivatives, paper formulas."""

import numpy as np
import pytest

from formulation.physics import shape

RNG = np.random.default_rng(1)
XI, ETA = RNG.random(20), RNG.random(20)


def paper_S(xi, eta, l, w):
    """The paper's eq. (3) with S11 corrected (DIGEST sec. 2)."""
    return np.stack([
        -(xi - 1) * (eta - 1) * (2 * eta**2 - eta + 2 * xi**2 - xi - 1),
        -l * xi * (xi - 1) ** 2 * (eta - 1),
        -w * eta * (eta - 1) ** 2 * (xi - 1),
        xi * (2 * eta**2 - eta - 3 * xi + 2 * xi**2) * (eta - 1),
        -l * xi**2 * (xi - 1) * (eta - 1),
        w * xi * eta * (eta - 1) ** 2,
        -xi * eta * (1 - 3 * xi - 3 * eta + 2 * eta**2 + 2 * xi**2),
        l * xi**2 * eta * (xi - 1),
        w * xi * eta**2 * (eta - 1),
        eta * (xi - 1) * (2 * xi**2 - xi - 3 * eta + 2 * eta**2),
        l * xi * eta * (xi - 1) ** 2,
        -w * eta**2 * (xi - 1) * (eta - 1),
    ], axis=-1)


def test_matches_paper_formulas_with_corrected_S11():
    l, w = 0.3, 0.07
    tab = shape.tabulate(XI, ETA, l, w)[""][0]
    assert np.abs(tab - paper_S(XI, ETA, l, w)).max() < 1e-14


def test_printed_S11_is_wrong():
    """The paper's printed S11 = l xi eta^2 (xi - 1) violates d/dx at node 3: dS11/dx(1, 1) != 0."""
    h = 1e-6
    printed = lambda xi, eta: xi * eta**2 * (xi - 1)  # noqa: E731  (l = 1)
    assert abs((printed(1 + h, 1.0) - printed(1 - h, 1.0)) / (2 * h) - 1.0) < 1e-6


def test_nodality():
    """DOF_i(S_k) = delta_ik: value, d/dx, d/dy at the four nodes, for a non-square element."""
    l, w = 0.5, 0.2
    rows = []
    for xi, eta in shape.NODES:
        t = shape.tabulate(np.array([xi]), np.array([eta]), l, w)
        rows += [t[""][0, 0], t["x"][0, 0], t["y"][0, 0]]
    assert np.abs(np.array(rows) - np.eye(12)).max() < 1e-13
    assert shape.DOFNAMES[:3] == ("u", "u,x", "u,y")


def test_partition_of_unity_and_linear_reproduction():
    l, w = 0.4, 0.1
    t = shape.tabulate(XI, ETA, l, w)
    value_dofs = slice(0, 12, 3)
    assert np.abs(t[""][0][:, value_dofs].sum(1) - 1).max() < 1e-14
    # x = sum_k S_val x_k + S_x * 1: the coordinate itself
    x_nodes = shape.NODES[:, 0] * l
    q = np.zeros(12)
    q[0::3], q[1::3] = x_nodes, 1.0
    assert np.abs(t[""][0] @ q - XI * l).max() < 1e-14


@pytest.mark.parametrize("a,b", [tuple(m) for m in shape.MONOMIALS])
def test_reproduces_the_adini_span(a, b):
    """Each monomial x^a y^b of P3 + {x^3 y, x y^3} is reproduced exactly from its nodal DOFs."""
    l, w = 0.7, 0.3
    f = lambda x, y: x**a * y**b  # noqa: E731
    fx = lambda x, y: a * x ** max(a - 1, 0) * y**b  # noqa: E731
    fy = lambda x, y: b * x**a * y ** max(b - 1, 0)  # noqa: E731
    x0, y0 = 0.2, -0.1
    q = []
    for xi, eta in shape.NODES:
        x, y = x0 + xi * l, y0 + eta * w
        q += [f(x, y), fx(x, y), fy(x, y)]
    t = shape.tabulate(XI, ETA, l, w)
    x, y = x0 + XI * l, y0 + ETA * w
    assert np.abs(t[""][0] @ q - f(x, y)).max() < 1e-13
    assert np.abs(t["x"][0] @ q - fx(x, y)).max() < 1e-12


def test_derivatives_against_finite_differences():
    l, w, h = 0.3, 0.2, 1e-5
    t = shape.tabulate(XI, ETA, l, w)
    val = lambda xi, eta: shape.tabulate(xi, eta, l, w)[""][0]  # noqa: E731
    dx = (val(XI + h, ETA) - val(XI - h, ETA)) / (2 * h * l)
    dy = (val(XI, ETA + h) - val(XI, ETA - h)) / (2 * h * w)
    dxx = (val(XI + h, ETA) - 2 * val(XI, ETA) + val(XI - h, ETA)) / (h * l) ** 2
    dyy = (val(XI, ETA + h) - 2 * val(XI, ETA) + val(XI, ETA - h)) / (h * w) ** 2
    dxy = (val(XI + h, ETA + h) - val(XI + h, ETA - h) - val(XI - h, ETA + h) + val(XI - h, ETA - h)) / (4 * h * h * l * w)
    assert np.abs(dx - t["x"][0]).max() < 1e-8
    assert np.abs(dy - t["y"][0]).max() < 1e-8
    assert np.abs(dxx - t["xx"][0]).max() < 1e-3
    assert np.abs(dyy - t["yy"][0]).max() < 1e-3
    assert np.abs(dxy - t["xy"][0]).max() < 1e-3


def test_gauss_rule_integrates_degree_2n_minus_1():
    for n in (1, 3, 5):
        x, wts = shape.gauss_legendre_01(n)
        assert abs(wts @ x ** (2 * n - 1) - 1.0 / (2 * n)) < 1e-14
    with pytest.raises(ValueError, match="quadrature"):
        shape.gauss_legendre_01(0)
