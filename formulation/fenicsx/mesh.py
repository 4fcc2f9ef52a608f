"""The plate mesh in dolfinx, built from the scene alone: dolfinx's rectangle mesh or the gmsh pipeline.

    [mesh] mesher = "structured"   dolfinx.mesh.create_rectangle (nx x ny); each cell's patch cover
                                   from its centre against the patch rectangles
    [mesh] mesher = "gmsh"         meshes.gmsh_mesh builds the gmsh model (rank 0); dolfinx's gmsh I/O
                                   reads and distributes it, with one cell tag per distinct patch cover

Each rank holds only its own cells (ghost-free partition: every integral is a cell integral) and
their vertices.  Cells must be axis-aligned rectangles (the Adini element); any orientation of the
reference axes is fine, the DOF map (formulation.fenicsx.dofs) reads it from the geometry.

Cell ids: results name elements by their place in the tensor grid, row by row (y rows, x fastest):
id = iy * nx + ix from the sorted cell-centre coordinates, computed here from the geometry (the
direct back end numbers its elements the same way, independently).
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass

import numpy as np
from mpi4py import MPI

from formulation.fenicsx import fem_compat as fc
from formulation.physics.scene import SceneError
from meshes.gmsh_mesh import cover_tagged_model

SNAP = 1e-9  # gmsh node coordinates closer than this (relative to the plate) are one grid line


@dataclass
class PlateMesh:
    """A distributed plate mesh: the dolfinx mesh and, per owned cell, its patch cover and grid id."""

    dmesh: object
    cover: list  # (owned cells,) tuples of patch names
    cell_ids: np.ndarray  # (owned cells,) grid id iy * nx + ix
    corners: np.ndarray  # (owned cells, 4, 2) vertex coordinates in the cell's reference (basix) order
    num_cells: int  # global
    num_vertices: int  # global
    grid: tuple  # (nx, ny)

    @property
    def num_owned(self):
        return len(self.cover)

    @property
    def num_elements(self):  # the names of result.json's "mesh" entry
        return self.num_cells

    @property
    def num_nodes(self):
        return self.num_vertices


def plate_mesh(scene, comm=None):
    """The scene's mesh as a :class:`PlateMesh` (see the module docstring)."""
    comm = comm or MPI.COMM_WORLD
    if scene.mesh.mesher == "gmsh":
        dm, cover = _gmsh(scene, comm)
    else:
        check_patches_on_grid(scene)
        dm = fc.create_rectangle(comm, scene.length, scene.width, scene.mesh.nx, scene.mesh.ny)
        cover = None
    n = fc.num_owned_cells(dm)
    corners = dm.geometry.x[:, :2][fc.geometry_dofmap(dm)[:n]]  # (cells, 4, 2), basix order
    check_cells(comm, corners, max(scene.length, scene.width))
    centres = corners.mean(axis=1)
    if cover is None:
        cover = centre_cover(scene, centres)
    ids, grid = grid_ids(comm, centres, 1e-9 * max(scene.length, scene.width))
    return PlateMesh(dm, cover, ids, corners, dm.topology.index_map(2).size_global,
                     dm.topology.index_map(0).size_global, grid)


def check_patches_on_grid(scene):
    """On dolfinx's nx x ny rectangle mesh every patch boundary, pressure-region edge and line-load span end
    (Scene.grid_lines) must be a grid line, and every fixed point (Scene.grid_nodes) a vertex."""
    n, extent = (scene.mesh.nx, scene.mesh.ny), (scene.length, scene.width)
    items = [(key, axis, v, "an element edge") for key, axis, v in scene.grid_lines()]
    items += [(key, axis, at[axis], "a node") for key, at in scene.grid_nodes() for axis in (0, 1)]
    for key, axis, v, what in items:
        if abs(v * n[axis] / extent[axis] - round(v * n[axis] / extent[axis])) > 1e-9 * n[axis]:
            raise SceneError(
                f"{key}: {v:g} is not on {what} of the structured {scene.mesh.nx} x {scene.mesh.ny} mesh (edges "
                f"every {extent[axis] / n[axis]:g} m); move it, refine the mesh, or use the gmsh mesher "
                "([mesh] mesher = \"gmsh\"), which lifts this limit")


