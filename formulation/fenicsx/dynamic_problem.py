"""The dynamic problem of the FEniCSx back end: mass, damping, time-dependent loads, energies and records.

M = P^T M_dolfinx P with M_dolfinx the UFL mass form (formulation.fenicsx.ufl_plate.mass_form, rho_A
per cell from the sections), assembled once; dPi/du and K are the PlateProblem's compiled forms.
The time-dependent data are set per evaluation: the actuator resultants (DG0 n_act, m_act, w_act =
sum over histories of f_h(t) n_h, f_h(t) m_h, f_h(t)^2 w_h, with lam = 1) and the point forces.
The time integration itself is formulation.fenicsx.dynamic.
"""

from __future__ import annotations

import time

import numpy as np
from dolfinx import fem
from mpi4py import MPI
from petsc4py import PETSc

from formulation.fenicsx import fem_compat as fc
from formulation.fenicsx import ufl_plate as up
from formulation.fenicsx.problem import unknown_numbering
from verification.direct.dynamic import Loads


def _cell_index(func, ncells):
    """Indices into func.x.array of each local cell's DG0 block (cell-major, then block)."""
    V = func.function_space
    bs = V.dofmap.index_map_bs
    dofs = np.array([V.dofmap.cell_dofs(c)[0] for c in range(ncells)], dtype=np.int64)
    return (bs * dofs[:, None] + np.arange(bs)).ravel()


class DynamicProblem:
    """A PlateProblem with the mass, damping and time-dependent loads of a dynamic scene."""

    def __init__(self, problem, scene):
        self.problem, self.scene = problem, scene
        model = problem.model
        self.model = model
        self.loads = Loads(scene, model)
        self.comm = problem.comm
        self.nf, self.size = problem.nf, problem.size
        self.col_q, _ = unknown_numbering(model)
        self.lo, self.hi = problem.f.getOwnershipRange()
        # local slices of the coordinates and the voltages
        self.q_local = slice(0, max(0, min(self.hi, self.nf) - self.lo))
        self.phi_local = slice(self.q_local.stop, self.hi - self.lo)
        rows = np.arange(self.lo, self.hi, dtype=PETSc.IntType)
        self.q_rows, self.phi_rows = rows[rows < self.nf], rows[rows >= self.nf]
        self.inertia_free_rows = self.phi_rows  # owned rows without inertia: the voltages
        self.points = [p.at for p in scene.outputs]
        ncells = len(problem.element_of)
        self._act_index = {k: _cell_index(getattr(problem.data, k), ncells) for k in ("n_act", "m_act", "w_act")}
        self.M = self._mass()
        # r as a function of its own (collapsed) space, for point values: collapsed once, not per record
        Vr, self._r_dofs = problem.V.sub(0).collapse()
        self._r = fem.Function(Vr)

    def point_displacements(self, u, points):
        """r - X at plate points, each from the first element containing it (PlateProblem.point_displacements)."""
        p = self.problem
        p.set_state(u)
        self._r.x.array[:] = p.u.x.array[self._r_dofs]
        return p.eval_points(self._r, points)

    # ------------------------------------------------------------------ set-up
    def _mass(self):
        """M = P^T M_dolfinx P (voltage rows and columns zero), the UFL mass form assembled once."""
        p, model = self.problem, self.model
        V0 = fc.function_space(p.dmesh, fc.standard_element("DG", 0))
        rho = fem.Function(V0, name="rho_A")
        per_element = np.array([model.sections[c].mass_per_area for c in model.element_cover], dtype=float)
        rho.x.array[_cell_index(rho, len(p.element_of))] = per_element[p.element_of]
        rho.x.scatter_forward()
        form = p._compile(up.mass_form(p.V, rho, p.n_gauss), "mass")
        t0 = time.perf_counter()
        Md = fem.petsc.assemble_matrix(form)
        Md.assemble()
        M = Md.PtAP(p.P)
        Md.destroy()
        p.timing["assembly"] += time.perf_counter() - t0
        return M

    def damping(self, alpha, beta):
        """C = alpha M + beta K0 (K0 the tangent in the reference state, voltage rows/columns zero); None if 0."""
        if not (alpha or beta):
            return None
        C = self.problem.tangent(self.problem.initial(), 0.0)
        C.zeroRowsColumns(self.phi_rows, diag=0.0)
        C.scale(beta)
        C.axpy(alpha, self.M, structure=PETSc.Mat.Structure.SUBSET_NONZERO_PATTERN)
        return C

    # ------------------------------------------------------------------ loads at time t
    def set_loads(self, t):
        """Actuator resultants (DG0 data, lam = 1) and point forces (the problem's load vector) at time t."""
        p = self.problem
        for name, arr in zip(("n_act", "m_act", "w_act"), self.loads.actuators(t), strict=True):
            func = getattr(p.data, name)
            func.x.array[self._act_index[name]] = np.asarray(arr)[p.element_of].ravel()
            func.x.scatter_forward()
        p.f.setArray(self.force_values(t))

    def force_values(self, t):
        """F(t) in the unknown numbering, this rank's part (zero on the voltages)."""
        F = self.loads.forces(t)
        return np.concatenate([F[self.col_q >= 0], np.zeros(self.model.num_phi)])[self.lo:self.hi]

    def residual(self, u, t, out):
        """out = dPi/du (u; t) - F(t)."""
        self.set_loads(t)
        return self.problem.residual(u, 1.0, out)

    def tangent(self, u, t, out=None):
        self.set_loads(t)
        return self.problem.tangent(u, 1.0, out)

    # ------------------------------------------------------------------ helpers on distributed vectors
    # (x.array is this rank's part; localForm() is for ghosted vectors, in parallel not a view of these)
    def zero_phi(self, x):
        x.array[self.phi_local] = 0.0
        return x

    def zero_q(self, x):
        x.array[self.q_local] = 0.0
        return x

    def q_norm(self, x):
        s = float(np.sum(x.getArray(readonly=True)[self.q_local] ** 2))
        return float(np.sqrt(self.comm.allreduce(s, op=MPI.SUM)))

    def q_max(self, x):
        return self.comm.allreduce(float(np.abs(x.getArray(readonly=True)[self.q_local]).max(initial=0.0)), op=MPI.MAX)

    def record(self, t, u, v):
        """The recorded state at t: output-point displacements, energies, and the whole u (on every rank, for the outputs)."""
        self.set_loads(t)
        return {"t": t, "u": self.problem.gather(u), "points": self.point_displacements(u, self.points), **self.energies(u, v)}

    def energies(self, u, v):
        """Kinetic, strain and electric (enthalpy minus strain) energy, as verification.direct.dynamic.energies
        (the loads must be set to the state's time).  Strain: the potential's form with the piezo data zeroed."""
        p = self.problem
        Mv = self.M.createVecLeft()
        self.M.mult(v, Mv)
        kinetic = 0.5 * v.dot(Mv)
        total = p.energy(u, 1.0) + p.f.dot(u) + p.work_fixed  # int [psi + w_el] dA (no point loads)
        saved = {}
        for name in ("n_act", "m_act", "w_act", "cs", "ks"):
            func = getattr(p.data, name)
            saved[name] = func.x.array.copy()
            func.x.array[:] = 0.0
        try:
            strain = p.energy(u, 1.0) + p.f.dot(u) + p.work_fixed
        finally:
            for name, arr in saved.items():
                getattr(p.data, name).x.array[:] = arr
        return {"kinetic": float(kinetic), "strain": float(strain), "electric": float(total - strain)}


