"""The plate problem in dolfinx: compiled forms, per-element data, and the DOF map P.

dolfinx holds the element-local Adini coordinates (a discontinuous space, formulation.fenicsx.ufl_plate)
and the sensor voltages per cell.  The unknowns are numbered as in the direct back end's System:
the free physical coordinates q (9 * node + 3 * kind + component, kind r, r_x, r_y), then one
voltage per sensor electrode.  A sparse matrix P maps unknowns to dolfinx DOFs,

    x_dolfinx = P u + x_fixed,    R_u = P^T R_dolfinx - lam F,    K_u = P^T K_dolfinx P,

P holding the paper's Boolean assembly with the slope scaling (1, l, w) and the electrode ties
(a patch electrode is one column over all its cells); supports are the columns left out, their
reference values in x_fixed.  The column layout is PETSc's default split of the same numbering,
so a parallel run solves literally the serial system.
"""

from __future__ import annotations

import time

import numpy as np
import ufl
from dolfinx import fem
from mpi4py import MPI
from petsc4py import PETSc

from formulation.fenicsx import fem_compat as fc
from formulation.fenicsx import ufl_plate as up
from formulation.fenicsx.mesh import plate_mesh


def unknown_numbering(model, reduced=True):
    """Column of every coordinate q (-1 = fixed) and the number of free ones: the direct System's order."""
    free = np.ones(model.num_q, dtype=bool)
    if reduced:
        free[model.fixed] = False
    col = -np.ones(model.num_q, dtype=np.int64)
    col[free] = np.arange(free.sum())
    return col, int(free.sum())


def fill_plate_data(data, model, element_of):
    """Copy the direct model's per-element arrays into the DG0 functions (cell c <- element element_of[c])."""
    arrays = {"A": model.A, "B": model.B, "D": model.D, "n_act": model.n_act, "m_act": model.m_act,
              "w_act": model.w_act, "cs": model.cs, "zs": model.zs, "ks": model.ks}
    for name, func in data.functions().items():
        V = func.function_space
        vals = np.asarray(arrays[name])[element_of]
        vals = vals.reshape(len(vals), int(np.prod(vals.shape[1:])))
        bs = V.dofmap.index_map_bs
        block = np.zeros((len(element_of), bs))
        block[:, : vals.shape[1]] = vals  # sensor slots beyond S stay zero (no sensor)
        dofs = np.array([V.dofmap.cell_dofs(c)[0] for c in range(len(element_of))], dtype=np.int64)
        func.x.array[(bs * dofs[:, None] + np.arange(bs)).ravel()] = block.ravel()
        func.x.scatter_forward()


def cell_dof_table(space, num_cells):
    """(cells, n) local DOFs of every cell in a (sub)space, parent numbering (the subspace is made once:
    dolfinx builds a new sub-dofmap on every ``V.sub(i)`` call, seconds per thousand cells)."""
    if num_cells == 0:
        return np.zeros((0, 0), dtype=np.int64)
    return np.array([fc.cell_dofs(space, c) for c in range(num_cells)], dtype=np.int64)


def dof_map_entries(V, model, element_of, col_q, nf, slots):
    """Rows (local dolfinx DOFs), columns (unknowns; -1 = fixed coordinate), values and q index of P."""
    mesh = model.mesh
    S = model.cs.shape[1]
    C = len(element_of)
    if C == 0:  # a rank without cells
        return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0), np.zeros(0, np.int64)
    nodes = mesh.elements[element_of][:, list(up.BASIX_TO_PAPER)]  # (C, 4)
    ones = np.ones(C)
    # local DOF 3 v + kind of each component's sub-space: scale (1, l, w) of kind r, r_x, r_y
    scale = np.tile(np.column_stack([ones, mesh.l[element_of], mesh.w[element_of]]), (1, 4))  # (C, 12)
    rows, cols, vals, qidx = [], [], [], []
    for i in range(3):
        q = (9 * nodes[:, :, None] + 3 * np.arange(3)[None, None, :] + i).reshape(C, 12)
        rows.append(cell_dof_table(V.sub(0).sub(i), C).ravel())
        cols.append(col_q[q].ravel())
        vals.append(scale.ravel())
        qidx.append(q.ravel())
    if min(S, slots):
        sensor = cell_dof_table(V.sub(1), C)  # the slots of a cell, in order
        for j in range(min(S, slots)):
            k = model.sensor_dof[element_of, j]
            has = k >= 0
            rows.append(sensor[has, j])
            cols.append(nf + k[has])
            vals.append(np.ones(int(has.sum())))
            qidx.append(-np.ones(int(has.sum()), dtype=np.int64))
    return (np.concatenate(rows).astype(np.int64), np.concatenate(cols).astype(np.int64), np.concatenate(vals),
            np.concatenate(qidx).astype(np.int64))


