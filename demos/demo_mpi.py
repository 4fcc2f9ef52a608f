"""A larger plate under MPI: a simply supported 2 m x 1 m plate on 64 x 32 elements against Navier's series.

    mpirun -n 2 .venv/bin/python demos/demo_mpi.py [--json FILE]     (as root: OMPI_ALLOW_RUN_AS_ROOT=1
    .venv/bin/python demos/demo_mpi.py                                 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1)

Every rank runs this same script: building, solving and displacement_at are collective; only rank 0 prints and
writes.  The numbers are those of the serial run to round-off (the test checks 1e-8).
"""

import argparse
import json
import tomllib

from mpi4py import MPI

from formulation.api import Simulation
from verification.analytic.plates import navier_winkler, plate_rigidity

# The scene as its TOML file would hold it.  Small load: w / h ~ 5e-3, so the plate is linear (membrane
# stiffening ~ (w / h)^2 ~ 3e-5) and Kirchhoff's D lap^2 w = q holds; simply supported on every edge: w = 0 and its
# slope along the edge ([[boundary.fix]] uz), the in-plane rigid-body motion held at two corners.
SCENE = """
title = "simply supported 2:1 plate, uniform pressure, 64 x 32 elements"
plate = { length = 2.0, width = 1.0 }
materials.steel = { youngs_modulus = 200e9, poisson_ratio = 0.3 }
laminate.base = { material = "steel", thickness = 0.01 }
mesh = { nx = 64, ny = 32 }
loads.pressure = [{ value = 100.0 }]
analysis = { load_steps = 1, curvature = "exact" }
boundary.fix = [{ edge = "x=0", components = ["uz"] }, { edge = "x=L", components = ["uz"] },
                { edge = "y=0", components = ["uz"] }, { edge = "y=W", components = ["uz"] },
                { at = [0.0, 0.0], components = ["ux", "uy"] }, { at = [2.0, 0.0], components = ["uy"] }]
outputs.points = [{ name = "centre", at = [1.0, 0.5] }, { name = "quarter", at = [0.5, 0.25] }]
"""


def main(comm=MPI.COMM_WORLD):
    data = tomllib.loads(SCENE)
    # PETSc options of the linear solves (over the defaults): MUMPS's LU instead of its LDL^T of the symmetric tangent
    petsc_options = {"ksp_type": "preonly", "pc_type": "lu", "pc_factor_mat_solver_type": "mumps"}
    sim = Simulation(data, comm=comm, petsc_options=petsc_options, progress=False)
    uh = sim.solve()
    a, b = sim.get("plate.length"), sim.get("plate.width")
    D = plate_rigidity(200e9, 0.3, sim.get("laminate.base.thickness"))
    q = sim.get("loads.pressure[0].value")
    numbers = {"ranks": comm.size, "cells_per_rank": uh.result["mpi"]["cells_per_rank"]}
    for name, (x, y) in (("centre", (a / 2, b / 2)), ("quarter", (a / 4, b / 4))):
        w = float(uh.displacement_at(x, y)[2])  # collective: every rank calls it
        # Navier: w = sum_{m, n odd} 16 q / (pi^2 m n) sin(m pi x / a) sin(n pi y / b) / (D pi^4 ((m/a)^2 + (n/b)^2)^2)
        w_ref = navier_winkler(a, b, D, 0.0, q, x, y)
        numbers[name] = {"w": w, "navier": w_ref, "error": w / w_ref - 1}
        if comm.rank == 0:
            print(f"{name} ({x:g}, {y:g}): w = {w:.10e} m, Navier {w_ref:.10e} m, error {w / w_ref - 1:+.3e}")
    numbers["unknowns"] = uh.result["unknowns"]
    if comm.rank == 0:
        print(f"{comm.size} rank(s), cells per rank {numbers['cells_per_rank']}; solve {uh.timing['total']:.2f} s")
    return numbers


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", help="rank 0 writes the numbers here")
    args = parser.parse_args()
    numbers = main()
    if args.json and MPI.COMM_WORLD.rank == 0:
        with open(args.json, "w") as f:
            json.dump(numbers, f)
