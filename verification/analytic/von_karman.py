"""Von Karman square plates by finite differences: an independent reference for the large-deflection plate and the
classical buckling coefficients of clamped and simply supported plates (written for the supports; it shares nothing
with the ANCF back ends).

Plate equations (Timoshenko & Woinowsky-Krieger, sec. 96; isotropic, thickness h, D = E h^3 / (12 (1 - nu^2))):
the total potential of the displacements (u, v, w) of the mid-plane

    Pi = int 1/2 eps.A eps + 1/2 D (lap w)^2 - q w dA,   eps = (u_x + w_x^2 / 2, v_y + w_y^2 / 2, u_y + v_x + w_x w_y),
    A = E h / (1 - nu^2) [[1, nu, 0], [nu, 1, 0], [0, 0, (1 - nu) / 2]],

with u = v = w = 0 on the edges (immovable) and w_n = 0 (clamped) or w_nn = 0 (simply supported).  The
Gaussian-curvature part of the bending energy, -(1 - nu) D (w_xx w_yy - w_xy^2), integrates to zero on a
rectangle with w = 0 on its edges, so (lap w)^2 is the whole bending energy for both supports.  The equations are
invariant under x -> x / a, w -> w / h, (u, v) -> (u, v) a / h^2, so w / h at the centre depends only on
Q = q a^4 / (E h^4) and nu: the plate is solved with a = h = E = 1.

Discretisation of the quarter [0, 1/2]^2 (symmetry: u odd in x - 1/2 and v in y - 1/2, w even), M cells of side
d = 1 / (2 M) per side:

- bending: lap w at every node by the five-point stencil, a ghost node beyond each edge (w_-1 = w_1 on a clamped
  edge, -w_1 on a simply supported one, the mirror node on a symmetry line), summed with trapezoid weights:
  its stationarity is the 13-point biharmonic with the classical ghost-node edge conditions;
- membrane: u, v, w bilinear on each cell, eps at the 2 x 2 Gauss points;
- load: the trapezoid rule.

All three are second order in d, and Newton's method with the exact Hessian (sparse; the load ramped in steps)
solves the discrete equations.  Buckling (``buckling_coefficient``): the linearised problem about a uniform
membrane state N_x = -k_x N, N_y = -k_y N, D lap^2 w = N (k_x w_xx + k_y w_yy) on the whole plate (no symmetry
assumed), its lowest N as k = N b^2 / (pi^2 D) (Timoshenko & Gere, *Theory of elastic stability* (1961), sec. 9.9
and 9.12: clamped square 10.07 uniaxial), the same ghost nodes.

``richardson``: the limit and observed order of values on M, 2 M, 4 M cells.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

#: the ghost-node factor of w beyond an edge: w_-1 = GHOST[support] w_1
GHOST = {"clamped": 1.0, "simply": -1.0}

#: w / h at the centre of the immovable square plate (nu = 0.3) under Q = q a^4 / (E h^4) = 300, the Richardson
#: limit of centre_deflection(300, M, support, steps=3) on M = 32, 64, 128 cells per half side (computed once,
#: 190 s at M = 128): clamped 1.6490256, 1.6469833, 1.6464686 (observed order 1.99, to ~1e-6), simply
#: supported 1.8961335, 1.8958944, 1.8958346 (order 2.00).  The linear plate would deflect 4.1 h and 13.3 h.
CENTRE_Q300 = {"clamped": 1.6462960, "simply": 1.8958147}


def _line_laplacian(n, d, low, high):
    """The second difference on the nodes 0..n of a line (n + 1 nodes, spacing d) with ghost factors low and high
    beyond its ends (w_-1 = low w_1, w_n+1 = high w_n-1): (n + 1, n + 1) sparse."""
    main, off = -2.0 * np.ones(n + 1), np.ones(n)
    T = sp.diags([off, main, off], [-1, 0, 1], format="lil")
    T[0, 1] += low
    T[n, n - 1] += high
    return T.tocsr() / d**2


def _trapezoid(n, ends=(0.5, 0.5)):
    """Trapezoid weights on the nodes 0..n (spacing 1), the end weights given."""
    c = np.ones(n + 1)
    c[0], c[-1] = ends
    return c


class QuarterPlate:
    """The discrete von Karman quarter plate: unknowns, operators, potential, gradient and Hessian."""

    def __init__(self, M, support="clamped", nu=0.3):
        self.M, self.nu, self.d = M, nu, 0.5 / M
        n = M + 1
        self.n = n
        idx = np.arange(n * n).reshape(n, n)  # node (i, j), i along x and j along y, is unknown i n + j
        I, J = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
        edge = (I == 0) | (J == 0)
        # free nodes of each field: u = 0 on the edges and on x = 1/2 (odd), v likewise on y = 1/2, w on the edges
        self.free = {"u": idx[~edge & (I < M)], "v": idx[~edge & (J < M)], "w": idx[~edge]}
        self.sizes = [len(self.free[k]) for k in "uvw"]
        self._lap(support)
        self._gauss()
        self.weight = (np.outer(_trapezoid(M), _trapezoid(M)) * self.d**2).ravel()  # trapezoid weights of the nodes
        self.node_of = idx

    def _lap(self, support):
        """lap_h w at every node (n^2, n^2) with the ghost nodes."""
        g = GHOST[support]
        T = _line_laplacian(self.M, self.d, g, 1.0)  # edge at 0, symmetry at M
        eye = sp.identity(self.n, format="csr")
        # node (i, j) is unknown i n + j: kron(T, I) differences along i (x), kron(I, T) along j (y)
        self.L = (sp.kron(T, eye) + sp.kron(eye, T)).tocsr()

    def _gauss(self):
        """Sparse maps from nodal values to d/dx and d/dy of their bilinear interpolant at the 2 x 2 Gauss points of
        every cell, and the points' weights."""
        M, n, d = self.M, self.n, self.d
        g = 0.5 + np.array([-1.0, 1.0]) / (2.0 * math.sqrt(3.0))  # Gauss points on [0, 1]
        rows, cols, dx, dy = [], [], [], []
        k = 0
        for i in range(M):
            for j in range(M):
                for s in g:
                    for t in g:
                        # the corners and the xi, eta derivatives of their bilinear functions at (s, t)
                        corners = [(i, j, -(1 - t), -(1 - s)), (i + 1, j, 1 - t, -s), (i, j + 1, -t, 1 - s), (i + 1, j + 1, t, s)]
                        for a, b, Nx, Ny in corners:
                            rows.append(k)
                            cols.append(a * n + b)
                            dx.append(Nx / d)
                            dy.append(Ny / d)
                        k += 1
        shape = (k, n * n)
        self.Gx = sp.csr_matrix((dx, (rows, cols)), shape=shape)
        self.Gy = sp.csr_matrix((dy, (rows, cols)), shape=shape)
        self.gauss_weight = np.full(k, d * d / 4.0)

    def fields(self, z):
        """Nodal (u, v, w) (n^2 each) of the unknown vector z."""
        out = []
        start = 0
        for key, size in zip("uvw", self.sizes, strict=True):
            f = np.zeros(self.n * self.n)
            f[self.free[key]] = z[start:start + size]
            out.append(f)
            start += size
        return out

    def _restrict(self, key):
        """(n^2, free nodes of key) sparse: a field from its free values."""
        free = self.free[key]
        return sp.csr_matrix((np.ones(len(free)), (free, np.arange(len(free)))), shape=(self.n * self.n, len(free)))

    def gradient_and_hessian(self, z, q):
        """dPi/dz and d2Pi/dz2 (sparse) of the plate (a = h = E = 1) under the pressure q."""
        nu = self.nu
        u, v, w = self.fields(z)
        Ru, Rv, Rw = (self._restrict(k) for k in "uvw")
        ux, uy, vx, vy = self.Gx @ u, self.Gy @ u, self.Gx @ v, self.Gy @ v
        wx, wy = self.Gx @ w, self.Gy @ w
        eps = np.stack([ux + wx**2 / 2, vy + wy**2 / 2, uy + vx + wx * wy])
        A = np.array([[1.0, nu, 0.0], [nu, 1.0, 0.0], [0.0, 0.0, (1.0 - nu) / 2.0]]) / (1.0 - nu**2)
        N = (A @ eps) * self.gauss_weight  # weighted resultants at the Gauss points
        D = 1.0 / (12.0 * (1.0 - nu**2))
        lap = self.L @ w
        # gradient: membrane by the chain rule through eps, bending D L^T (c lap), load -q c
        Gx, Gy = self.Gx, self.Gy
        gu = Ru.T @ (Gx.T @ N[0] + Gy.T @ N[2])
        gv = Rv.T @ (Gy.T @ N[1] + Gx.T @ N[2])
        gw = Rw.T @ (Gx.T @ (N[0] * wx + N[2] * wy) + Gy.T @ (N[1] * wy + N[2] * wx) + D * (self.L.T @ (self.weight * lap))
                     - q * self.weight)
        # Hessian: J^T (W A) J + the membrane forces' geometric part on w + D L^T c L
        dg = sp.diags
        Jw = [dg(wx) @ Gx, dg(wy) @ Gy, dg(wy) @ Gx + dg(wx) @ Gy]
        J = sp.bmat([[Gx @ Ru, None, Jw[0] @ Rw], [None, Gy @ Rv, Jw[1] @ Rw], [Gy @ Ru, Gx @ Rv, Jw[2] @ Rw]]).tocsr()
        Wg = self.gauss_weight
        WA = sp.bmat([[dg(Wg * A[a, b]) for b in range(3)] for a in range(3)]).tocsr()
        geo = Gx.T @ dg(N[0]) @ Gx + Gy.T @ dg(N[1]) @ Gy + Gx.T @ dg(N[2]) @ Gy + Gy.T @ dg(N[2]) @ Gx
        bend = D * (self.L.T @ dg(self.weight) @ self.L)
        H = J.T @ WA @ J
        H = H + sp.block_diag([sp.csr_matrix((self.sizes[0],) * 2), sp.csr_matrix((self.sizes[1],) * 2),
                               Rw.T @ (geo + bend) @ Rw])
        return np.concatenate([gu, gv, gw]), H.tocsc()

    def centre(self, z):
        """w at the plate's centre (the quarter's corner (1/2, 1/2))."""
        return self.fields(z)[2][self.node_of[self.M, self.M]]


