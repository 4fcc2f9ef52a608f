"""The FEniCSx back end: the same static and dynamic scenes as verification.direct, solved with dolfinx.

mesh.py     dolfinx mesh from a structured plate mesh, with the cell-orientation check
problem.py  compiled forms (formulation.fenicsx.ufl_plate), per-element data, the DOF map P, assembly
solve.py    PETSc SNES Newton with load stepping, cut-back and regrowth (as verification.direct.static)
dynamic.py  generalized alpha with modified Newton, step for step as verification.direct.dynamic
run.py      run_fenicsx: scene -> result dict (same shape as the direct back end) and field files
"""

from formulation.fenicsx.run import run_fenicsx

__all__ = ["run_fenicsx"]
