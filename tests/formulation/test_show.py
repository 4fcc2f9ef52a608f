"""``ancf-plate show`` (formulation.show) off-screen: pictures of a static and a dynamic result.

The command's picture (isometric, with captions) must show the plate in many colours over a part of the
window.  The flat top view (``view="top"``, scale 0, no lighting, no captions) is checked against the
geometry: the plate's pixels fill the fraction of the window that the camera fit implies (the plate
0.6 m x 0.4 m filling 90 % of the narrower fit), and the colour of the pixel at sampled plate points is
the colour map's colour of the field there (the nearest sampled point's value, 6 % of the range; measured
2.2 % over 1000 points, the sub-point spacing).  An
animation of a dynamic run has one frame per recorded time.  Every picture is drawn in a fresh
interpreter (the command's own situation): VTK's text rendering aborts in a process that has loaded
dolfinx 0.5.2, as the test session has (measured: std::bad_alloc).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

pv = pytest.importorskip("pyvista")
imageio = pytest.importorskip("imageio.v3")

from matplotlib import colormaps  # noqa: E402

from formulation.fields import read_frames  # noqa: E402
from formulation.physics.scene import load_scene  # noqa: E402
from tests.cli_runner import REPO, run_cli  # noqa: E402
from verification.direct.run import run_direct  # noqa: E402

SCENES = REPO / "verification/paper/scenes"
DYNAMIC = {"mesh": {"nx": 4, "ny": 2}, "analysis": {"end_time": 0.006}}  # case 4: 6 steps of 1 ms
L, W = 0.6, 0.4  # the plate of cases 3a and 4


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("show")
    assert run_direct(load_scene(f"{SCENES}/case3a.toml"), out=tmp / "static", progress=False)[1]
    assert run_direct(load_scene(f"{SCENES}/case4.toml", DYNAMIC), out=tmp / "dynamic", progress=False)[1]
    return tmp


def show(result, **kw):
    """formulation.show.show(result, **kw) in a fresh interpreter: {"clim", "frames"} of what it drew."""
    code = ("import json, sys; from formulation.show import show; s = show(**json.loads(sys.argv[1])); "
            "print('SHOWN=' + json.dumps({'clim': s.clim, 'frames': s.frames}))")
    args = json.dumps({"result_dir": str(result), **{k: str(v) if k == "out" else v for k, v in kw.items()}})
    done = subprocess.run([sys.executable, "-c", code, args], cwd=REPO, env={**os.environ, "PYTHONPATH": str(REPO)},
                          capture_output=True, text=True, timeout=300)
    line = next((ln for ln in done.stdout.splitlines() if ln.startswith("SHOWN=")), None)
    assert done.returncode == 0 and line, done.stderr[-2000:]
    return json.loads(line[len("SHOWN="):])


def _plate_pixels(img):
    return np.any(np.abs(img[..., :3].astype(float) - img[0, 0, :3]) > 3, axis=-1)


@pytest.mark.parametrize("kind", ["static", "dynamic"])
def test_show_writes_a_coloured_picture_off_screen(results, kind, tmp_path):
    png = tmp_path / "plate.png"
    done = run_cli(["show", results / kind, "-o", png, "--step", "2" if kind == "dynamic" else "0"], cpu_seconds=120)
    assert done.code == 0, done.stderr[-2000:]
    img = imageio.imread(png)
    assert img.shape[:2] == (768, 1024)
    fraction = _plate_pixels(img).mean()
    assert 0.15 < fraction < 0.8, fraction  # the isometric plate, captions and colour bar: part of the window
    assert len(np.unique(img[_plate_pixels(img)][:, :3], axis=0)) > 50  # shaded in many colours


def test_top_view_pixels_are_the_plate_and_its_field(results, tmp_path):
    png = tmp_path / "top.png"
    w, h = 400, 300
    shown = show(results / "static", out=png, field="uz", scale=0.0, view="top", annotate=False, window=(w, h))
    img = imageio.imread(png)[..., :3].astype(float) / 255
    half_h = max(W, L * h / w) / (2 * 0.9)  # the camera fit of formulation.show._camera
    expected = (L * W) / (2 * half_h * 2 * half_h * w / h)
    assert _plate_pixels(imageio.imread(png)).mean() == pytest.approx(expected, abs=0.02)
    _, _, (points, _, fields, _) = read_frames(results / "static/plate.vtu")[0]
    uz = fields["displacement"][:, 2]
    lo, hi = shown["clim"]
    assert (lo, hi) == (uz.min(), uz.max())
    lut = colormaps["viridis"](np.linspace(0, 1, 256))[:, :3]
    rng = np.random.default_rng(1)
    checked = 0
    for x, y in rng.uniform([0.02 * L, 0.02 * W], [0.98 * L, 0.98 * W], size=(40, 2)):
        col = int(round(w / 2 + (x - L / 2) / (2 * half_h) * h))
        row = int(round(h / 2 - (y - W / 2) / (2 * half_h) * h))
        dist = np.linalg.norm(lut - img[row, col], axis=1)
        if dist.min() > 0.03:  # a pixel of a patch outline (black): 1.6 % of the plate's pixels
            continue
        near = uz[np.argmin(np.hypot(points[:, 0] - x, points[:, 1] - y))]
        assert np.argmin(dist) / 255 == pytest.approx((near - lo) / (hi - lo), abs=0.06), (x, y)  # the colour's place in the map
        checked += 1
    assert checked >= 35


def test_gif_of_a_dynamic_run_has_a_frame_per_recorded_time(results, tmp_path):
    gif = tmp_path / "plate.gif"
    shown = show(results / "dynamic", out=gif, field="uz", window=(320, 240))
    frames = imageio.imread(gif, index=None)
    n = len(read_frames(results / "dynamic/plate.pvd"))
    assert len(shown["frames"]) == n == 7 and frames.shape[0] == n
    assert all(_plate_pixels(f).mean() > 0.1 for f in frames)
    assert np.abs(frames[-1].astype(float) - frames[1].astype(float)).mean() > 0.5  # the plate moved
