"""Dead moments of the direct back end ([[loads.line]] and [[loads.point]] ``moment``; its own code, the FEniCSx
back end writes the same potential in UFL in formulation/fenicsx/moments.py).

A dead moment vector M = (mx, my, 0) does the work |M| theta, theta the rotation of the director n = r_x x r_y
about M's axis a = M / |M| (formulation.physics.scene.MOMENT_SIGN):

    theta = atan2(s, c),   s = n.b,  c = n.e_z,  b = a x e_z,       V = -lam |M| theta

(exact for a rotation about a: n = cos(phi) e_z + sin(phi) b gives theta = phi).  atan2's value jumps by 2 pi at
c < 0, s = 0, its derivatives do not: theta is taken on the branch nearest the last converged state's (a static
solve accepts each load step's angles), so the potential stays continuous through a full turn.

The director is a node's: a point moment acts at its node, a line moment per length is lumped to the nodes of
the element sides in its span (half of each side's moment to each end: the trapezoid rule along the edge; the
element's own normal slope along a side depends on the nodes off it, which would load them).  At an element
corner r_x, r_y are the node's own coordinates.  With dn = dr_x x r_y + r_x x dr_y,
r_x = sum_a N_a,x q_a, r_y = sum_a N_a,y q_a:

    d theta = t.dn,   t = theta_s b + theta_c e_z = (c b - s e_z) / (s^2 + c^2)
    d2 theta = dn[v].T dn[w] + t.(v_x x w_y + w_x x v_y),   T = dt/dn = theta_ss b b + theta_sc (b e_z + e_z b) + theta_cc e_z e_z
    theta_ss = -theta_cc = -2 s c / rho^4,   theta_sc = (s^2 - c^2) / rho^4,   rho^2 = s^2 + c^2

Moments at the same node add as vectors before theta is taken.
"""

from __future__ import annotations

import numpy as np

from formulation.physics import shape
from verification.direct.loads import _SIDES, node_at, skew

E_Z = np.array([0.0, 0.0, 1.0])


def angle_kernel(rx, ry, b, Nx, Ny):
    """theta (K,), d theta / dq (K, A, 3) and d2 theta / dq2 (K, A, 3, A, 3) at K points with slopes rx, ry (K, 3),
    in-plane axes b (K, 3), and the x, y derivatives (K, A) of the A shape functions there."""
    n = np.cross(rx, ry)
    s, c = np.einsum("ki,ki->k", n, b), n[:, 2]
    rho2 = s * s + c * c
    theta = np.arctan2(s, c)
    t = (c[:, None] * b - s[:, None] * E_Z) / rho2[:, None]
    # dn/dq_a = -N_a,x [r_y]x + N_a,y [r_x]x   (dr_x x r_y = -r_y x dr_x)
    Sx, Sy = skew(rx), skew(ry)
    J = -Nx[:, :, None, None] * Sy[:, None] + Ny[:, :, None, None] * Sx[:, None]  # (K, A, 3 n, 3 q)
    grad = np.einsum("kaij,ki->kaj", J, t)
    tss, tsc = -2.0 * s * c / rho2**2, (s * s - c * c) / rho2**2
    ez = np.broadcast_to(E_Z, b.shape)
    T = (tss[:, None, None] * (np.einsum("ki,kj->kij", b, b) - np.einsum("ki,kj->kij", ez, ez))
         + tsc[:, None, None] * (np.einsum("ki,kj->kij", b, ez) + np.einsum("ki,kj->kij", ez, b)))
    hess = np.einsum("kaip,kij,kbjq->kapbq", J, T, J)
    # t.(v_x x w_y + w_x x v_y) = -(N_a,x N_b,y - N_b,x N_a,y) v.[t]x w
    cross = Nx[:, :, None] * Ny[:, None, :] - Ny[:, :, None] * Nx[:, None, :]  # (K, A, B)
    hess -= np.einsum("kab,kpq->kapbq", cross, skew(t))
    return theta, grad, hess


def _side_nodes(mesh, e, edge):
    """The two nodes of element e's side on a plate edge (the paper's node order 1-2-3-4: (0,0), (1,0), (1,1), (0,1))."""
    corners = {"x=0": (0, 3), "x=L": (1, 2), "y=0": (0, 1), "y=W": (3, 2)}[edge]
    return [int(mesh.elements[e][c]) for c in corners]


