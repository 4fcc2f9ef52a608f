"""A dolfinx mesh from a structured plate mesh (meshes.structured.Mesh), serial or parallel.

Cells are handed to dolfinx in basix vertex order (0,0),(1,0),(0,1),(1,1), i.e. paper nodes 1, 2,
4, 3, so that each cell's reference xi runs along +x and eta along +y: the Adini slope DOFs
(d/dxi = l d/dx, d/deta = w d/dy) depend on it.  dolfinx may renumber and redistribute cells, so
the orientation is checked on the cells dolfinx actually made, on every rank.
"""

from __future__ import annotations

import numpy as np

from formulation.fenicsx import fem_compat as fc
from formulation.fenicsx.ufl_plate import BASIX_TO_PAPER
from formulation.physics.scene import SceneError


def share(n, comm):
    """This rank's contiguous slice of n input items (the ranks' slices in rank order cover 0..n-1)."""
    return slice(n * comm.rank // comm.size, n * (comm.rank + 1) // comm.size)


def plate_mesh(comm, mesh):
    """(dolfinx mesh, element id of each local cell).

    Every rank hands dolfinx a contiguous share of the cells and of the vertices (no rank holds the
    whole input for it); dolfinx partitions in parallel and keeps each cell's input index, which is
    the element id because the shares are in rank order.
    """
    cells = mesh.elements[share(mesh.num_elements, comm)][:, list(BASIX_TO_PAPER)]
    dm = fc.create_quad_mesh(comm, cells, mesh.nodes[share(mesh.num_nodes, comm)])
    element_of = fc.original_cell_index(dm)[: fc.num_owned_cells(dm)]
    check_cells(comm, dm, mesh, element_of)
    return dm, element_of


def check_cells(comm, dm, mesh, element_of):
    """Refuse cells that are not the direct mesh's axis-aligned rectangles with xi along +x, eta along +y."""
    X = dm.geometry.x[:, :2][fc.geometry_dofmap(dm)[: len(element_of)]]  # (cells, 4, 2), basix order
    e1, e2 = X[:, 1] - X[:, 0], X[:, 2] - X[:, 0]
    tol = 1e-12 * max(np.abs(mesh.nodes).max(), 1e-300)
    err = np.column_stack([
        np.abs(e1[:, 1]), np.abs(e2[:, 0]),  # edges along the axes
        np.abs(X[:, 3] - X[:, 1] - X[:, 2] + X[:, 0]).max(axis=1),  # a parallelogram
        np.abs(X[:, 0] - mesh.origin[element_of]).max(axis=1),  # the direct element's corner and sizes
        np.abs(e1[:, 0] - mesh.l[element_of]), np.abs(e2[:, 1] - mesh.w[element_of]),
    ]).max(axis=1)
    bad = element_of[(err > tol) | (e1[:, 0] <= 0) | (e2[:, 1] <= 0)]
    bad = np.unique(np.concatenate(comm.allgather(bad))).astype(int)
    if len(bad):
        raise SceneError(
            f"mesh: {len(bad)} cell(s), elements {bad[:8].tolist()}, are not axis-aligned rectangles with xi along +x "
            "and eta along +y (the Adini slope DOFs need it): list element nodes in the order (x0,y0),(x1,y0),(x1,y1),(x0,y1)")
