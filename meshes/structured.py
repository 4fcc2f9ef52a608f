"""Structured rectangular meshes: node and element numbering, patch assignment, point location.

Nodes lie on the grid xs[i], ys[j] (any increasing sequences, so graded meshes work) and are
numbered ``node = j * (nx + 1) + i`` (x fastest).  Element ``e = j * nx + i`` lists its nodes in
the paper's order 1 (x0,y0), 2 (x1,y0), 3 (x1,y1), 4 (x0,y1), so its local xi runs along +x.

A :class:`Mesh` made by :mod:`meshes.gmsh_mesh` also carries what its gmsh physical groups say:
the patches covering each cell (``cell_patches``), the node pairs of each named plate edge
(``edges``), the node of each snapped point (``points``) and the gmsh node and element tags.
When present these are used instead of geometric tests (:func:`element_patches`,
:meth:`Mesh.nodes_on_edge`): the group names are the contract between mesher and solvers.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from formulation.physics.scene import SceneError


@dataclass(frozen=True)
class Mesh:
    """A mesh of axis-aligned rectangles; every array is indexed by element or node."""

    nodes: np.ndarray  # (N, 2) reference coordinates
    elements: np.ndarray  # (E, 4) node ids in paper order 1-2-3-4
    origin: np.ndarray = field(repr=False)  # (E, 2) lower-left corner
    l: np.ndarray = field(repr=False)  # (E,) size along x
    w: np.ndarray = field(repr=False)  # (E,) size along y
    # from gmsh physical groups (None on a structured mesh: geometry decides there)
    cell_patches: tuple | None = field(default=None, repr=False, compare=False)  # (E,) tuples of patch names
    edges: dict | None = field(default=None, repr=False, compare=False)  # "x=0" ... -> (K, 2) node ids
    points: dict | None = field(default=None, repr=False, compare=False)  # physical point name -> node id
    node_tags: np.ndarray | None = field(default=None, repr=False, compare=False)  # (N,) gmsh node tags
    cell_tags: np.ndarray | None = field(default=None, repr=False, compare=False)  # (E,) gmsh element tags
    groups: dict | None = field(default=None, repr=False, compare=False)  # physical name -> (dim, tag)

    @property
    def num_elements(self):
        return len(self.elements)

    @property
    def num_nodes(self):
        return len(self.nodes)

    def centers(self):
        return self.origin + 0.5 * np.stack([self.l, self.w], axis=1)

    def nodes_on_edge(self, edge, length, width):
        """Node ids on one plate edge ("x=0", "x=L", "y=0", "y=W"); from the physical group if any."""
        if self.edges is not None:
            if edge not in self.edges:
                raise SceneError(f"boundary: the mesh has no physical group {edge!r} (it has {', '.join(self.edges)})")
            return np.unique(self.edges[edge])
        coord, value = {"x=0": (0, 0.0), "x=L": (0, length), "y=0": (1, 0.0), "y=W": (1, width)}[edge]
        tol = 1e-9 * max(length, width)
        return np.flatnonzero(np.abs(self.nodes[:, coord] - value) <= tol)

    def locate(self, point):
        """(element, xi, eta) of a point on the plate; the first element containing it."""
        x, y = point
        scale = max(self.l.max(), self.w.max())
        xi = (x - self.origin[:, 0]) / self.l
        eta = (y - self.origin[:, 1]) / self.w
        tol = 1e-9 * scale / min(self.l.min(), self.w.min())
        inside = (xi >= -tol) & (xi <= 1 + tol) & (eta >= -tol) & (eta <= 1 + tol)
        hits = np.flatnonzero(inside)
        if len(hits) == 0:
            raise SceneError(f"point ({x:g}, {y:g}) is not on the mesh")
        e = hits[0]
        return int(e), float(np.clip(xi[e], 0.0, 1.0)), float(np.clip(eta[e], 0.0, 1.0))

    def check_orientation(self):
        """Refuse cells that are not axis-aligned rectangles with xi along +x, eta along +y."""
        p = self.nodes[self.elements]  # (E, 4, 2)
        expected = np.stack(
            [self.origin, self.origin + np.stack([self.l, 0 * self.w], 1),
             self.origin + np.stack([self.l, self.w], 1), self.origin + np.stack([0 * self.l, self.w], 1)], axis=1)
        bad = np.flatnonzero(np.abs(p - expected).max(axis=(1, 2)) > 1e-12 * np.abs(self.nodes).max() + 1e-300)
        if len(bad) or np.any(self.l <= 0) or np.any(self.w <= 0):
            raise SceneError(f"mesh: cells {bad[:5].tolist()} are not axis-aligned rectangles in the order "
                             "(x0,y0),(x1,y0),(x1,y1),(x0,y1)")


def grid_mesh(xs, ys):
    """Tensor mesh on grid lines xs (along x) and ys (along y)."""
    xs, ys = np.asarray(xs, dtype=float), np.asarray(ys, dtype=float)
    if np.any(np.diff(xs) <= 0) or np.any(np.diff(ys) <= 0):
        raise SceneError("mesh: grid lines must be strictly increasing")
    nx, ny = len(xs) - 1, len(ys) - 1
    X, Y = np.meshgrid(xs, ys, indexing="xy")  # (ny+1, nx+1)
    nodes = np.stack([X.ravel(), Y.ravel()], axis=1)
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="xy")
    i, j = i.ravel(), j.ravel()
    n0 = j * (nx + 1) + i
    elements = np.stack([n0, n0 + 1, n0 + nx + 2, n0 + nx + 1], axis=1)
    origin = np.stack([xs[i], ys[j]], axis=1)
    mesh = Mesh(nodes, elements, origin, xs[i + 1] - xs[i], ys[j + 1] - ys[j])
    mesh.check_orientation()
    return mesh


def patch_elements(mesh, patch):
    """Ids of the elements whose centres lie in the patch rectangle (its physical group on a gmsh mesh)."""
    if mesh.cell_patches is not None:
        return np.flatnonzero([patch.name in c for c in mesh.cell_patches])
    c = mesh.centers()
    return np.flatnonzero((c[:, 0] > patch.x[0]) & (c[:, 0] < patch.x[1]) & (c[:, 1] > patch.y[0]) & (c[:, 1] < patch.y[1]))


def check_patches_on_edges(scene, xs, ys):
    """On a structured grid every patch boundary (and pressure-region edge, line-load span end:
    Scene.grid_lines) must be a grid line, and every fixed point (Scene.grid_nodes) a node."""
    lines = (xs, ys)
    for key, axis, v in scene.grid_lines():
        _check_on_line(key, v, lines[axis], len(xs) - 1, len(ys) - 1)
    for key, at in scene.grid_nodes():
        for axis in (0, 1):
            _check_on_line(key, at[axis], lines[axis], len(xs) - 1, len(ys) - 1, "a node")


def _check_on_line(key, v, lines, nx, ny, what="an element edge"):
    tol = 1e-9 * (lines[-1] - lines[0])
    if np.min(np.abs(lines - v)) > tol:
        step = (lines[-1] - lines[0]) / (len(lines) - 1)
        raise SceneError(
            f"{key}: {v:g} is not on {what} of the structured {nx} x {ny} mesh (edges every {step:g} m); "
            "move it, refine the mesh, or use the gmsh mesher ([mesh] mesher = \"gmsh\"), which lifts this limit")


def scene_mesh(scene):
    """The structured mesh of a scene, with the patch-on-edge check."""
    xs = np.linspace(0.0, scene.length, scene.mesh.nx + 1)
    ys = np.linspace(0.0, scene.width, scene.mesh.ny + 1)
    check_patches_on_edges(scene, xs, ys)
    return grid_mesh(xs, ys)


def element_patches(mesh, patches):
    """For each element, the names of the patches covering it (tuple, scene order).

    On a mesh with ``cell_patches`` (gmsh physical groups) that assignment is returned, checked
    against the scene: every patch needs its group, and the mesh may name no other patch.
    """
    if mesh.cell_patches is not None:
        names = [p.name for p in patches]
        known = set(mesh.groups) if mesh.groups is not None else set().union(*mesh.cell_patches)
        for k, name in enumerate(names):
            if name not in known:
                raise SceneError(f"patches[{k}]: the mesh has no physical group {name!r}; mesh the scene again")
        extra = set().union(*mesh.cell_patches) - set(names)
        if extra:
            raise SceneError(f"patches: the mesh tags cells with {', '.join(sorted(extra))}, which the scene does not define")
        return [tuple(n for n in names if n in c) for c in mesh.cell_patches]
    cover = [[] for _ in range(mesh.num_elements)]
    for p in patches:
        for e in patch_elements(mesh, p):
            cover[e].append(p.name)
    return [tuple(c) for c in cover]