def petsc_aij(comm, rows, cols, vals, n_local_rows, n_cols):
    """A distributed AIJ matrix with at most one entry per row (rows local, columns global)."""
    order = np.argsort(rows, kind="stable")
    rows, cols, vals = rows[order], cols[order], vals[order]
    indptr = np.searchsorted(rows, np.arange(n_local_rows + 1)).astype(PETSc.IntType)
    P = PETSc.Mat().createAIJ(size=((n_local_rows, PETSc.DETERMINE), (PETSc.DECIDE, n_cols)),
                              csr=(indptr, cols.astype(PETSc.IntType), vals.astype(PETSc.ScalarType)), comm=comm)
    P.assemble()
    return P


class PlateProblem:
    """One scene's discrete problem in dolfinx, in the direct back end's unknown numbering.

    Uses the model's per-element laminate, actuator and sensor data, supports and loads, not its
    Gauss-point basis (UFL tabulates its own; the reference plate is flat, so n0 = e_z).
    """

    def __init__(self, model, comm=None, reduced=True, jit_options=None):
        self.model = model
        self.comm = comm or MPI.COMM_WORLD
        self.jit_options = dict(jit_options or {})
        self.timing = {"jit": 0.0, "assembly": 0.0}
        self.jit_seconds = {}  # per compiled form
        self.dmesh, self.element_of = plate_mesh(self.comm, model.mesh)
        self.cells_per_rank = self.comm.allgather(len(self.element_of))
        self.slots = max(1, model.cs.shape[1])
        self.V = fc.function_space(self.dmesh, up.plate_element(self.slots))
        imap = self.V.dofmap.index_map
        if imap.num_ghosts or self.V.dofmap.index_map_bs != 1:
            raise RuntimeError("fenicsx: expected a ghost-free discontinuous space with block size 1")
        self.n_local = imap.size_local
        self.u = fem.Function(self.V, name="coordinates")
        self.data = up.plate_data(self.dmesh, self.slots)
        fill_plate_data(self.data, model, self.element_of)
        self.n_gauss = model.quadrature
        self.Pi = up.internal_potential(self.u, self.data, model.form, self.n_gauss, self.slots)
        R, K = up.residual_and_tangent(self.Pi, self.u)
        self.R_form = self._compile(R, "residual")
        self.K_form = self._compile(K, "tangent")
        self._Pi_form = None
        self._build_map(reduced)
        self._b = fem.petsc.create_vector(self.R_form)
        self._A = fem.petsc.create_matrix(self.K_form)
        self._x = self.P.createVecLeft()

    # ------------------------------------------------------------------ set-up
    def _compile(self, ufl_form, name):
        form, seconds = fc.compile_form(ufl_form, self.jit_options)
        self.timing["jit"] += seconds
        self.jit_seconds[name] = seconds
        return form

    def _build_map(self, reduced):
        model = self.model
        col_q, self.nf = unknown_numbering(model, reduced)
        self.size = self.nf + model.num_phi
        rows, cols, vals, qidx = dof_map_entries(self.V, model, self.element_of, col_q, self.nf, self.slots)
        start = self.V.dofmap.index_map.local_range[0]
        free = cols >= 0
        self.P = petsc_aij(self.comm, rows[free], cols[free], vals[free], self.n_local, self.size)
        # supports: x_fixed = (scale * reference coordinate) on the rows of fixed coordinates
        self.x_fixed = self.P.createVecLeft()
        self.x_fixed.setValues((start + rows[~free]).astype(PETSc.IntType), vals[~free] * model.q0[qidx[~free]])
        self.x_fixed.assemble()
        self.f = self.P.createVecRight()
        lo, hi = self.f.getOwnershipRange()
        f_full = np.concatenate([model.f_ext[col_q >= 0], np.zeros(model.num_phi)])
        self.f.setArray(f_full[lo:hi])
        self.u0 = self.P.createVecRight()
        self.u0.setArray(np.concatenate([model.q0[col_q >= 0], np.zeros(model.num_phi)])[lo:hi])
        self.work_fixed = float(model.f_ext[col_q < 0] @ model.q0[col_q < 0])  # F.q of the fixed coordinates

    # ------------------------------------------------------------------ state and assembly
    def initial(self):
        """The reference configuration with zero sensor voltages (a new vector)."""
        return self.u0.copy()

    def set_state(self, u, lam=None):
        """Load u (unknowns) into the dolfinx function and lam (when given) into the Constant."""
        self.P.mult(u, self._x)
        self._x.axpy(1.0, self.x_fixed)
        self.u.x.array[: self.n_local] = self._x.getArray(readonly=True)
        self.u.x.scatter_forward()
        if lam is not None:
            self.data.lam.value = lam

    def residual(self, u, lam, out):
        """out = dPi/du at (u, lam)."""
        t0 = time.perf_counter()
        self.set_state(u, lam)
        with self._b.localForm() as loc:
            loc.set(0.0)
        fem.petsc.assemble_vector(self._b, self.R_form)
        self._b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        self.P.multTranspose(self._b, out)
        out.axpy(-lam, self.f)
        self.timing["assembly"] += time.perf_counter() - t0
        return out

    def tangent(self, u, lam, out=None):
        """d2Pi/du2 at (u, lam) as P^T K P; reuses out's structure when given."""
        t0 = time.perf_counter()
        self.set_state(u, lam)
        self._A.zeroEntries()
        fem.petsc.assemble_matrix(self._A, self.K_form)
        self._A.assemble()
        out = self._A.PtAP(self.P, out) if out is not None else self._A.PtAP(self.P)
        self.timing["assembly"] += time.perf_counter() - t0
        return out

    def new_residual_vector(self):
        return self.P.createVecRight()

    @property
    def q_mask(self):
        """True on this rank's coordinate unknowns (the Vec's local part), False on its sensor voltages."""
        lo, hi = self.f.getOwnershipRange()
        return np.arange(lo, hi) < self.nf

    def energy(self, u, lam):
        """Pi(u, lam), the total potential (its form is compiled on first use)."""
        if self._Pi_form is None:
            self._Pi_form = self._compile(self.Pi, "energy")
        self.set_state(u, lam)
        internal = self.comm.allreduce(fem.assemble_scalar(self._Pi_form), op=MPI.SUM)
        return internal - lam * (self.f.dot(u) + self.work_fixed)

    # ------------------------------------------------------------------ post-processing
    def gather(self, vec):
        """The whole of a distributed unknown vector, on every rank."""
        return np.concatenate(self.comm.allgather(vec.getArray(readonly=True).copy()))

    def voltages(self, u):
        """Sensor electrode voltages (direct numbering)."""
        return self.gather(u)[self.nf:]

    def point_displacements(self, u, points):
        """r - X at plate points, each from the first element containing it (as the direct back end)."""
        self.set_state(u)
        return self.eval_points(self.u.sub(0).collapse(), points)  # Function.eval does not take mixed functions

    def eval_points(self, r, points):
        """r(X) - X at plate points from a position Function r, gathered over the ranks."""
        out = np.zeros((len(points), 3))
        for k, at in enumerate(points):
            e, _, _ = self.model.mesh.locate(at)
            local = np.flatnonzero(self.element_of == e)
            if len(local):
                x = np.array([[at[0], at[1], 0.0]])
                out[k] = r.eval(x, local[:1].astype(np.int32)) - x[0]
        return self.comm.allreduce(out, op=MPI.SUM)

    def displacement_p1(self):
        """The current displacement r - X interpolated into P1 Lagrange (R^3)."""
        V1 = fc.function_space(self.dmesh, fc.standard_element("Lagrange", 1, (3,)))
        X = ufl.SpatialCoordinate(self.dmesh)
        r, _ = up.position(self.u)
        t0 = time.perf_counter()
        expr = fc.expression_at(r - ufl.as_vector([X[0], X[1], 0.0]), fc.interpolation_points(V1), self.jit_options)
        self.jit_seconds["displacement"] = time.perf_counter() - t0
        self.timing["jit"] += self.jit_seconds["displacement"]
        disp = fem.Function(V1, name="displacement")
        disp.interpolate(expr)
        return disp

    def sensor_fields(self):
        """Current sensor voltage of each slot as DG0 cell functions (0 where a cell has no sensor)."""
        V0 = fc.function_space(self.dmesh, fc.standard_element("DG", 0))
        C = len(self.element_of)
        sensor, dst0 = cell_dof_table(self.V.sub(1), C), cell_dof_table(V0, C)
        out = []
        for j in range(self.slots):
            f = fem.Function(V0, name="sensor_voltage" + (f"_{j}" if j else ""))
            if len(self.element_of):
                src, dst = sensor[:, j], dst0[:, 0]
                f.x.array[dst] = self.u.x.array[src]
            out.append(f)
        return out