def centre_cover(scene, centres):
    """The patches (scene order) whose rectangle contains each cell centre."""
    inside = [(centres[:, 0] > p.x[0]) & (centres[:, 0] < p.x[1]) & (centres[:, 1] > p.y[0]) & (centres[:, 1] < p.y[1])
              for p in scene.patches]
    return [tuple(p.name for p, ins in zip(scene.patches, inside, strict=True) if ins[c]) for c in range(len(centres))]


def _gmsh(scene, comm):
    """dolfinx mesh and per-cell cover from the gmsh pipeline: rank 0 meshes, dolfinx distributes."""
    covers, model, failure, lines = None, None, None, None
    with contextlib.ExitStack() as stack:
        if comm.rank == 0:
            try:
                gmsh, covers, lines = stack.enter_context(cover_tagged_model(scene))
                model = gmsh.model
            except SceneError as exc:
                failure = str(exc)
        failure = comm.bcast(failure, root=0)
        if failure:
            raise SceneError(failure)
        dm, tags = fc.gmsh_to_mesh(model, comm, 0)
    covers, lines = comm.bcast((covers, lines), root=0)
    snap_coordinates(comm, dm, lines, SNAP * max(scene.length, scene.width))
    n = fc.num_owned_cells(dm)
    value = np.zeros(n, dtype=np.int64)
    idx = np.asarray(tags.indices)
    own = idx < n
    value[idx[own]] = np.asarray(tags.values)[own]
    if np.any(value == 0):
        raise SceneError("mesh: dolfinx's gmsh reader left cells without a patch-cover tag")
    return dm, [covers[int(v)] for v in value]


def _clusters(comm, values, tol):
    """Representatives (the smallest member) of the clusters of values closer than tol, over all ranks."""
    def reps(v):
        v = np.sort(v)
        return v[np.concatenate([[True], np.diff(v) > tol])] if len(v) else v
    return reps(np.concatenate(comm.allgather(reps(values))))


def snap_coordinates(comm, dm, lines, tol):
    """Put gmsh's node coordinates exactly on their grid lines: coordinates within tol are one line, the
    breakpoint line where there is one, else the cluster's smallest value (gmsh's progression nodes
    carry ~1e-12 relative noise; the Adini element needs exact rectangles)."""
    x = dm.geometry.x
    for a in (0, 1):
        rep = _clusters(comm, x[:, a], tol)
        exact = np.asarray(lines[a])
        k = np.clip(np.searchsorted(exact, rep), 1, len(exact) - 1)
        near = np.where(np.abs(exact[k - 1] - rep) < np.abs(exact[k] - rep), k - 1, k)
        hit = np.abs(exact[near] - rep) <= tol
        rep[hit] = exact[near[hit]]
        j = np.clip(np.searchsorted(rep, x[:, a] + tol), 1, len(rep)) - 1  # the cluster at or below x + tol
        x[:, a] = rep[j]


def check_cells(comm, corners, size):
    """Refuse cells that are not axis-aligned rectangles (the Adini slope DOFs need them)."""
    X = corners
    e1, e2 = X[:, 1] - X[:, 0], X[:, 2] - X[:, 0]
    tol = 1e-12 * size
    err = np.column_stack([
        np.minimum(np.abs(e1[:, 0]), np.abs(e1[:, 1])),  # each reference edge along an axis
        np.minimum(np.abs(e2[:, 0]), np.abs(e2[:, 1])),
        np.abs(np.sum(e1 * e2, axis=1)) / size,  # perpendicular
        np.abs(X[:, 3] - X[:, 1] - X[:, 2] + X[:, 0]).max(axis=1),  # a parallelogram
    ]).max(axis=1)
    bad = int(comm.allreduce(int(np.sum(err > tol)), op=MPI.SUM))
    if bad:
        raise SceneError(f"mesh: {bad} cell(s) are not axis-aligned rectangles (the ANCF plate element needs them)")


def grid_ids(comm, centres, tol):
    """Grid id iy * nx + ix of every cell from its centre, and (nx, ny)."""
    xs, ys = _clusters(comm, centres[:, 0], tol), _clusters(comm, centres[:, 1], tol)  # each column's smallest centre
    ix = np.clip(np.searchsorted(xs, centres[:, 0] - 10 * tol), 0, len(xs) - 1)
    iy = np.clip(np.searchsorted(ys, centres[:, 1] - 10 * tol), 0, len(ys) - 1)
    return (iy * len(xs) + ix).astype(np.int64), (len(xs), len(ys))
