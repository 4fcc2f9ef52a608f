"""Paper case 3c (sec. 3.3, Fig. 12): two segmented patches, actuator on top and sensor below, 500 V.

    python -m verification.paper.case3c [--mesh 24x12] [--out DIR]

What the paper shows: the deformed base plate at 500 V on 288 elements (Fig. 12): not a simple
roll about y but a sphere-like shape; the free corners deflect more than the middle of the free
edge, with a clear dent at the plate's centre.

Assumptions (``scenes/case3c.toml``): piezo E = 3.96 GPa as printed for this case (39.6 GPa in
case 3b); plate 0.6 m x 0.4 m; patches over x in [0.1, 0.2] and [0.4, 0.5], the full width; top
layer an actuator at 500 V, bottom an open-circuit sensor with one voltage per element
electrode; 24 x 12 elements, 10 load steps, exact curvature.

What is computed: u of the output points (corner (0.6, 0.4), middle of the free edge, centre) and the
sensor voltages by the FEniCSx product, the direct back end's beside them as the cross-check; the
deformed plate (the cubic field sampled sub x sub per element, formulation.physics.sampling, drawn
with pyvista off-screen, coloured by u_z, the patches outlined, the displacement magnified to 10 % of
the plate's length; title and colour bar by matplotlib) and the nodal displacements from the direct
back end's nodal coordinates (Solution.q: the product's state lives in a cell-wise space, and the
Python API reads it at one point at a time).  Here the corner moves -5.05 mm, the middle of the free
edge -0.02 mm and the centre +0.65 mm: the paper's shape.  Loads and supports are symmetric about y = W/2, and so is the
deformed plate (tested to round-off).
Prints the output points; with ``--out`` writes DIR/fig12_case3c.png and DIR/case3c.json.
"""

from __future__ import annotations

import numpy as np
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize

from formulation.fields import cover_ids
from formulation.physics.sampling import sample_plate
from formulation.physics.scene import load_scene
from formulation.show import add_plate, fit_camera, plotter_for
from verification.direct.model import build_model
from verification.direct.post import nodal_displacements
from verification.paper import CROSS_CHECK, SCENES, cross_check_line, figure_main, solve, with_cross_check
from verification.paper.plotting import axes, save

SCENE = SCENES / "case3c.toml"
PNG = "fig12_case3c.png"


def scene_for(mesh=None, load_steps=None):
    """The case 3c scene; optionally (nx, ny) and another number of load steps."""
    over = {}
    if mesh is not None:
        over["mesh"] = {"nx": mesh[0], "ny": mesh[1]}
    if load_steps is not None:
        over["analysis"] = {"load_steps": load_steps}
    return load_scene(SCENE, over)


def readings(solution):
    """The numbers a solve gives: {"points" ({name: [u_x, u_y, u_z]}), "sensor_voltages" ({layer: [V]})}."""
    return {"points": {name: u.tolist() for name, u in solution.points.items()},
            "sensor_voltages": {layer: v.tolist() for layer, v in solution.sensor_voltages.items()}}


def run(mesh=None, load_steps=None, sub=4):
    """The deformed plate at the full voltage.

    Returns {"corner_uz_m" (the last element's far corner), "outputs" (names), "centre_at",
    "points" ({name: [u_x, u_y, u_z]}), "sensor_voltages" ({layer: [V]}, "sensor_elements" ({layer: element ids}),
    "direct" (the cross-check's "points" and "sensor_voltages"), "difference", "nodes" (N x 2), "nodal_displacement"
    (N x 3), "surface" (the sampled plate for the figure: "points" (P x 3), "cells" (C x 4), "displacement" (P x 3),
    "cover" (C,)), "laminated" (per element: under a patch)}; the last four from the cross-check's nodal coordinates.
    """
    scene = scene_for(mesh, load_steps)
    product, reference = solve(scene), solve(scene, CROSS_CHECK)
    model = build_model(scene)
    q = reference.q
    sp = sample_plate(model.mesh.nodes, model.mesh.elements, sub)
    u = sp.displacement(q)
    corner = int(np.argmax(sp.points[:, 0] + sp.points[:, 1]))  # (L, W)
    surface = {"points": sp.points, "cells": sp.cells, "displacement": u, "cover": cover_ids(model.element_cover)[sp.element]}
    centre = [p for p in scene.outputs if p.name == "centre"]
    data = {"corner_uz_m": float(u[corner, 2]), "outputs": [p.name for p in scene.outputs],
            "centre_at": list(centre[0].at) if centre else None, **readings(product),
            "sensor_elements": {layer: v["elements"] for layer, v in product.result["sensor_voltages"].items()},
            "nodes": model.mesh.nodes.tolist(), "nodal_displacement": nodal_displacements(model, q.ravel()).tolist(),
            "surface": surface, "laminated": [bool(c) for c in model.element_cover]}
    return with_cross_check(data, readings(reference))


def plot(data, path):
    """Fig. 12 counterpart: the deformed plate (displacement magnified to 10 % of the length) drawn by pyvista
    off-screen, coloured by u_z in mm, the patches outlined; title and colour bar by matplotlib (VTK's text
    rendering aborts in a process that has loaded dolfinx 0.5.2, as the verification report may have)."""
    surf = data["surface"]
    u = surf["displacement"]
    length = float(np.ptp(surf["points"][:, 0]))
    scale = 0.1 * length / max(np.abs(u).max(), 1e-300)
    uz = 1e3 * u[:, 2]
    pv, plotter = plotter_for((1000, 700))
    try:
        add_plate(pv, plotter, surf["points"] + scale * u, surf["cells"], uz, surf["cover"], bar=False)
        fit_camera(plotter, None, "iso")
        img = plotter.screenshot(return_img=True)
    finally:
        plotter.close()
    fig, ax = axes(f"Case 3c at 500 V (paper Fig. 12); displacement x {scale:.3g}, patches outlined", "", "", size=(8, 5.6))
    ax.imshow(img)
    ax.set_axis_off()
    bar = fig.colorbar(ScalarMappable(Normalize(uz.min(), uz.max()), cmap="viridis"), ax=ax, shrink=0.7)
    bar.set_label("u_z (mm)")
    save(fig, path)


def summary(data):
    lines = [f"{name:14s} u = ({u[0]:+.5e}, {u[1]:+.5e}, {u[2]:+.5e}) m" for name, u in data["points"].items()]
    volts = [v for layer in data["sensor_voltages"].values() for v in layer]
    return lines + [f"sensor voltages {min(volts):+.3f} to {max(volts):+.3f} V",
                    cross_check_line(data, {"points": "output points", "sensor_voltages": "sensor voltages"})]


def main(argv=None):
    return figure_main(argv, "case3c", __doc__, run, plot, PNG, summary,
                       saved=lambda data: {k: v for k, v in data.items() if k != "surface"})


if __name__ == "__main__":
    main()