# --------------------------------------------------------------------------- result and files
def full_coordinates(model, col_q, u):
    """q (9 * nodes, direct numbering) and phi from a gathered unknown vector."""
    q = model.q0.copy()
    q[col_q >= 0] = u[col_q[col_q >= 0]]
    nf = int((col_q >= 0).sum())
    return q, u[nf:]


def dynamic_result_of(scene, res, timing):
    """The result dict of a (possibly partial) dynamic run, in the direct back end's shape."""
    from formulation.results import dynamic_result_dict, history_entry
    from verification.direct.post import sensor_voltages

    problem = res.problem
    model = problem.model
    history = [history_entry(rec["t"], scene, rec["points"], sensor_voltages(model, rec["u"][problem.nf:]), rec) for rec in res.records]
    extra = {"mpi": {"ranks": problem.comm.size, "cells_per_rank": problem.cells_per_rank}, "dolfinx": fc.dolfinx.__version__}
    return dynamic_result_dict(scene, "fenicsx", model, problem.nf, history, res, timing, extra)


def write_dynamic_fields(path, res):
    """XDMF time series (as the direct back end's: nodal displacement, element sensor voltage); rank 0 writes."""
    from formulation.results import write_time_series
    from verification.direct.post import element_sensor_field, nodal_displacements

    problem = res.problem
    if problem.comm.rank:
        return
    model = problem.model
    col_q, _ = unknown_numbering(model)
    frames = []
    for rec in res.records:
        q, phi = full_coordinates(model, col_q, rec["u"])
        volt, _ = element_sensor_field(model, phi)
        frames.append((rec["t"], {"displacement": nodal_displacements(model, q)}, {"sensor_voltage": volt}))
    write_time_series(path, model.mesh.nodes, model.mesh.elements, frames)
