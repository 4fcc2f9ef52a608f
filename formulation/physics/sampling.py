"""The cubic ANCF position field sampled finer than the element grid (field files and pictures).

Each element [x0, x0 + l] x [y0, y0 + w], nodes in paper order 1 (0,0), 2 (1,0), 3 (1,1), 4 (0,1),
is cut into n x n equal sub-rectangles.  At a sub-point (xi, eta) the position is the element's own
interpolation (formulation.physics.shape, DIGEST sec. 2)

    r(xi, eta) = sum_{k=1..4} S_{3k-2} r_k + S_{3k-1} (r_x)_k + S_{3k} (r_y)_k,

and the displacement is u = r - X with X = (x0 + xi l, y0 + eta w, 0).  Sub-points on a shared
element edge are merged into one point: on an edge the Adini field is the cubic Hermite
interpolant of that edge's two nodal values and tangential slopes, so both elements give the same
value there (to rounding; the first element's value is kept).  At each sub-cell centre the local
state g = (r_x, r_y, r_xx, r_yy, r_xy) is returned as well, from which each back end evaluates its
own membrane strain and curvature.

Input from a back end: the reference node coordinates (N, 2), the elements' node ids (E, 4) in paper
order, and per node its 9 coordinates [r, r_x, r_y] (N, 9) (the physical slopes, as the unknowns of
both back ends).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from formulation.physics import shape

#: derivative tables of the centre state g, in its block order
CENTRE_DERIVATIVES = ("x", "y", "xx", "yy", "xy")
#: sub-cells per field frame: the default subdivision keeps about this many (2 to 8 per element edge), so a
#: coarse mesh is drawn smooth and a frame grows with the mesh only where 2 per edge exceed it (4 sub-cells per
#: element).  Measured on 51 frames of a dynamic run of 400 elements (case 4 at 20 x 20): 3 per edge, zlib, Float64
#: 18 MB (Float32 11 MB); the former 8 per edge (40 000 sub-cells), uncompressed, 309 MB
TARGET_SUBCELLS = 4000


def default_subdivisions(num_elements):
    """Sub-rectangles per element edge: about TARGET_SUBCELLS in all, at least 2, at most 8."""
    return int(np.clip(np.sqrt(TARGET_SUBCELLS / max(num_elements, 1)), 2, 8))


def subdivisions(num_elements, requested=None):
    """The scene's ``outputs.fields.subdivisions`` when given, else :func:`default_subdivisions`."""
    return int(requested) if requested else default_subdivisions(num_elements)


@dataclass
class SampledPlate:
    """Sub-points and sub-cells of a plate mesh and the shape-function tables that sample a nodal state."""

    points: np.ndarray  # (P, 3) merged sub-points, reference configuration (z = 0)
    cells: np.ndarray  # (C, 4) sub-cells, point ids counter-clockwise (VTK quad order)
    element: np.ndarray  # (C,) the element of each sub-cell (its position in ``elements``)
    subdivisions: int
    elements: np.ndarray = field(repr=False)  # (E, 4) node ids, paper order
    point_of: np.ndarray = field(repr=False)  # (E, (n+1)^2) merged point id of each element's sub-point
    values: np.ndarray = field(repr=False)  # (E, (n+1)^2, 12) shape functions at the sub-points
    centre: dict = field(repr=False)  # derivative name -> (E, n^2, 12) at the sub-cell centres

    def _coefficients(self, nodal):
        """(E, 12, 3): the elements' coordinates in the order of the shape functions."""
        nodal = np.asarray(nodal, dtype=float)
        return nodal[self.elements].reshape(len(self.elements), 12, 3)

    def interpolate(self, nodal):
        """sum_i S_i q_i at the merged sub-points, (P, 3), of nodal values (N, 9): the position of a state, or
        the displacement of an increment (a mode shape)."""
        r = np.einsum("eps,esc->epc", self.values, self._coefficients(nodal))
        out = np.empty((len(self.points), 3))
        out[self.point_of.ravel()] = r.reshape(-1, 3)  # a merged point: any of its elements (equal values)
        return out

    def displacement(self, nodal):
        """u = r - X at the merged sub-points, (P, 3), of a nodal state (N, 9)."""
        return self.interpolate(nodal) - self.points

    def centre_state(self, nodal):
        """g = (r_x, r_y, r_xx, r_yy, r_xy) at every sub-cell centre, (C, 15), sub-cells in ``cells`` order."""
        q = self._coefficients(nodal)
        g = [np.einsum("eps,esc->epc", self.centre[d], q) for d in CENTRE_DERIVATIVES]
        return np.concatenate(g, axis=-1).reshape(-1, 15)


def _lattice(n, offset):
    """(xi, eta) of an (n + 1 - 2 offset)-point-per-side lattice, xi fastest; offset 0.5: sub-cell centres."""
    t = (np.arange(n + 1 - int(2 * offset)) + offset) / n
    eta, xi = np.meshgrid(t, t, indexing="ij")
    return xi.ravel(), eta.ravel()


def _merge(xy, scale):
    """Merged ids of points closer than 1e-9 of the plate size: (unique points, inverse)."""
    keys = np.round(xy / (1e-9 * scale)).astype(np.int64)
    _, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    return xy[first], inverse.ravel()


def sample_plate(nodes, elements, subdivisions=None):
    """The :class:`SampledPlate` of a mesh: nodes (N, 2), elements (E, 4) paper order; n x n per element."""
    nodes, elements = np.asarray(nodes, dtype=float)[:, :2], np.asarray(elements, dtype=np.int64)
    n = int(subdivisions or default_subdivisions(len(elements)))
    corner = nodes[elements]  # (E, 4, 2)
    origin = corner[:, 0]
    l, w = corner[:, 1, 0] - corner[:, 0, 0], corner[:, 3, 1] - corner[:, 0, 1]
    xi, eta = _lattice(n, 0.0)
    values = shape.tabulate(xi, eta, l, w)[""]
    xc, ec = _lattice(n, 0.5)
    ctab = shape.tabulate(xc, ec, l, w)
    xy = origin[:, None, :] + np.stack([xi[None] * l[:, None], eta[None] * w[:, None]], axis=-1)
    scale = float(np.ptp(nodes, axis=0).max()) or 1.0
    merged, inverse = _merge(xy.reshape(-1, 2), scale)
    point_of = inverse.reshape(len(elements), -1)
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="xy")  # sub-cell (i along xi, j along eta), xi fastest
    k = (j * (n + 1) + i).ravel()
    local = np.stack([k, k + 1, k + n + 2, k + n + 1], axis=1)  # counter-clockwise
    cells = point_of[:, local].reshape(-1, 4)
    points = np.column_stack([merged, np.zeros(len(merged))])
    return SampledPlate(points, cells, np.repeat(np.arange(len(elements)), n * n), n, elements, point_of, values,
                        {d: ctab[d] for d in CENTRE_DERIVATIVES})