def centre_deflection(Q, M, support="clamped", nu=0.3, steps=20, tol=1e-12):
    """w / h at the centre of the square plate under Q = q a^4 / (E h^4), on M cells per half side (Newton from
    the flat plate, the load in ``steps`` equal steps; each step converged to |dz| <= tol |z|)."""
    plate = QuarterPlate(M, support, nu)
    z = np.zeros(sum(plate.sizes))
    for k in range(1, steps + 1):
        q = Q * k / steps
        for _ in range(50):
            g, H = plate.gradient_and_hessian(z, q)
            # H is symmetric positive definite on the stable path: a symmetric ordering, no pivoting
            dz = spla.splu(H, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True}).solve(-g)
            z += dz
            if np.linalg.norm(dz) <= tol * max(np.linalg.norm(z), 1e-300):
                break
        else:
            raise RuntimeError(f"von Karman Newton did not converge at Q = {q:g} (M = {M})")
    return plate.centre(z)


def richardson(values):
    """(limit, observed order) of values on M, 2 M, 4 M cells: p = log2((v0 - v1) / (v1 - v2))."""
    v0, v1, v2 = values[-3:]
    p = math.log2((v0 - v1) / (v1 - v2))
    return v2 - (v1 - v2) / (2.0**p - 1.0), p


