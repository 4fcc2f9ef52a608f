"""The global unknowns of the FEniCSx back end, numbered by dolfinx, and their map to the cell's Adini coefficients.

Unknowns.  A vertex space V9 (P1 Lagrange, 9 components per vertex: r, r_x, r_y, in the order of the
names of formulation.physics.dofnames) carries the physical nodal coordinates, so numbering, ownership
and ghosts are dolfinx's; after the owned vertex coordinates each rank owns its sensor
electrode voltages: one per (cell, sensor layer) with an element electrode, and rank 0 one per
patch-electrode layer.  Rank r owns the unknowns [offset_r, offset_r + 9 * owned vertices + electrodes).

Cell coefficients.  The UFL form lives on a discontinuous Adini space (formulation.fenicsx.ufl_plate):
per cell and component, value, d/dxi and d/deta at the four reference vertices.  With the cell's
reference edge vectors e1 = X_1 - X_0, e2 = X_2 - X_0 (an axis-aligned rectangle in any orientation),

    value_v = r(v),   d/dxi_v = e1 . grad r (v) = e1x r_x + e1y r_y,   d/deta_v = e2x r_x + e2y r_y,

so x_cells = P u with P sparse (one or two entries per row; a sensor slot's row picks its electrode).
Residual and tangent are R_u = P^T R_cells - F, K_u = P^T K_cells P.  This is exact on graded meshes
(the slopes stay physical; shared reference-scaled slopes would not be).

Supports.  Facets on a plate edge by dolfinx's locate_entities_boundary, the vertex DOFs on them by
locate_dofs_topological: encastre fixes all 9 coordinates, clamped r, its derivative along the edge and
w's normal slope, pinned r and its derivative along the edge (SUPPORT_DOFS), a symmetry plane its
SYMMETRY_DOFS, a [[boundary.fix]] its components (on an edge with their derivative along it; at a node,
the vertex by locate_entities), each selected by name (dofnames.nodal_dofs).
They keep their reference values, or a prescribed displacement lam d set before each load step's
Newton solve: their rows of K are the identity and their residual is zero (the dirichletbc pattern).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from dolfinx import fem
from dolfinx import mesh as dmesh
from mpi4py import MPI
from petsc4py import PETSc

from formulation.fenicsx import fem_compat as fc
from formulation.physics.dofnames import NODAL_DOFS, NODAL_SIZE, coordinate, kind_names, nodal_dofs, reference_coordinates
from formulation.physics.scene import SYMMETRY_DOFS

NCOMP = NODAL_SIZE  # r, r_x, r_y per vertex
#: which nodal coordinates a support fixes on an edge normal to x (x = 0, L) and to y (y = 0, W): encastre all;
#: clamped and pinned r and its derivative along the edge (r_y, r_x), clamped also w's normal slope (u_z,x, u_z,y)
SUPPORT_DOFS = {"encastre": {"x": NODAL_DOFS, "y": NODAL_DOFS},
                "clamped": {"x": kind_names("r", "r_y") + ("u_z,x",), "y": kind_names("r", "r_x") + ("u_z,y",)},
                "pinned": {"x": kind_names("r", "r_y"), "y": kind_names("r", "r_x")}}


def vertex_space(dm):
    """P1 Lagrange with 9 components per vertex: (r, r_x, r_y) in R^3 each."""
    return fc.function_space(dm, fc.standard_element("Lagrange", 1, (NCOMP,)))


def block_table(space, num_cells):
    """(cells, 4) local block DOFs (vertices) of every cell of a P1 space."""
    return np.array([space.dofmap.cell_dofs(c) for c in range(num_cells)], dtype=np.int64).reshape(num_cells, -1)


def cell_dof_table(space, num_cells):
    """(cells, n) local DOFs of every cell in a (sub)space, parent numbering (the subspace is made once:
    dolfinx builds a new sub-dofmap on every ``V.sub(i)`` call, seconds per thousand cells)."""
    if num_cells == 0:
        return np.zeros((0, 0), dtype=np.int64)
    return np.array([fc.cell_dofs(space, c) for c in range(num_cells)], dtype=np.int64)


@dataclass
class Electrodes:
    """Sensor voltage unknowns: per owned cell and sensor slot its electrode's global index (-1: none)."""

    slot_unknown: np.ndarray  # (cells, slots)
    layer_of_slot: list  # (cells,) tuples of layer names per slot
    kind: dict  # layer -> "element" | "patch"
    patch_layers: list  # the patch-electrode layers, in order (their unknowns: rank 0's last ones)
    n_local: int  # electrodes owned by this rank


