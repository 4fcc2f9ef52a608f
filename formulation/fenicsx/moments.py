"""Dead moments of the FEniCSx back end ([[loads.line]] and [[loads.point]] ``moment``): the potential in UFL.

A dead moment vector M = (mx, my, 0) does the work |M| theta, theta the rotation of a node's director
n = r_x x r_y about M's axis a = M / |M| (formulation.physics.scene.MOMENT_SIGN):

    V = -lam sum_nodes |M_k| theta(r_x, r_y),   theta = atan2(n.b, n.e_z),   b = a x e_z

A point moment acts at its vertex; a line moment per length is lumped to the vertices of the edge in its span,
half of each facet's length to each of its ends (the trapezoid rule along the edge; the Adini cell's normal slope
along a facet depends on the vertices off it).  theta, its gradient and its Hessian with respect to the node's
r_x, r_y are UFL's (``ufl.diff`` of the slopes as variables): one compiled expression, evaluated at the vertex as
a corner of a cell holding it (there r_x and r_y are the vertex's own unknowns), added to the residual and the
tangent of the unknowns.  atan2 jumps by 2 pi at n.e_z < 0, n.b = 0, its derivatives do not: theta is taken on the
branch nearest the last converged state's (:meth:`NodalMoments.accept`), so the potential stays continuous
through a full turn.
"""

from __future__ import annotations

import numpy as np
import ufl
from dolfinx import fem
from mpi4py import MPI
from petsc4py import PETSc

from formulation.fenicsx import dofs as dx
from formulation.fenicsx import fem_compat as fc
from formulation.fenicsx import ufl_plate as up
from formulation.physics.dofnames import kind_names, nodal_dofs

#: the reference vertices of a dolfinx quadrilateral, in its local vertex order
QUAD_VERTICES = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
SLOPES = kind_names("r_x", "r_y")


def director_angle(r_x, r_y, b):
    """theta = atan2(n.b, n.e_z), n = r_x x r_y: the director's rotation about the in-plane axis a (b = a x e_z)."""
    n = ufl.cross(r_x, r_y)
    return fc.atan2(ufl.dot(n, b), n[2])


def angle_expression(u, b):
    """[theta, d theta / d(r_x, r_y) (6), d2 theta / d(r_x, r_y)^2 (36)] of the field u as one UFL vector."""
    r, _ = up.position(u)
    slopes = [ufl.variable(r.dx(0)), ufl.variable(r.dx(1))]
    theta = director_angle(*slopes, b)
    grad = [ufl.diff(theta, s) for s in slopes]
    hess = [[ufl.diff(g, s) for s in slopes] for g in grad]
    return ufl.as_vector([theta] + [g[i] for g in grad for i in range(3)]
                         + [hess[p][q][i, j] for p in range(2) for i in range(3) for q in range(2) for j in range(3)])


def _edge_weights(coords, span):
    """The trapezoid weights of the points ``coords`` (sorted) along an edge for the span: half of each segment's
    length inside the span to each of its ends."""
    w = np.zeros(len(coords))
    for k in range(len(coords) - 1):
        mid = 0.5 * (coords[k] + coords[k + 1])
        if span[0] < mid < span[1]:
            half = 0.5 * (coords[k + 1] - coords[k])
            w[k] += half
            w[k + 1] += half
    return w


def nodal_moments(problem):
    """{owned vertex block: moment (3,) at full load}: point moments at their vertex, line moments lumped to the
    edge's vertices (every rank sees the whole edge's vertex coordinates, so the weights need no ghosts)."""
    scene, out = problem.scene, {}
    coords = problem.V9.tabulate_dof_coordinates()[:, :2]

    def add(block, m):
        out[int(block)] = out.get(int(block), np.zeros(3)) + np.array([m[0], m[1], 0.0])

    for ld in scene.point_loads:
        if ld.moment is not None:
            for block in dx.support_blocks(scene, problem.dmesh, problem.V9, problem.layout, at=ld.at):
                add(block, ld.moment)
    for ld in scene.line_loads:
        if ld.moment is None:
            continue
        blocks = dx.support_blocks(scene, problem.dmesh, problem.V9, problem.layout, edge=ld.edge)
        axis = 1 if ld.edge.startswith("x") else 0
        along = np.unique(np.concatenate(problem.comm.allgather(coords[blocks, axis])))
        weights = _edge_weights(along, ld.span)
        for block in blocks:
            k = int(np.argmin(np.abs(along - coords[block, axis])))
            add(block, weights[k] * np.asarray(ld.moment))
    return out


