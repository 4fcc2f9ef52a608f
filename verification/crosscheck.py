"""Carrying states between the two back ends' numberings (for cross-checks only; serial).

The direct back end numbers its unknowns 9 node + 3 kind + i (kind r, r_x, r_y: dofnames.nodal_dofs), then one voltage
per electrode; the FEniCSx back end numbers them as dolfinx does (formulation.fenicsx.dofs).  The
two are matched here by what they mean, never by shared code: vertices by their coordinates,
electrodes by element id (the grid id) and sensor slot.
"""

from __future__ import annotations

import numpy as np

from formulation.physics.dofnames import NODAL_SIZE, nodal_dofs


def direct_index(problem, model):
    """(index, free) over this rank's owned FEniCSx unknowns: the direct full-numbering index of each, and
    the mask of those that are not supported.  ``model`` the direct Model of the same scene (every rank)."""
    lay = problem.layout
    nv = lay.n_vertices
    index = np.full(problem.n_local, -1, dtype=np.int64)
    index[: NODAL_SIZE * nv] = nodal_dofs(node_index(model, problem.V9.tabulate_dof_coordinates()[:nv, :2])).ravel()
    su = problem.electrodes.slot_unknown
    for c, e in enumerate(problem.mesh.cell_ids):
        for j in range(su.shape[1]):
            if lay.offset <= su[c, j] < lay.offset + lay.n_local:
                index[su[c, j] - lay.offset] = model.num_q + model.sensor_dof[e, j]
    for name, g in lay.patch_unknown.items():  # patch electrodes: rank 0's, wherever their cells are
        if lay.offset <= g < lay.offset + lay.n_local:
            k = next(k for k, el in enumerate(model.electrodes) if el.layer == name and not el.per_element)
            index[g - lay.offset] = model.num_q + k
    assert np.all(index >= 0)
    free = np.ones(problem.n_local, dtype=bool)
    free[problem.fixed - lay.offset] = False
    return index, free


def node_index(model, xy):
    """Direct node id of each point (n, 2) that is a mesh node."""
    node_of = {tuple(np.round(x, 12)): k for k, x in enumerate(model.mesh.nodes)}
    return np.array([node_of[tuple(np.round(x, 12))] for x in xy], dtype=np.int64)
