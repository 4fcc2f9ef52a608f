"""``ancf-plate show``: the deformed plate of a result directory in pyvista, coloured by a field.

Reads the field files of formulation.fields (``plate.vtu`` of a static run, ``plate.pvd`` of a dynamic
one, else ``modes.pvd``: ``--step`` picks a mode), moves every point by ``scale`` times its ``displacement`` and colours the surface by a field:

    displacement (magnitude, m), ux, uy, uz      point data
    sensor_voltage (V), laminated, has_sensor, element, cover       cell data
    membrane_strain, curvature (magnitude), and their components NAME_xx, NAME_yy, NAME_xy, where written

The regions of equal patch cover (the ``cover`` field) are outlined in black, the plate's edge in grey.
Output: ``-o FILE.png`` a picture, ``-o FILE.gif`` / ``.mp4`` every recorded time of a dynamic run (mp4
needs imageio-ffmpeg); without ``-o`` an interactive window where there is a display (DISPLAY or
WAYLAND_DISPLAY), else the picture ``RESULT_DIR/show.png`` rendered off-screen.  Every problem with
the inputs is a SceneError (one line, exit 2) before anything is drawn.
"""

from __future__ import annotations

import importlib.util
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from formulation.fields import read_frames
from formulation.physics.scene import SceneError

COMPONENTS = {"displacement": ("ux", "uy", "uz"), "membrane_strain": ("xx", "yy", "xy"), "curvature": ("xx", "yy", "xy")}
UNITS = {"displacement": "m", "ux": "m", "uy": "m", "uz": "m", "sensor_voltage": "V", "curvature": "1/m"}
ANIMATIONS = (".gif", ".mp4")
WINDOW = (1024, 768)


@dataclass
class Shown:
    """What was drawn: the file, the frames, the field and its colour range (for the caller and the tests)."""

    path: Path
    frames: list
    field: str
    clim: tuple
    out: Path | None


def field_files(result_dir):
    """plate.pvd, plate.vtu or modes.pvd (mode shapes) of a result directory (SceneError naming the problem)."""
    d = Path(result_dir)
    if not d.is_dir():
        raise SceneError(f"show: {result_dir} is not a directory")
    for name in ("plate.pvd", "plate.vtu", "modes.pvd"):
        if (d / name).is_file():
            return d / name
    raise SceneError(f"show: {result_dir} has no field file (plate.vtu or plate.pvd: a finished `ancf-plate run --out`)")


def available(fields):
    """The names ``--field`` accepts for these fields."""
    names = []
    for name, arr in fields.items():
        names.append(name)
        if name in COMPONENTS and np.ndim(arr) == 2:
            suffixes = COMPONENTS[name]
            names += list(suffixes) if name == "displacement" else [f"{name}_{s}" for s in suffixes]
    return names


def field_values(fields, name):
    """The scalar array of ``--field name``: a scalar field, a vector's magnitude or one component."""
    if name in fields:
        arr = np.asarray(fields[name], dtype=float)
        return np.linalg.norm(arr, axis=1) if arr.ndim == 2 else arr
    for base, suffixes in COMPONENTS.items():
        labels = suffixes if base == "displacement" else [f"{base}_{s}" for s in suffixes]
        if name in labels and base in fields:
            return np.asarray(fields[base], dtype=float)[:, labels.index(name)]
    raise KeyError(name)


