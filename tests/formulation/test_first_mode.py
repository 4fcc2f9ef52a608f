"""``check`` on a dynamic scene: the time steps per period of the first mode (formulation.first_mode).

The reference is Euler-Bernoulli's first frequency of a cantilever, f1 = 1.8751^2 / (2 pi L^2) sqrt(EI / (rho A)),
for an aluminium strip 0.3 m x 0.03 m x 1 mm with nu = 0 (so that the plate's bending stiffness per width E h^3 / 12
is the beam's EI / b): 9.139131 Hz.  Measured: 9.139128 Hz on the own 30 x 2 mesh, 9.139131 Hz on the 64 x 4 grid
coarsened from 600 x 4 and on the gmsh copy (3e-7); the tolerances are the printed digits' (f1 to 5, the steps
to 4).  The estimate must keep a patch edge (x = 0.16) on its coarse grid, and say why there is no estimate on a
plate without supports.
"""

from __future__ import annotations

import copy
import math
import re

import pytest

from formulation.first_mode import ESTIMATE_ELEMENTS, coarse_scene, fewest_divisions
from formulation.physics.scene import parse_scene
from tests.cli_runner import run_cli
from tests.toml_text import dumps

L, B, H, E, RHO, DT = 0.3, 0.03, 1e-3, 70e9, 2700.0, 1e-4
STRIP = {
    "title": "cantilever strip", "plate": {"length": L, "width": B},
    "materials": {"al": {"youngs_modulus": E, "poisson_ratio": 0.0, "density": RHO}},
    "laminate": {"base": {"material": "al", "thickness": H}},
    "mesh": {"nx": 30, "ny": 2}, "boundary": {"clamped": ["x=0"]},
    "loads": {"point": [{"at": [L, B / 2], "force": [0.0, 0.0, -1e-3]}]},  # not in the estimate (the reference state)
    "analysis": {"kind": "dynamic", "end_time": 0.01, "time_step": DT},
}
F1 = 1.875104068711961**2 / (2 * math.pi * L**2) * math.sqrt(E * B * H**3 / 12 / (RHO * B * H))
LINE = re.compile(r"first mode \(estimate\): f1 = ([0-9.e+-]+) Hz, period ([0-9.e+-]+) s = ([0-9.e+-]+) time steps per period")


def _check(tmp_path, data):
    path = tmp_path / "strip.toml"
    path.write_text(dumps(data))
    done = run_cli(["check", path], cpu_seconds=30)
    assert done.code == 0, done.stderr
    return done.stdout


@pytest.mark.parametrize("mesh, where", [
    ({"nx": 30, "ny": 2}, "the scene's mesh (60 elements)"),
    ({"nx": 600, "ny": 4}, "a coarser structured 64 x 4 copy of the scene's 600 x 4 mesh"),
    ({"mesher": "gmsh", "nx": 300, "ny": 4}, "a coarser gmsh copy of the scene's mesh (target 64 x 7)"),
])
def test_steps_per_period_of_a_cantilever_strip_are_euler_bernoullis(tmp_path, mesh, where):
    out = _check(tmp_path, {**STRIP, "mesh": mesh})
    f1, period, steps = map(float, LINE.search(out).groups())
    assert f1 == pytest.approx(F1, rel=1e-4) and period == pytest.approx(1 / F1, rel=1e-3)
    assert steps == pytest.approx(1 / (F1 * DT), rel=1e-3)  # 1094
    assert f"unloaded reference state (no prestress, small amplitude), open electrodes, on {where}" in out


def test_the_coarse_grid_keeps_every_patch_edge():
    assert fewest_divisions(600, 0.3, [0.16, 0.26], 64) == 75  # 0.16 m = 40 of 75 divisions of 4 mm
    assert fewest_divisions(600, 0.3, [0.16, 0.26], 50) == 60  # 32 of 60 divisions of 5 mm
    assert fewest_divisions(30, 0.3, [0.1234], 5) == 30  # no coarser grid has it: the scene's own
    data = copy.deepcopy(STRIP)
    data["mesh"] = {"nx": 600, "ny": 4}
    data["patches"] = [{"name": "p", "x": [0.16, 0.26], "y": [0.0, B], "top": {"material": "al", "thickness": 1e-4}}]
    coarse, _ = coarse_scene(parse_scene(data), 2400)
    assert (coarse.mesh.nx, coarse.mesh.ny) == (75, 4) and coarse.mesh.nx * coarse.mesh.ny <= 2 * ESTIMATE_ELEMENTS


def test_a_free_plate_has_no_estimate(tmp_path):
    out = _check(tmp_path, {**STRIP, "boundary": {}, "loads": {}, "analysis": {**STRIP["analysis"], "initial_velocity": [0, 0, 1.0]}})
    assert "first mode: not estimated (no supports: the first modes are rigid-body motions (f = 0))" in out
    assert not LINE.search(out)


@pytest.mark.parametrize("boundary", [{"symmetry": ["x=0"]}, {"fix": [{"edge": "x=0", "components": ["uz"]}]}])
def test_a_mechanism_has_no_estimate(tmp_path, boundary):
    """A strip held only by a symmetry plane or by w = 0 on an edge can turn rigidly: its f1 is round-off (1e-5 of
    the bending scale sqrt(D / (rho h)) / (2 pi L^2) = F1 / 1.875^2), which is no time step."""
    out = _check(tmp_path, {**STRIP, "boundary": boundary})
    scale = F1 / 1.875104068711961**2
    assert f"first mode: not estimated (no first frequency above 0.001 of the plate's bending scale sqrt(D / (rho h)) " \
           f"/ (2 pi L^2) = {scale:.4g} Hz" in out and "the supports leave a mechanism" in out
    assert not LINE.search(out)
