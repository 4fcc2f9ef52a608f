"""Eigenfrequencies of the Exudyn peer (optional): the plate verification.peers.exudyn builds for a mechanical
scene (ObjectANCFThinPlate with the scene's A, D and mass per area per volume, the same mesh), its ODE2
eigenvalues by Exudyn's ComputeODE2Eigenvalues about the reference configuration.

The supported coordinates are removed (``constrainedCoordinates``: those the scene's supports name) and the clamp
constraints ignored, so that Exudyn's sparse path (shift-and-invert) applies; its dense path with the
constraints' null-space projection resolves a strip's first eigenvalue only to ~4e-7 (the membrane stiffness
spoils the small eigenvalues' relative accuracy, as a dense solver does in the direct back end).
"""

from __future__ import annotations

import math
import time

import numpy as np

from verification.peers import exudyn as peer

available = peer.available


def _supported_coordinates(scene, mbs, mesh, nodes):
    """Exudyn's ODE2 indices of the supported coordinates (verification.peers.exudyn.supported_masks)."""
    out = []
    for k, mask in peer.supported_masks(scene, mesh).items():
        out += list(mbs.GetNodeODE2Index(nodes[k]) + np.flatnonzero(mask))
    return sorted(int(i) for i in set(out))


def frequencies_exudyn(scene, count):
    """The lowest ``count`` frequencies (Hz) of the scene's plate in Exudyn, and the wall time (s)."""
    t0 = time.perf_counter()
    _, mbs, mesh, nodes, _ = peer._build(scene)
    values, _ = mbs.ComputeODE2Eigenvalues(simulationSettings=peer._settings(), useSparseSolver=True, numberOfEigenvalues=count,
                                           ignoreAlgebraicEquations=True, computeComplexEigenvalues=False, useAbsoluteValues=True,
                                           constrainedCoordinates=_supported_coordinates(scene, mbs, mesh, nodes))
    omega = np.sqrt(np.sort(np.abs(np.asarray(values, dtype=float)))[:count])
    return [float(w) / (2.0 * math.pi) for w in omega], time.perf_counter() - t0