def nodal_moments(scene, mesh):
    """{node: moment (3,) at full load}: each [[loads.point]] moment at its node, and each [[loads.line]] moment per
    length lumped to the nodes of the element sides in its span (half a side's length to each end: the
    trapezoid rule of the nodal rotations along the edge); moments at one node add as vectors."""
    out = {}

    def add(node, m):
        out[node] = out.get(node, np.zeros(3)) + np.array([m[0], m[1], 0.0])

    for ld in scene.point_loads:
        if ld.moment is not None:
            add(node_at(mesh, ld.at), ld.moment)
    tol = 1e-9 * max(scene.length, scene.width)
    for ld in scene.line_loads:
        if ld.moment is None:
            continue
        fixed, value = _SIDES[ld.edge]
        along_y = fixed == "xi"
        lo, size = (mesh.origin[:, 1], mesh.w) if along_y else (mesh.origin[:, 0], mesh.l)
        on = mesh.origin[:, 0] + value * mesh.l if along_y else mesh.origin[:, 1] + value * mesh.w
        target = 0.0 if ld.edge.endswith("0") else (scene.length if along_y else scene.width)
        mid = lo + 0.5 * size
        for e in np.flatnonzero((np.abs(on - target) <= tol) & (mid > ld.span[0]) & (mid < ld.span[1])):
            for node in _side_nodes(mesh, e, ld.edge):
                add(node, 0.5 * size[e] * np.asarray(ld.moment))
    return out


class Moments:
    """The moment nodes of a model, each at a corner of an element holding it (there N_a,x and N_a,y pick the node's
    own r_x and r_y): element, corner, |M| and the axis b = a x e_z, built once; :meth:`kernels` evaluates the
    potential, its gradient and Hessian per element."""

    def __init__(self, scene, model):
        mesh = model.mesh
        moments = nodal_moments(scene, mesh)
        self.count = len(moments)
        if not moments:
            return
        nodes = np.array(sorted(moments), dtype=np.int64)
        M = np.array([moments[k] for k in nodes])
        self.element = np.array([np.flatnonzero((mesh.elements == k).any(axis=1))[0] for k in nodes], dtype=np.int64)
        corner = [int(np.flatnonzero(mesh.elements[e] == k)[0]) for e, k in zip(self.element, nodes, strict=True)]
        self.weight = np.linalg.norm(M, axis=1)
        self.b = np.cross(M / np.where(self.weight > 0, self.weight, 1.0)[:, None], E_Z)
        tabs = [shape.tabulate(shape.NODES[c, :1], shape.NODES[c, 1:], mesh.l[e:e + 1], mesh.w[e:e + 1])
                for e, c in zip(self.element, corner, strict=True)]
        self.Nx, self.Ny = (np.array([t[d][0, 0] for t in tabs]) for d in ("x", "y"))  # (K, 12) at each node
        self.reset()

    def reset(self):
        """The reference state's angles (0): the start of a static solve."""
        self.theta_ref = np.zeros(self.count)

    def _slopes(self, qe):
        q = qe[self.element]  # (K, 12, 3)
        return np.einsum("ka,kai->ki", self.Nx, q), np.einsum("ka,kai->ki", self.Ny, q)

    def _unwrapped(self, theta):
        """theta on the branch nearest the last accepted angles (the potential stays continuous through theta = pi)."""
        return self.theta_ref + np.remainder(theta - self.theta_ref + np.pi, 2.0 * np.pi) - np.pi

    def accept(self, qe):
        """Keep the angles of a converged state as the branch of the next ones (rotations beyond pi, a full ring)."""
        if self.count:
            n = np.cross(*self._slopes(qe))
            self.theta_ref = self._unwrapped(np.arctan2(np.einsum("ki,ki->k", n, self.b), n[:, 2]))

    def kernels(self, qe, lam, E):
        """(energy (E,), force (E, 36), tangent (E, 36, 36)) of -lam |M| theta per element at coordinates qe (E, 12, 3)."""
        energy, f, K = np.zeros(E), np.zeros((E, 36)), np.zeros((E, 36, 36))
        if not self.count:
            return energy, f, K
        theta, grad, hess = angle_kernel(*self._slopes(qe), self.b, self.Nx, self.Ny)
        w = -lam * self.weight
        np.add.at(energy, self.element, w * self._unwrapped(theta))
        np.add.at(f, self.element, (w[:, None, None] * grad).reshape(-1, 36))
        np.add.at(K, self.element, (w[:, None, None, None, None] * hess).reshape(-1, 36, 36))
        return energy, f, K