def count_electrodes(comm, cover, data):
    """The electrode slots of the owned cells (global indices filled by :class:`Layout`)."""
    slots = max((len(d.sensors) for d in data.values()), default=0)
    layer_of_slot = [tuple(s.layer for s in data[c].sensors) for c in cover]
    kind = {s.layer: s.electrode for d in data.values() for s in d.sensors}
    patch_layers = sorted({name for names in comm.allgather([k for k, v in kind.items() if v == "patch"]) for name in names})
    n_element = sum(1 for c in cover for s in data[c].sensors if s.electrode == "element")
    n_local = n_element + (len(patch_layers) if comm.rank == 0 else 0)
    return Electrodes(-np.ones((len(cover), slots), dtype=np.int64), layer_of_slot, kind, patch_layers, n_local)


class Layout:
    """This rank's share of the unknowns and the global index of every local vertex DOF (owned and ghost)."""

    def __init__(self, comm, V9, electrodes):
        imap = V9.dofmap.index_map
        self.comm = comm
        self.n_vertices = imap.size_local
        self.n_local = NCOMP * self.n_vertices + electrodes.n_local
        self.offset = comm.exscan(self.n_local) or 0
        self.size = comm.allreduce(self.n_local, op=MPI.SUM)
        offsets = np.array(comm.allgather(self.offset), dtype=np.int64)
        starts = np.array(comm.allgather(imap.local_range[0]), dtype=np.int64)
        ghosts, owners = np.asarray(imap.ghosts, dtype=np.int64), fc.ghost_owners(imap)
        blocks = np.concatenate([self.offset + NCOMP * np.arange(self.n_vertices, dtype=np.int64),
                                 offsets[owners] + NCOMP * (ghosts - starts[owners])])
        #: global unknown of local V9 scalar DOF 9 b + k (b a local vertex block, owned or ghost)
        self.vertex_unknown = (blocks[:, None] + np.arange(NCOMP)).ravel()
        self.q_mask = np.zeros(self.n_local, dtype=bool)
        self.q_mask[: NCOMP * self.n_vertices] = True
        self._number_electrodes(comm, electrodes)
        self.electrodes = electrodes

    def _number_electrodes(self, comm, el):
        start = self.offset + NCOMP * self.n_vertices
        n_element = el.n_local - (len(el.patch_layers) if comm.rank == 0 else 0)
        patch_start = comm.bcast(start + n_element, root=0)
        patch_index = {name: patch_start + k for k, name in enumerate(el.patch_layers)}
        self.patch_unknown = patch_index  # patch-electrode layer -> its global unknown (owned by rank 0)
        k = start
        for c, names in enumerate(el.layer_of_slot):
            for j, name in enumerate(names):
                if el.kind[name] == "patch":
                    el.slot_unknown[c, j] = patch_index[name]
                else:
                    el.slot_unknown[c, j], k = k, k + 1

    def owned(self, global_index):
        """Local positions of the global indices this rank owns (others dropped)."""
        g = np.asarray(global_index, dtype=np.int64)
        g = g[(g >= self.offset) & (g < self.offset + self.n_local)]
        return g - self.offset


def map_entries(dg_tables, sensor_table, vertex_table, layout, corners):
    """(rows, cols, values) of P: local cell-space DOFs <- global unknowns (see the module docstring).

    dg_tables[i]: (cells, 12) Adini DOFs of component i (local order 3 v + kind); sensor_table: (cells,
    slots) sensor-slot DOFs; vertex_table: (cells, 4) V9 vertex blocks; corners: (cells, 4, 2)."""
    C = len(corners)
    if C == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0)
    e1, e2 = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
    rows, cols, vals = [], [], []

    def add(r, c, v):
        keep = v != 0.0
        rows.append(r[keep])
        cols.append(c[keep])
        vals.append(v[keep])

    for i, dg in enumerate(dg_tables):
        for v in range(4):
            unknown = layout.vertex_unknown[nodal_dofs(vertex_table[:, v])]  # (cells, 9): the coordinates of vertex v
            add(dg[:, 3 * v], unknown[:, coordinate("r", i)], np.ones(C))  # value
            for kind, e in ((1, e1), (2, e2)):  # d/dxi, d/deta = e . (r_x, r_y)
                add(dg[:, 3 * v + kind], unknown[:, coordinate("r_x", i)], e[:, 0])
                add(dg[:, 3 * v + kind], unknown[:, coordinate("r_y", i)], e[:, 1])
    su = layout.electrodes.slot_unknown
    for j in range(su.shape[1]):
        has = su[:, j] >= 0
        add(sensor_table[has, j], su[has, j], np.ones(int(has.sum())))
    return np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)


