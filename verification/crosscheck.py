"""Carrying states between the two back ends' numberings (for cross-checks only; serial).

The direct back end numbers its unknowns 9 node + 3 kind + i (kind r, r_x, r_y), then one voltage
per electrode; the FEniCSx back end numbers them as dolfinx does (formulation.fenicsx.dofs).  The
two are matched here by what they mean, never by shared code: vertices by their coordinates,
electrodes by element id (the grid id) and sensor slot.
"""

from __future__ import annotations

import numpy as np


def direct_index(problem, model):
    """(index, free): the direct full-numbering index of every FEniCSx unknown, and the mask of the
    FEniCSx unknowns that are not supported.  ``problem`` a serial PlateProblem, ``model`` the direct Model."""
    nv = problem.layout.n_vertices
    coords = problem.V9.tabulate_dof_coordinates()[:nv, :2]
    node_of = {tuple(np.round(x, 12)): k for k, x in enumerate(model.mesh.nodes)}
    node = np.array([node_of[tuple(np.round(x, 12))] for x in coords], dtype=np.int64)
    index = np.zeros(problem.n_local, dtype=np.int64)
    index[: 9 * nv] = (9 * node[:, None] + np.arange(9)).ravel()
    su = problem.electrodes.slot_unknown
    for c, e in enumerate(problem.mesh.cell_ids):
        for j in range(su.shape[1]):
            if su[c, j] >= 0:
                index[su[c, j]] = model.num_q + model.sensor_dof[e, j]
    free = np.ones(problem.n_local, dtype=bool)
    free[problem.fixed] = False
    return index, free


def node_index(model, xy):
    """Direct node id of each point (n, 2) that is a mesh node."""
    node_of = {tuple(np.round(x, 12)): k for k, x in enumerate(model.mesh.nodes)}
    return np.array([node_of[tuple(np.round(x, 12))] for x in xy], dtype=np.int64)
