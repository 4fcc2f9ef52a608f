"""The FEniCSx back end: the same static and dynamic scenes as verification.direct, solved with dolfinx.

mesh.py     dolfinx mesh from a structured plate mesh, with the cell-orientation check
problem.py  compiled forms (formulation.fenicsx.ufl_plate), per-element data, the DOF map P, assembly
static.py   PETSc SNES Newton inside the shared load stepping and stop test (formulation.algorithms)
dynamic.py  the FEniCSx side (PETSc) of the shared generalized-alpha loop (formulation.algorithms)
modal.py    modal analysis and linear buckling with SLEPc
run.py      run_fenicsx: scene -> result dict (same shape as the direct back end) and field files
"""

from formulation.fenicsx.run import run_fenicsx

__all__ = ["run_fenicsx"]