def _check(frames, path, field, scale, step, out):
    """Refuse bad arguments (SceneError); returns the frame indices to draw."""
    if not (isinstance(scale, (int, float)) and math.isfinite(scale) and scale >= 0):
        raise SceneError(f"--scale: must be a finite number >= 0, got {scale}")
    fields = frames[0][2][2]
    if field not in available(fields):
        raise SceneError(f"--field: {field!r} is not in {path} (available: {', '.join(available(fields))})")
    suffix = Path(out).suffix.lower() if out is not None else ".png"
    if suffix not in (".png", *ANIMATIONS):
        raise SceneError(f"-o: {out}: the picture is .png, an animation .gif or .mp4")
    if out is not None and not Path(out).absolute().parent.is_dir():
        raise SceneError(f"-o: {out}: {Path(out).absolute().parent} is not a directory")
    if suffix in ANIMATIONS:
        if step is not None:
            raise SceneError("--step: an animation (-o .gif/.mp4) shows every recorded time; leave --step out")
        if len(frames) < 2:
            raise SceneError(f"-o: {out}: an animation needs a dynamic result (plate.pvd), {path.name} holds one state")
        if suffix == ".mp4" and importlib.util.find_spec("imageio_ffmpeg") is None:
            raise SceneError(f"-o: {out}: mp4 needs imageio-ffmpeg (pip install imageio-ffmpeg), or write a .gif")
        return list(range(len(frames)))
    n = len(frames)
    k = n - 1 if step is None else step
    if not -n <= k < n:
        raise SceneError(f"--step: {step} is out of range: {path.name} holds {n} state(s), steps 0..{n - 1} (or -1 the last)")
    return [k % n]


def has_display():
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def has_pyvista():
    """Whether the optional picture dependency is installed (tools/setup.sh installs it with numpy pinned)."""
    return importlib.util.find_spec("pyvista") is not None


def plotter_for(window=WINDOW, interactive=False):
    """(pyvista, a Plotter): off-screen unless ``interactive`` (then a window on the display).
    Without pyvista a SceneError (one line, exit 2) says how to get it."""
    if not has_pyvista():
        raise SceneError("pictures need pyvista: run tools/setup.sh (it installs pyvista with Debian's numpy pinned)")
    if not interactive:  # VTK's wheels: render with EGL, not via an X server that is not there
        os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    import pyvista as pv  # the optional picture dependency (pyproject: [project.optional-dependencies] show), slow to import
    from vtkmodules.vtkRenderingCore import vtkMapper

    vtkMapper.SetResolveCoincidentTopologyToPolygonOffset()  # outlines drawn on the surface stay visible
    return pv, pv.Plotter(off_screen=not interactive, window_size=list(window))


def _surface(pv, points, cells):
    faces = np.column_stack([np.full(len(cells), 4), cells]).ravel()
    return pv.PolyData(np.array(points, dtype=float), faces)


def _outlines(pv, mesh, cover):
    """Boundary lines of each region of equal patch cover (cover > 0), and of the whole plate."""
    lines = []
    for k in np.unique(cover[cover > 0]):
        region = mesh.extract_cells(np.flatnonzero(cover == k)).extract_surface(algorithm="dataset_surface")
        lines.append(region.extract_feature_edges(boundary_edges=True, feature_edges=False, manifold_edges=False,
                                                  non_manifold_edges=False))
    edge = mesh.extract_feature_edges(boundary_edges=True, feature_edges=False, manifold_edges=False, non_manifold_edges=False)
    return lines, edge


def _caption(field, label, t, many):
    unit = UNITS.get(field) or UNITS.get(field.split("_")[0], "")
    when = label if label else (f"t = {t:.6g} s" if many else "")
    return f"{field}" + (f" [{unit}]" if unit else "") + (f"   {when}" if when else "")


def add_plate(pv, plotter, points, cells, values, cover=None, view="iso", bar=True, **style):
    """Add a plate surface (points (P, 3) as drawn, quadrilaterals (C, 4)) coloured by ``values`` (P or C), the
    regions of equal ``cover`` (C,) outlined, its edge in grey; ``style``: pyvista add_mesh options (clim, cmap, ...).
    Returns the surface."""
    mesh = _surface(pv, points, cells)
    values = np.asarray(values)
    (mesh.point_data if len(values) == mesh.n_points and len(values) != mesh.n_cells else mesh.cell_data)["values"] = values
    style = {"cmap": "viridis", "lighting": view != "top", **style}  # top: a map, the colours are the colour map's
    plotter.add_mesh(mesh, scalars="values", show_scalar_bar=bar,
                     scalar_bar_args={"title": "", "position_x": 0.25, "position_y": 0.03, "width": 0.5}, **style)
    lines, edge = _outlines(pv, mesh, np.zeros(mesh.n_cells, dtype=int) if cover is None else np.asarray(cover, dtype=int))
    for ln in lines:
        plotter.add_mesh(ln, color="black", line_width=3, lighting=False)
    plotter.add_mesh(edge, color="grey", line_width=2, lighting=False)
    return mesh


