"""The supports and loads of a scene as geometry on the drawn plate (what ``ancf-plate show`` marks).

A result directory's ``result.json`` holds the scene's tables (formulation.results.scene_entry); from them
:func:`scene_of` parses the Scene, or gives None (an older result without them, or tables that no longer parse:
then nothing is marked).  :func:`marks` places every mark on the plate as drawn, its reference point (x, y)
moved by ``scale`` times the displacement of the nearest sampled point (:class:`Lift`):

- supported edges as polylines along the edge (a symmetry plane dashed), fixed nodes as spheres;
- point loads as one arrow each, line loads as a row of LINE_ARROWS arrows along their span, pressure
  regions as their outlined rectangle with 3 x 3 arrows along the normal (a follower pressure's the drawn one);
  an arrow ends at the point the force acts on, its length ARROW (point loads) or half of it of the plate's
  longer side, whatever the force's size;
- output points as small spheres.

Nothing here draws (no pyvista): formulation.show adds the marks in MARK_COLORS with a legend.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from formulation.physics.scene import SUPPORT_KINDS, parse_scene

#: the colour of each kind of mark, in the legend's order (none near a colour of viridis: >= 0.3 apart in RGB)
MARK_COLORS = {"encastre": "deepskyblue", "clamped": "blue", "pinned": "darkorange", "symmetry": "forestgreen",
               "fix": "saddlebrown", "point load": "red", "line load": "deeppink", "pressure": "magenta",
               "output point": "black"}
#: the legend's words for each kind
MARK_LABELS = {"encastre": "encastre", "clamped": "clamped", "pinned": "pinned", "symmetry": "symmetry plane",
               "fix": "fixed components", "point load": "point load", "line load": "line load",
               "pressure": "pressure region", "output point": "output point"}
#: a point load's arrow length, of the plate's longer side (line-load and pressure arrows: half)
ARROW = 0.12
#: a sphere's radius (output points, fixed nodes), of the plate's longer side
SPHERE = 0.012
#: points along an edge or a side of a pressure region; arrows along a line load's span
EDGE_POINTS = 61
LINE_ARROWS = 7


@dataclass
class Mark:
    """One support or load as drawn: polylines (n, 3), arrows (tail (3,), vector (3,)), sphere centres (3,)."""

    kind: str  # a MARK_COLORS key
    lines: list = field(default_factory=list)
    arrows: list = field(default_factory=list)
    spheres: list = field(default_factory=list)
    dashed: bool = False

    def points(self):
        """Every point of the mark (for placing the legend clear of it)."""
        ends = [p for tail, vec in self.arrows for p in (tail, tail + vec)]
        return np.array([p for ln in self.lines for p in ln] + ends + list(self.spheres), dtype=float).reshape(-1, 3)


def scene_of(result_dir):
    """The Scene of ``result_dir/result.json``'s scene tables, or None (no tables, or they do not parse)."""
    try:
        tables = json.loads((Path(result_dir) / "result.json").read_text())["scene"]["tables"]
        return parse_scene(tables)
    except (OSError, ValueError, KeyError, TypeError, AttributeError, IndexError):  # SceneError is a ValueError
        return None


class Lift:
    """Reference points (x, y) to their place as drawn: (x, y, z0) + scale u of the nearest sampled point; the drawn
    surface's unit normals there (``normal``)."""

    def __init__(self, points, cells, displacement, scale):
        from scipy.spatial import cKDTree  # only when a picture is marked (formulation.show is imported by the meshers)

        self.points, self.u = np.asarray(points, dtype=float), scale * np.asarray(displacement, dtype=float)
        self.tree = cKDTree(self.points[:, :2])
        self.normals = point_normals(self.points + self.u, cells)

    def nearest(self, xy):
        return self.tree.query(np.atleast_2d(np.asarray(xy, dtype=float)))[1]

    def __call__(self, xy):
        xy = np.atleast_2d(np.asarray(xy, dtype=float))
        k = self.nearest(xy)
        return np.column_stack([xy, self.points[k, 2]]) + self.u[k]

    def normal(self, xy):
        return self.normals[self.nearest(xy)]


def point_normals(points, cells):
    """Unit normals at the points of quadrilaterals (C, 4) (counter-clockwise: +z on the flat plate): the mean of the
    adjacent cells' normals (the cross product of the diagonals)."""
    p = points[np.asarray(cells)]
    n = np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 1])
    out = np.zeros_like(points)
    for j in range(4):
        np.add.at(out, np.asarray(cells)[:, j], n)
    return out / np.maximum(np.linalg.norm(out, axis=1, keepdims=True), 1e-300)


