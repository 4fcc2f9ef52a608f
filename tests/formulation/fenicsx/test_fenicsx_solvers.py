"""The FEniCSx back end's linear-solver choice: [analysis] linear_solver and --petsc-options."""

import numpy as np
import pytest

pytest.importorskip("dolfinx")

from mpi4py import MPI  # noqa: E402

from formulation.fenicsx.run import parse_petsc_options, run_fenicsx  # noqa: E402
from formulation.fenicsx.static import default_linear_solver, snes_options  # noqa: E402
from formulation.physics.scene import SceneError, load_scene  # noqa: E402

SCENE = "verification/paper/scenes/case3b.toml"


def scene(**analysis):
    return load_scene(SCENE, {"mesh": {"nx": 12, "ny": 6}, "analysis": {"load_steps": 2, **analysis}})


def test_direct_default_and_iterative_choice():
    comm = MPI.COMM_WORLD
    direct = snes_options(comm, scene().analysis)
    solver = default_linear_solver(comm)
    assert direct["pc_type"] == ("cholesky" if solver == "mumps" else "lu") and direct["pc_factor_mat_solver_type"] == solver
    it = snes_options(comm, scene(linear_solver="iterative").analysis)
    assert it["ksp_type"] == "cg" and it["pc_type"] == "gamg" and "pc_factor_mat_solver_type" not in it
    user = snes_options(comm, scene().analysis, parse_petsc_options("-ksp_type gmres -pc_type ilu"))
    assert user["pc_type"] == "ilu" and "pc_factor_mat_solver_type" not in user  # MUMPS has no ILU
    with pytest.raises(SceneError, match="linear_solver"):
        scene(linear_solver="cholesky")


def test_iterative_solve_gives_the_direct_answer():
    rd, okd = run_fenicsx(scene(), progress=False)
    ri, oki = run_fenicsx(scene(linear_solver="iterative"), progress=False)
    assert okd and oki
    a, b = (np.array(r["steps"][-1]["points"][0]["displacement"]) for r in (rd, ri))
    assert np.linalg.norm(b - a) <= 1e-8 * np.linalg.norm(a)
