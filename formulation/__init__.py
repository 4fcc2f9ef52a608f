"""ancf-plate: large-deformation piezoelectric laminated thin plates with the absolute nodal coordinate formulation.

The Python API (formulation.api):

    from formulation import read_scene, Simulation
    sim = Simulation(read_scene("demos/starter.toml"))        # FEniCSx (dolfinx + PETSc); backend="direct": the reference
    uh = sim.solve()
    uh.displacement_at(0.3, 0.02), uh.sensor_voltages, uh.u   # numbers, voltages by layer, the dolfinx Function

Nothing here imports dolfinx or numba: a Simulation loads its back end when it is built.
"""

from formulation._version import __version__
from formulation.api import Mode, SceneError, Simulation, Solution, SolveFailed, read_scene

__all__ = ["Mode", "SceneError", "Simulation", "Solution", "SolveFailed", "__version__", "read_scene"]