def _draw(pv, plotter, frame, field, scale, clim, view, annotate, many):
    """Add one frame's deformed, coloured plate and its outlines to the plotter (cleared first)."""
    t, label, (points, cells, fields, _) = frame
    plotter.clear()
    mesh = add_plate(pv, plotter, points + scale * np.asarray(fields["displacement"]), cells, field_values(fields, field),
                     fields.get("cover"), view, bar=annotate, clim=clim)
    if annotate:
        plotter.add_text(_caption(field, label, t, many), font_size=11)
    return mesh


def fit_camera(plotter, bounds, view, fill=0.9):
    """Isometric view fitted to the plate, or a top view in parallel projection whose plate fills ``fill``."""
    if view != "top":
        plotter.view_isometric()
        plotter.reset_camera()
        return
    plotter.view_xy()
    plotter.enable_parallel_projection()
    w, h = plotter.window_size
    lx, ly = bounds[1] - bounds[0], bounds[3] - bounds[2]
    plotter.reset_camera()
    plotter.camera.focal_point = ((bounds[0] + bounds[1]) / 2, (bounds[2] + bounds[3]) / 2, 0.0)
    plotter.camera.position = (plotter.camera.focal_point[0], plotter.camera.focal_point[1], max(lx, ly) * 10)
    plotter.camera.parallel_scale = max(ly, lx * h / w) / (2 * fill)


def show(result_dir, out=None, field="displacement", scale=1.0, step=None, view="iso", annotate=True, window=WINDOW):
    """Draw the result (see the module docstring); returns a :class:`Shown`.  ``view`` "iso" (the command) or
    "top" (a flat map in parallel projection, the plate filling 90 % of the window's narrower fit)."""
    path = field_files(result_dir)
    try:
        frames = read_frames(path)
    except (OSError, ValueError, KeyError, AttributeError, TypeError, SyntaxError) as exc:  # SyntaxError: XML
        raise SceneError(f"show: cannot read {path} ({exc})") from None
    if not frames:
        raise SceneError(f"show: {path} holds no state")
    chosen = _check(frames, path, field, scale, step, out)
    interactive = out is None and has_display()

    values = np.concatenate([field_values(frames[k][2][2], field) for k in chosen])
    clim = (float(values.min()), float(values.max()))
    target = None if interactive else Path(out if out is not None else Path(result_dir) / "show.png")
    pv, plotter = plotter_for(window, interactive)
    try:
        _render(pv, plotter, [frames[k] for k in chosen], field, scale, clim, view, annotate, target)
    finally:
        plotter.close()
    return Shown(path, chosen, field, clim, target)


def _render(pv, plotter, frames, field, scale, clim, view, annotate, target):
    many = len(frames) > 1 or frames[0][1] is not None or frames[0][0] != 0.0
    animate = target is not None and target.suffix.lower() in ANIMATIONS
    if animate:
        (plotter.open_movie(str(target), framerate=10) if target.suffix.lower() == ".mp4" else plotter.open_gif(str(target), fps=10))
    for k, frame in enumerate(frames):
        mesh = _draw(pv, plotter, frame, field, scale, clim, view, annotate, many)
        if k == 0:
            fit_camera(plotter, mesh.bounds, view)
        if animate:
            plotter.write_frame()
    if target is None:
        plotter.show()
    elif not animate:
        plotter.screenshot(str(target))
