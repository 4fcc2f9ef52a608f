"""Paper case 3c (sec. 3.3, Fig. 12): two segmented patches, actuator on top and sensor below, 500 V.

    python -m verification.paper.case3c [--mesh 24x12] [--out DIR]

What the paper shows: the deformed base plate at 500 V on 288 elements (Fig. 12): not a simple
roll about y but a sphere-like shape; the free corners deflect more than the middle of the free
edge, with a clear dent at the plate's centre.

Assumptions (``scenes/case3c.toml``): piezo E = 3.96 GPa as printed for this case (39.6 GPa in
case 3b); plate 0.6 m x 0.4 m; patches over x in [0.1, 0.2] and [0.4, 0.5], the full width; top
layer an actuator at 500 V, bottom an open-circuit sensor with one voltage per element
electrode; 24 x 12 elements, 10 load steps, exact curvature.

What is computed (direct back end): the deformed plate (positions sampled sub x sub per element,
drawn in 3-D with matplotlib: pyvista is not packaged for Debian 12), u of the output points
(corner (0.6, 0.4), middle of the free edge, centre), the nodal displacements and the sensor
voltages.  Here the corner moves -5.05 mm, the middle of the free edge -0.02 mm and the centre
+0.65 mm: the paper's shape.  Loads and supports are symmetric about y = W/2, and so is the
deformed plate (tested to round-off).
Prints the output points; with ``--out`` writes DIR/fig12_case3c.png and DIR/case3c.json.
"""

from __future__ import annotations

import numpy as np

from formulation.physics import shape
from formulation.physics.scene import load_scene
from verification.direct.model import build_model
from verification.direct.post import nodal_displacements
from verification.direct.run import result_of
from verification.direct.static import solve_static
from verification.paper import SCENES, figure_main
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


def deformed_surface(model, q, sub):
    """Positions r (E, (sub + 1)^2, 3) on a sub x sub grid of every element (xi fastest last)."""
    mesh = model.mesh
    s = np.linspace(0.0, 1.0, sub + 1)
    xi, eta = np.meshgrid(s, s, indexing="ij")
    N = shape.tabulate(xi.ravel(), eta.ravel(), mesh.l, mesh.w)[""]  # (E, P, 12)
    qe = q[(9 * mesh.elements[:, :, None] + np.arange(9)).reshape(-1, 36)].reshape(-1, 12, 3)
    return np.einsum("epa,eai->epi", N, qe)


def run(mesh=None, load_steps=None, sub=4):
    """The deformed plate at the full voltage.

    Returns {"corner_uz_m" (the last element's far corner), "outputs" (names), "centre_at",
    "points" ({name: [u_x, u_y, u_z]}), "sensor_voltages" (as in result.json), "nodes" (N x 2),
    "nodal_displacement" (N x 3), "surface" (array (E, (sub + 1)^2, 3), for the figure),
    "laminated" (per element: under a patch)}.
    """
    scene = scene_for(mesh, load_steps)
    model = build_model(scene)
    res = solve_static(scene, model, progress=False)
    q = res.system.split(res.u)[0]
    r = deformed_surface(model, q, sub)
    result = result_of(scene, res)
    centre = [p for p in scene.outputs if p.name == "centre"]
    return {"corner_uz_m": float(r[-1, -1, 2]), "outputs": [p.name for p in scene.outputs],
            "centre_at": list(centre[0].at) if centre else None,
            "points": {p["name"]: p["displacement"] for p in result["steps"][-1]["points"]},
            "sensor_voltages": result["sensor_voltages"], "nodes": model.mesh.nodes.tolist(),
            "nodal_displacement": nodal_displacements(model, q).tolist(), "surface": r,
            "laminated": [bool(c) for c in model.element_cover]}


def plot(data, path):
    """Fig. 12 counterpart: the deformed plate in 3-D, the patches in blue."""
    fig, ax = axes("Case 3c at 500 V (paper Fig. 12); blue: patches", "x (m)", "y (m)", zlabel="z (mm)", size=(7, 5))
    r = data["surface"]
    side = int(round(np.sqrt(r.shape[1])))
    for e in range(r.shape[0]):
        R = r[e].reshape(side, side, 3)
        ax.plot_surface(R[..., 0], R[..., 1], 1e3 * R[..., 2], color="tab:blue" if data["laminated"][e] else "lightgray",
                        linewidth=0, antialiased=False, shade=True)
    save(fig, path)


def summary(data):
    lines = [f"{name:14s} u = ({u[0]:+.5e}, {u[1]:+.5e}, {u[2]:+.5e}) m" for name, u in data["points"].items()]
    volts = [v for layer in data["sensor_voltages"].values() for v in layer["voltages"]]
    return lines + [f"sensor voltages {min(volts):+.3f} to {max(volts):+.3f} V"]


def main(argv=None):
    return figure_main(argv, "case3c", __doc__, run, plot, PNG, summary,
                       saved=lambda data: {k: v for k, v in data.items() if k != "surface"})


if __name__ == "__main__":
    main()
