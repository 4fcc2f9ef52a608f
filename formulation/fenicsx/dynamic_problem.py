"""The dynamic problem of the FEniCSx back end: mass, damping, time-dependent loads, energies and records.

M = P^T M_cells P with M_cells the UFL mass form (formulation.fenicsx.ufl_plate.mass_form, rho_A per
cell from the sections), assembled once, with zero rows and columns on the sensor voltages and on the
supported coordinates (no inertia there); dPi/du and K are the PlateProblem's compiled forms.  The
time-dependent data are set per evaluation: each history's factor f_h(t) scales its point forces and
actuator resultants (PlateProblem.set_factors, lam = 1).  The time integration is formulation.fenicsx.dynamic.
"""

from __future__ import annotations

import time

import numpy as np
from dolfinx import fem
from mpi4py import MPI
from petsc4py import PETSc

from formulation.fenicsx import fem_compat as fc
from formulation.fenicsx import ufl_plate as up
from formulation.fenicsx.output import local_state, write_time_series
from formulation.fields import frame_indices
from formulation.results import dynamic_result_dict, history_entry


class DynamicProblem:
    """A PlateProblem with the mass, damping and time-dependent loads of a dynamic scene."""

    def __init__(self, problem, scene):
        self.problem, self.scene = problem, scene
        self.comm = problem.comm
        self.lo, self.hi = problem.f.getOwnershipRange()
        nq = int(problem.q_mask.sum())  # coordinates first on every rank, then its electrodes
        self.q_local, self.phi_local = slice(0, nq), slice(nq, problem.n_local)
        rows = np.arange(self.lo, self.hi, dtype=PETSc.IntType)
        self.q_rows, self.phi_rows = rows[problem.q_mask], rows[~problem.q_mask]
        self.inertia_free_rows = np.union1d(self.phi_rows, problem.fixed).astype(PETSc.IntType)
        self.M = self._mass()

    def point_displacements(self, u, points):
        return self.problem.point_displacements(u, points)

    # ------------------------------------------------------------------ set-up
    def _mass(self):
        """M = P^T M_cells P, zero on the voltages and supports, the UFL mass form assembled once."""
        p = self.problem

        def compiled():  # once per problem: a refreshed problem keeps the form, with its new rho_A
            rho = fem.Function(fc.function_space(p.dmesh, fc.standard_element("DG", 0)), name="rho_A")
            return p._compile(up.mass_form(p.V, rho, p.n_gauss), "mass"), rho

        form, rho = p.kept("mass", compiled)
        p._set_cell_values(rho, p.rho_A)
        t0 = time.perf_counter()
        Md = fem.petsc.assemble_matrix(form)
        Md.assemble()
        M = Md.PtAP(p.P)
        Md.destroy()
        M.zeroRowsColumns(p.fixed.astype(PETSc.IntType), diag=0.0)
        p.timing["assembly"] += time.perf_counter() - t0
        return M

    def damping(self, alpha, beta):
        """C = alpha M + beta K0 (K0 the tangent in the reference state, zero on voltages and supports); None if 0."""
        if not (alpha or beta):
            return None
        C = self.problem.tangent(self.problem.initial(), 0.0)
        C.zeroRowsColumns(self.inertia_free_rows, diag=0.0)
        C.scale(beta)
        C.axpy(alpha, self.M, structure=PETSc.Mat.Structure.SUBSET_NONZERO_PATTERN)
        return C

    # ------------------------------------------------------------------ loads at time t
    def factors(self, t):
        """{history: f_h(t)} of every history the scene's loads and actuators use."""
        p = self.problem
        return {h: self.scene.history(h)(t) for h in set(p.load_groups) | set(p.actuator_groups) | set(p.follower_groups)}

    def set_loads(self, t):
        """Actuator resultants (DG0 data, lam = 1) and point forces (the problem's load vector) at time t."""
        self.problem.set_factors(self.factors(t))

    def force_values(self, t):
        """F(t), this rank's part (zero on the voltages)."""
        p = self.problem
        F = np.zeros(p.n_local)
        for h, f in self.factors(t).items():
            if h in p.load_groups:
                F += f * p.load_groups[h].getArray(readonly=True)
        return F

    def residual(self, u, t, out):
        """out = dPi/du (u; t) - F(t)."""
        self.set_loads(t)
        return self.problem.residual(u, 1.0, out)

    def internal_energy(self, u, t):
        """U(u; t) = int [psi + w_el] dA with the actuators at t (the energy scheme's discrete gradient)."""
        self.set_loads(t)
        return self.problem.internal_energy(u, 1.0)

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

    def energies(self, u, v):
        """Kinetic, strain and electric (enthalpy minus strain) energy, as verification.direct.dynamic.energies
        (the loads must be set to the state's time).  Strain and int [psi + w_el] dA (no point loads) come from
        one assembly (PlateProblem.energy_parts; two assemblies of the potential, the second with the piezo
        data zeroed, cost case 4 0.37 ms more per record)."""
        Mv = self.M.createVecLeft()
        self.M.mult(v, Mv)
        kinetic = 0.5 * v.dot(Mv)
        strain, total = self.problem.energy_parts(u, 1.0)
        return {"kinetic": float(kinetic), "strain": float(strain), "electric": float(total - strain)}

    def record(self, t, u, v):
        """What a recorded time keeps: energies and this rank's unknowns "u".  The output points, sensor
        voltages (:func:`dynamic_result_of`) and field files' states (:func:`write_dynamic_fields`) are
        evaluated from "u" after the run: at every record the strains cost case 4 2 ms per step (12 % of its
        time loop), the points and voltages 0.53 ms (5 %)."""
        self.set_loads(t)
        return {"t": t, **self.energies(u, v), "u": u.getArray(readonly=True).copy()}


# --------------------------------------------------------------------------- result and files
def dynamic_result_of(scene, res, timing):
    """The result dict of a (possibly partial) dynamic run, in the direct back end's shape."""
    problem = res.problem
    x = problem.new_residual_vector()
    at = [q.at for q in scene.outputs]

    def entry(rec):  # the outputs of a record from its unknowns (collective)
        x.setArray(rec["u"])
        return history_entry(rec["t"], scene, problem.point_displacements(x, at), problem.sensor_voltages(x), rec)

    history = [entry(rec) for rec in res.records]
    extra = {"mpi": {"ranks": problem.comm.size, "cells_per_rank": problem.cells_per_rank}, "dolfinx": fc.dolfinx.__version__}
    return dynamic_result_dict(scene, "fenicsx", problem, problem.nf, history, res, timing, extra)


def write_dynamic_fields(out_dir, res):
    """plate.pvd + plate/ in ``out_dir``: one grid per kept recorded time (formulation.fields.frame_indices;
    formulation.fenicsx.output), each state evaluated from its recorded unknowns (collective)."""
    problem = res.problem
    kept = frame_indices([rec["t"] for rec in res.records], problem.scene.field_output.interval)
    x = problem.new_residual_vector()

    def state(rec):
        x.setArray(rec["u"])
        return local_state(problem, x)

    write_time_series(problem, out_dir, ((res.records[k]["t"], state(res.records[k])) for k in kept))
