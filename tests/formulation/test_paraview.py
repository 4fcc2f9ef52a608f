"""The field files in ParaView's own readers (Debian's paraview + python3-paraview, under xvfb-run).

Opt-in: runs with ``ANCF_PARAVIEW=1`` where pvpython and xvfb-run exist (``make paraview``; ParaView is too
large for every CI set-up, and pvpython aborted now and then in vtkXOpenGLRenderWindow::CreateAWindow under
xvfb-run on a loaded machine, 2 of ~10 runs; run it before changing the field files:
``apt-get install paraview python3-paraview xvfb``).  For the static FEniCSx
and direct files of paper case 3a, a FEniCSx dynamic time series (case 4, coarse) and a labelled series
(the form of the mode files), pvpython (tests/formulation/paraview_probe.py) opens each file, warps it by
``displacement`` and colours it by every field (a FEniCSx modal strip's modes.pvd too); what ParaView reports is compared with the numbers
written (decoded independently, formulation.fields.read_vtu, 1e-12 relative), with result.json (time
values, sensor voltages) and across the back ends (1e-8, their agreement); the screenshots must show
the plate in more than one colour for every field that varies.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess

import numpy as np
import pytest
from matplotlib import image

pytest.importorskip("dolfinx")

from formulation.fenicsx.run import run_fenicsx  # noqa: E402
from formulation.fields import read_frames, write_series  # noqa: E402
from formulation.physics.scene import load_scene  # noqa: E402
from tests.cli_runner import REPO  # noqa: E402
from verification.direct.model import System, build_model  # noqa: E402
from verification.direct.post import field_grid, state_fields  # noqa: E402
from verification.direct.run import run_direct  # noqa: E402
from verification.direct.static import solve_static  # noqa: E402
from verification.studies.modal import strip_scene  # noqa: E402

pytestmark = [pytest.mark.skipif(not (shutil.which("pvpython") and shutil.which("xvfb-run")),
                                 reason="ParaView's pvpython or xvfb-run not installed"),
              pytest.mark.skipif(os.environ.get("ANCF_PARAVIEW") != "1", reason="opt-in: ANCF_PARAVIEW=1 (make paraview)")]
SCENES = REPO / "verification/paper/scenes"
VTK_DOUBLE, VTK_INTEGERS = 11, (12, 16)  # vtkType.h: double; id type, long long
DYNAMIC = {"mesh": {"nx": 4, "ny": 2}, "analysis": {"end_time": 0.01}}  # 10 steps of 1 ms


def _modes_like(out):
    """A labelled series (string labels, as mode shapes): case 3a's static state and its negative."""
    scene = load_scene(f"{SCENES}/case3a.toml")
    model = build_model(scene)
    res = solve_static(scene, model, progress=False)
    sp, grid = field_grid(model)
    q, phi = System(model, reduced=True).split(res.u)
    fields = state_fields(model, sp, q, phi)
    neg = {k: -v for k, v in fields.items()}
    out.mkdir()
    write_series(out, "modes", grid, [("mode 1: shape", fields), ("mode 2: negative", neg)])
    return out / "modes.pvd"


@pytest.fixture(scope="module")
def probed(tmp_path_factory):
    """{kind: (ParaView's report, path, result.json or None)} of the four files."""
    tmp = tmp_path_factory.mktemp("paraview")
    case3a, case4 = load_scene(f"{SCENES}/case3a.toml"), load_scene(f"{SCENES}/case4.toml", DYNAMIC)
    assert run_direct(case3a, out=tmp / "direct", progress=False)[1]
    assert run_fenicsx(case3a, out=tmp / "fenicsx", progress=False)[1]
    assert run_fenicsx(case4, out=tmp / "dynamic", progress=False)[1]
    assert run_fenicsx(strip_scene(8, modes=2), out=tmp / "modal", progress=False)[1]
    files = {"direct": tmp / "direct/plate.vtu", "fenicsx": tmp / "fenicsx/plate.vtu",
             "dynamic": tmp / "dynamic/plate.pvd", "modal": tmp / "modal/modes.pvd", "modes": _modes_like(tmp / "modes")}
    png = tmp / "png"
    png.mkdir()
    cmd = ["xvfb-run", "-a", "-s", "-screen 0 1280x1024x24", "pvpython", str(REPO / "tests/formulation/paraview_probe.py"), str(png),
           *map(str, files.values())]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    line = next((ln for ln in done.stdout.splitlines() if ln.startswith("PROBE=")), None)
    assert line, done.stdout[-2000:] + done.stderr[-2000:]
    reports = json.loads(line[len("PROBE="):])
    results = {k: json.loads((f.parent / "result.json").read_text()) if (f.parent / "result.json").exists() else None
               for k, f in files.items()}
    return {k: (rep, files[k], results[k]) for k, rep in zip(files, reports, strict=True)}