class NodalMoments:
    """The dead moments at this rank's vertices: their cells, corners, |M| and axes, and the compiled angle
    expression; :meth:`add` puts -lam |M| theta into the potential, the residual and the tangent."""

    def __init__(self, problem):
        self.problem = problem
        moments = nodal_moments(problem)
        self.blocks = np.array(sorted(moments), dtype=np.int64)
        M = np.array([moments[k] for k in self.blocks]).reshape(-1, 3)
        self.weight = np.linalg.norm(M, axis=1)
        self.b = np.cross(M / np.where(self.weight > 0, self.weight, 1.0)[:, None], [0.0, 0.0, 1.0])
        table = dx.block_table(problem.V9, problem.mesh.num_owned)
        self.cells = np.array([np.flatnonzero((table == k).any(axis=1))[0] for k in self.blocks], dtype=np.int32)
        self.corners = np.array([int(np.flatnonzero(table[c] == k)[0]) for c, k in zip(self.cells, self.blocks, strict=True)])
        self.local = nodal_dofs(self.blocks, SLOPES).reshape(-1, 6)  # the slope unknowns, this rank's numbering
        self.axis = fem.Constant(problem.dmesh, PETSc.ScalarType((0.0, 0.0, 0.0)))
        self.expr = fc.expression_at(angle_expression(problem.u, self.axis), QUAD_VERTICES, problem.jit_options,
                                     notice=problem.compile_notice("moment"))
        self.reset()

    def reset(self):
        """The reference state's angles (0): the start of a static solve."""
        self.theta_ref = np.zeros(len(self.blocks))

    def _values(self):
        """(theta on the branch nearest theta_ref, gradients (K, 6), Hessians (K, 6, 6)) at the problem's state."""
        theta, grad, hess = np.zeros(len(self.blocks)), np.zeros((len(self.blocks), 6)), np.zeros((len(self.blocks), 6, 6))
        for k, (c, corner) in enumerate(zip(self.cells, self.corners, strict=True)):
            self.axis.value[:] = self.b[k]
            row = fc.eval_expression(self.expr, self.problem.dmesh, [c]).reshape(len(QUAD_VERTICES), -1)[corner]
            theta[k], grad[k], hess[k] = row[0], row[1:7], row[7:].reshape(6, 6)
        theta = self.theta_ref + np.remainder(theta - self.theta_ref + np.pi, 2.0 * np.pi) - np.pi
        return theta, grad, hess

    def accept(self):
        """Keep the angles of the problem's (converged) state as the branch of the next ones."""
        if len(self.blocks):
            self.theta_ref = self._values()[0]

    def add(self, lam, residual=None, tangent=None):
        """-lam sum |M| theta at the problem's state (summed over the ranks); its gradient added to ``residual``
        (this rank's array) and its Hessian to ``tangent`` (a PETSc matrix on the unknowns, assembled after)."""
        energy = 0.0
        if len(self.blocks):
            theta, grad, hess = self._values()
            w = -lam * self.weight
            energy = float(w @ theta)
            if residual is not None:
                np.add.at(residual, self.local, w[:, None] * grad)
            if tangent is not None:
                rows = (self.local + self.problem.layout.offset).astype(PETSc.IntType)
                for k in range(len(self.blocks)):
                    tangent.setValues(rows[k], rows[k], w[k] * hess[k], addv=PETSc.InsertMode.ADD_VALUES)
        if tangent is not None:
            tangent.assemble()
        return self.problem.comm.allreduce(energy, op=MPI.SUM)