def buckling_coefficient(n, support="clamped", kx=1.0, ky=0.0):
    """k = N b^2 / (pi^2 D) of the lowest buckling load of the square plate (b = 1) under the membrane forces
    N_x = -kx N, N_y = -ky N, on n cells per side (the whole plate): D lap_h^2 w = N (kx w_xx + ky w_yy) with the
    ghost nodes of the support, a generalized symmetric eigenproblem on the interior nodes."""
    d = 1.0 / n
    g = GHOST[support]
    T = _line_laplacian(n, d, g, g)  # nodes 0..n, both ends edges
    inner = np.arange(1, n)
    eye = sp.identity(n + 1, format="csr")
    c = _trapezoid(n)
    weight = np.outer(c, c).ravel() * d * d
    L = (sp.kron(T, eye) + sp.kron(eye, T)).tocsr()
    Dxx, Dyy = sp.kron(T, eye).tocsr(), sp.kron(eye, T).tocsr()
    mask = np.zeros((n + 1, n + 1), dtype=bool)
    mask[np.ix_(inner, inner)] = True
    R = sp.identity((n + 1) ** 2, format="csr")[:, np.flatnonzero(mask.ravel())]
    K = R.T @ L.T @ sp.diags(weight) @ L @ R  # bending (D = 1)
    # geometric: -N int (kx w_x^2 + ky w_y^2) / 2 = N int (kx w w_xx + ky w w_yy) / 2 (w = 0 on the edges)
    G = -(R.T @ sp.diags(weight) @ (kx * Dxx + ky * Dyy) @ R)
    G = (G + G.T) / 2.0
    lam = spla.eigsh(K.tocsc(), k=1, M=G.tocsc(), sigma=0.0, which="LM")[0]
    return float(np.min(lam[lam > 0])) / math.pi**2
