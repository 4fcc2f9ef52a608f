"""An independent peer: Exudyn's ANCF thin plate (ObjectANCFThinPlate on NodePointSlope12 nodes).

Optional extra (``pip install exudyn``; it installs beside Debian's numpy).  Mechanical only: the
scene's laminate enters as its A and D matrices (exact for the symmetric stacks used here, B = 0),
supports clamp r, r_x, r_y of the edge nodes, point loads act at nodes, Gauss 5 x 5 (full
integration), the static solver takes the scene's load steps.  Exudyn's curvature measure
differs from the paper's three forms, so agreement is to discretisation error, not round-off.
"""

from __future__ import annotations

import time

import numpy as np

from formulation.physics import shape
from meshes.structured import element_patches, scene_mesh


def available():
    try:
        import exudyn  # noqa: F401
    except ImportError:
        return False
    return True


def solve_static_exudyn(scene, newton_tolerance=1e-10):
    """Static solve of a mechanical scene with Exudyn; returns (output-point displacements, wall seconds)."""
    import exudyn as exu
    import exudyn.itemInterface as eii
    from exudyn.shells import AddClampToGround

    if scene.has_piezo:
        raise ValueError("the Exudyn peer is mechanical only; the scene has piezo layers")

    mesh = scene_mesh(scene)
    cover = element_patches(mesh, scene.patches)
    t0 = time.perf_counter()
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    nodes = []
    for x, y in mesh.nodes:  # our node order = Exudyn's (x fastest)
        nodes.append(mbs.AddNode(eii.NodePointSlope12(referenceCoordinates=[x, y, 0, 1, 0, 0, 0, 1, 0])))
    for e, c in enumerate(cover):
        sec = scene.section_of(c)
        A, D = exu.Matrix3DList(), exu.Matrix3DList()
        A.Append(sec.A)
        D.Append(sec.D)
        n = mesh.elements[e]  # paper order = Exudyn's counter-clockwise order
        mbs.AddObject(eii.ObjectANCFThinPlate(nodeNumbers=[nodes[k] for k in n], thickness=sum(l.thickness for l in sec.layers),
                                              strainCoefficients=A, curvatureCoefficients=D,
                                              density=sec.mass_per_area or 0.0, useReducedOrderIntegration=0))
    for edge in scene.clamped:
        for k in mesh.nodes_on_edge(edge, scene.length, scene.width):
            AddClampToGround(mbs, nodes[k])
    for edge in scene.pinned:
        for k in mesh.nodes_on_edge(edge, scene.length, scene.width):
            AddClampToGround(mbs, nodes[k], [1, 1, 1, 0, 0, 0, 0, 0, 0])
    for load in scene.point_loads:
        k = int(np.argmin(np.linalg.norm(mesh.nodes - np.array(load.at), axis=1)))
        if np.linalg.norm(mesh.nodes[k] - np.array(load.at)) > 1e-9 * scene.length:
            raise ValueError(f"the Exudyn peer needs point loads at nodes; {load.at} is not one")
        marker = mbs.AddMarker(eii.MarkerNodePosition(nodeNumber=nodes[k]))
        mbs.AddLoad(eii.LoadForceVector(markerNumber=marker, loadVector=list(load.force)))
    mbs.Assemble()
    settings = exu.SimulationSettings()
    settings.staticSolver.numberOfLoadSteps = scene.analysis.load_steps
    settings.staticSolver.newton.relativeTolerance = newton_tolerance
    settings.staticSolver.newton.absoluteTolerance = 1e-12
    settings.staticSolver.newton.maxIterations = 50
    settings.linearSolverType = exu.LinearSolverType.EigenSparse
    settings.solutionSettings.writeSolutionToFile = False
    settings.displayComputationTime = False
    settings.displayStatistics = False
    settings.staticSolver.verboseMode = 0
    ok = mbs.SolveStatic(settings) if hasattr(mbs, "SolveStatic") else exu.SolveStatic(mbs, settings)
    wall = time.perf_counter() - t0
    if ok is False:
        raise RuntimeError("Exudyn static solve did not converge")
    out = {}
    for p in scene.outputs:
        e, xi, eta = mesh.locate(p.at)

        vals = shape.tabulate(np.array([xi]), np.array([eta]), mesh.l[e:e + 1], mesh.w[e:e + 1])[""][0, 0]
        q = np.array([mbs.GetNodeOutput(nodes[k], exu.OutputVariableType.Coordinates) for k in mesh.elements[e]])
        q_ref = np.array([[*mesh.nodes[k], 0, 1, 0, 0, 0, 1, 0] for k in mesh.elements[e]])
        qe = (q + q_ref).reshape(12, 3)
        out[p.name] = vals @ qe - np.array([p.at[0], p.at[1], 0.0])
    return out, wall