def edge_points(edge, length, width, span=None, n=EDGE_POINTS):
    """(n, 2) reference points along an edge ("x=0", "x=L", "y=0", "y=W"), over ``span`` along it (default all)."""
    extent = width if edge.startswith("x") else length
    s = np.linspace(*(span if span is not None else (0.0, extent)), n)
    fixed = np.full(n, 0.0 if edge.endswith("0") else (length if edge.startswith("x") else width))
    return np.column_stack([fixed, s] if edge.startswith("x") else [s, fixed])


def rectangle_points(x, y, n=EDGE_POINTS):
    """A closed polyline (4 n - 3, 2) around the rectangle x by y, counter-clockwise from (x0, y0)."""
    t = np.linspace(0.0, 1.0, n)
    sides = [np.column_stack([x[0] + t * (x[1] - x[0]), np.full(n, y[0])]),
             np.column_stack([np.full(n, x[1]), y[0] + t * (y[1] - y[0])]),
             np.column_stack([x[1] - t * (x[1] - x[0]), np.full(n, y[1])]),
             np.column_stack([np.full(n, x[0]), y[1] - t * (y[1] - y[0])])]
    return np.concatenate([sides[0]] + [s[1:] for s in sides[1:]])


def _arrow(lift, xy, direction, length):
    """(tail, vector) of an arrow of ``length`` along ``direction`` ending at the drawn point of xy."""
    tip = lift(xy)[0]
    vec = length * np.asarray(direction, dtype=float) / np.linalg.norm(direction)
    return tip - vec, vec


def support_marks(scene, lift):
    """The [boundary] edges (one Mark per kind) and the [[boundary.fix]] edges and nodes."""
    out = []
    for kind in SUPPORT_KINDS:
        edges = getattr(scene, kind)
        if edges:
            out.append(Mark(kind, lines=[lift(edge_points(e, scene.length, scene.width)) for e in edges],
                            dashed=kind == "symmetry"))
    if scene.fixes:
        fix = Mark("fix")
        for f in scene.fixes:
            if f.edge is not None:
                fix.lines.append(lift(edge_points(f.edge, scene.length, scene.width)))
            else:
                fix.spheres.append(lift(f.at)[0])
        out.append(fix)
    return out


def load_marks(scene, lift, size):
    """Point loads (an arrow each), line loads (a row of arrows), pressure regions (outline and 3 x 3 arrows)."""
    out = []
    points = [_arrow(lift, ld.at, ld.force, ARROW * size) for ld in scene.point_loads if any(ld.force)]
    if points:
        out.append(Mark("point load", arrows=points))
    lines = [_arrow(lift, xy, ld.force, ARROW * size / 2) for ld in scene.line_loads if any(ld.force)
             for xy in edge_points(ld.edge, scene.length, scene.width, ld.span, LINE_ARROWS)]
    if lines:
        out.append(Mark("line load", arrows=lines))
    if scene.pressure_loads:
        out.append(pressure_mark(scene.pressure_loads, lift, size))
    return out


def pressure_mark(pressures, lift, size):
    """Each region's outline and 3 x 3 arrows along +z (dead) or the drawn normal (follower), pointing as p acts."""
    mark = Mark("pressure")
    for p in pressures:
        mark.lines.append(lift(rectangle_points(p.x, p.y)))
        for fx in (0.25, 0.5, 0.75):
            for fy in (0.25, 0.5, 0.75):
                xy = (p.x[0] + fx * (p.x[1] - p.x[0]), p.y[0] + fy * (p.y[1] - p.y[0]))
                normal = lift.normal(xy)[0] if p.follower else np.array([0.0, 0.0, 1.0])
                if p.value != 0.0:
                    mark.arrows.append(_arrow(lift, xy, np.sign(p.value) * normal, ARROW * size / 2))
    return mark


def marks(scene, points, cells, displacement, scale):
    """Every Mark of ``scene`` on the plate drawn as points + scale displacement (an empty list without a scene)."""
    if scene is None:
        return []
    lift = Lift(points, cells, displacement, scale)
    size = max(scene.length, scene.width)
    out = support_marks(scene, lift) + load_marks(scene, lift, size)
    if scene.outputs:
        out.append(Mark("output point", spheres=[lift(p.at)[0] for p in scene.outputs]))
    return out