def _close(a, b, scale, rtol=1e-12):
    return np.allclose(a, b, rtol=0, atol=rtol * scale)


@pytest.mark.parametrize("kind", ["direct", "fenicsx", "dynamic", "modal", "modes"])
def test_paraview_reads_warps_and_colours_every_field(probed, kind):
    rep, path, result = probed[kind]
    assert rep["reader"] == ("PVDReader" if path.suffix == ".pvd" else "XMLUnstructuredGridReader")
    ours = read_frames(path)
    times = [t for t, _, _ in ours]
    assert _close(rep["times"], times, 1.0) and len(rep["times"]) == len(times) and "TimeValue" in rep["field_data"]
    if kind == "dynamic":
        assert _close(times, [h["t"] for h in result["history"]], 1.0)
    if kind == "modal":
        assert times == [float(m["index"]) for m in result["modes"]]
        assert {"mode", "frequency", "omega"} <= set(rep["field_data"])  # the mode's frequency, as ParaView lists it
    for fr in rep["frames"]:
        _, _, (points, _, fields, _) = ours[int(np.argmin(np.abs(np.array(times) - fr["time"])))]
        u = fields["displacement"]
        size = np.abs(u).max()
        warped = points + u
        assert _close(fr["bounds"], np.column_stack([warped.min(0), warped.max(0)]).ravel(), 1.0)  # warped by displacement
        seen = {**fr["point"], **fr["cell"]}
        assert set(seen) == set(fields)  # every field is there, as point or cell data
        for name, arr in fields.items():
            a = seen[name]
            assert a["type"] == VTK_DOUBLE if arr.dtype.kind == "f" else a["type"] in VTK_INTEGERS, name
            arr = arr.reshape(len(arr), -1)
            scale = max(np.abs(arr).max(), 1e-300)
            assert _close(a["ranges"], np.column_stack([arr.min(0), arr.max(0)]), scale), name
            mag = np.linalg.norm(arr, axis=1)
            assert _close(a["magnitude"], [mag.min(), mag.max()] if arr.shape[1] > 1 else [arr.min(), arr.max()], scale)
            varies = np.ptp(arr) > 1e-12 * scale
            if varies:  # coloured over the field's range
                assert _close(fr["colour"][name], a["magnitude"], scale), name
            else:  # a constant field: ParaView widens the colour range around it
                assert fr["colour"][name][0] <= a["magnitude"][0] <= fr["colour"][name][1], name
            _assert_picture(fr["png"][name], varies, 0.005 if kind == "modal" else 0.05)  # the strip is 1 m x 5 cm
        assert size > 0


def _assert_picture(png, varies, least):
    img = image.imread(png)[..., :3]
    background = img[0, 0]
    plate = np.any(np.abs(img - background) > 1e-3, axis=-1)
    assert plate.mean() > least, png  # the plate fills part of the view
    if varies:  # more than one colour on the plate
        assert len(np.unique((img[plate] * 255).round().astype(int), axis=0)) > 1, png


def test_paraview_sees_the_sensor_voltages_of_result_json(probed):
    """Colour by sensor_voltage = result.json's sensor voltages (0 where an element has none), both back ends;
    the two back ends' files agree in ParaView to 1e-8."""
    for kind in ("direct", "fenicsx"):
        rep, _, result = probed[kind]
        volts = [v for s in result["sensor_voltages"].values() for v in s["voltages"]]
        want = [min(0.0, min(volts)), max(0.0, max(volts))]
        assert _close(rep["frames"][0]["colour"]["sensor_voltage"], want, max(map(abs, want)), 1e-10)
    d, f = probed["direct"][0]["frames"][0], probed["fenicsx"][0]["frames"][0]
    scale = np.abs(d["point"]["displacement"]["ranges"]).max()
    assert _close(d["point"]["displacement"]["ranges"], f["point"]["displacement"]["ranges"], scale, 1e-8)
    assert _close(d["bounds"], f["bounds"], 1.0, 1e-8)


def test_paraview_labels_of_a_mode_series(probed):
    rep, _, _ = probed["modes"]
    assert rep["times"] == [0.0, 1.0] and "label" in rep["field_data"] and "TimeValue" in rep["field_data"]