def petsc_aij(comm, rows, cols, vals, n_local_rows, n_local_cols):
    """A distributed AIJ matrix from (local row, global column, value) triplets."""
    order = np.lexsort((cols, rows))
    rows, cols, vals = rows[order], cols[order], vals[order]
    indptr = np.searchsorted(rows, np.arange(n_local_rows + 1)).astype(PETSc.IntType)
    P = PETSc.Mat().createAIJ(size=((n_local_rows, PETSc.DETERMINE), (n_local_cols, PETSc.DETERMINE)),
                              csr=(indptr, cols.astype(PETSc.IntType), vals.astype(PETSc.ScalarType)), comm=comm)
    P.assemble()
    return P


def edge_marker(edge, length, width):
    """x -> bool on one plate edge ("x=0", "x=L", "y=0", "y=W")."""
    axis, value = {"x=0": (0, 0.0), "x=L": (0, length), "y=0": (1, 0.0), "y=W": (1, width)}[edge]
    tol = 1e-9 * max(length, width)
    return lambda x: np.abs(x[axis] - value) <= tol


def support_blocks(scene, dm, V9, layout, edge=None, at=None):
    """Owned vertex blocks on a plate edge (its facets' vertices) or at a point (the vertex there)."""
    tdim = dm.topology.dim
    if edge is not None:
        facets = dmesh.locate_entities_boundary(dm, tdim - 1, edge_marker(edge, scene.length, scene.width))
        blocks = fem.locate_dofs_topological(V9, tdim - 1, facets)
    else:
        tol = 1e-9 * max(scene.length, scene.width)
        verts = dmesh.locate_entities(dm, 0, lambda x: (np.abs(x[0] - at[0]) <= tol) & (np.abs(x[1] - at[1]) <= tol))
        dm.topology.create_connectivity(0, tdim)  # the vertex-to-cell links the lookup reads
        blocks = fem.locate_dofs_topological(V9, 0, verts)
    blocks = np.asarray(blocks, dtype=np.int64)
    return blocks[blocks < layout.n_vertices]


def support_unknowns(scene, dm, V9, layout):
    """Global indices (owned by this rank) of the supported coordinates: encastre, clamped, pinned (SUPPORT_DOFS) and
    symmetry edges (formulation.physics.scene.SYMMETRY_DOFS), and each [[boundary.fix]]'s components (on an
    edge with their derivative along it, Fix.dof_names)."""
    dm.topology.create_connectivity(dm.topology.dim - 1, dm.topology.dim)
    fixed = []
    for kind, edges in (("encastre", scene.encastre), ("clamped", scene.clamped), ("pinned", scene.pinned)):
        for edge in edges:
            blocks = support_blocks(scene, dm, V9, layout, edge=edge)
            fixed.append(nodal_dofs(blocks, SUPPORT_DOFS[kind][edge[0]], layout.offset).ravel())
    for edge in scene.symmetry:
        blocks = support_blocks(scene, dm, V9, layout, edge=edge)
        fixed.append(nodal_dofs(blocks, SYMMETRY_DOFS[edge[0]], layout.offset).ravel())
    for fx in scene.fixes:
        blocks = support_blocks(scene, dm, V9, layout, edge=fx.edge, at=fx.at)
        fixed.append(nodal_dofs(blocks, fx.dof_names(), layout.offset).ravel())
    return np.unique(np.concatenate(fixed)) if fixed else np.zeros(0, dtype=np.int64)


def prescribed_unknowns(scene, dm, V9, layout):
    """(global indices owned by this rank, displacements at full load) of the prescribed support coordinates."""
    values = {}
    for fx in scene.fixes:
        if fx.prescribed():
            blocks = support_blocks(scene, dm, V9, layout, edge=fx.edge, at=fx.at)
            for name, d in fx.prescribed().items():
                values.update({int(i): d for i in nodal_dofs(blocks, (name,), layout.offset).ravel()})
    index = np.array(sorted(values), dtype=np.int64)
    return index, np.array([values[i] for i in index], dtype=float)


def reference_state(V9, layout):
    """This rank's owned values of the reference configuration: r = X, r_x = e_x, r_y = e_y, voltages 0
    (formulation.physics.dofnames.reference_coordinates)."""
    ref = fem.Function(V9)
    ref.interpolate(lambda x: np.ascontiguousarray(reference_coordinates(x[:2].T).T))
    out = np.zeros(layout.n_local)
    out[: NCOMP * layout.n_vertices] = ref.x.array[: NCOMP * layout.n_vertices]
    return out
