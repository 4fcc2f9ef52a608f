"""Run by ParaView's pvpython (tests/formulation/test_paraview.py): open each field file with ParaView's own
reader, warp it by ``displacement``, colour it by every field, save a screenshot per field, and print
one JSON line of what ParaView saw: reader, time values, field data names, and per frame (first and
last time) the warped bounds and per array its VTK data type, components, component and magnitude
ranges and the colour map's range.

    xvfb-run -a pvpython paraview_probe.py PNG_DIR FILE...
"""

import json
import os
import sys

from paraview import simple as pv


def arrays(collection):
    out = {}
    for a in collection:
        n = a.GetNumberOfComponents()
        out[a.Name] = {"type": a.GetDataType(), "components": n, "magnitude": list(a.GetRange(-1)),
                       "ranges": [list(a.GetRange(k)) for k in range(n)]}
    return out


def frame(warp, display, view, t, stem, png_dir):
    warp.UpdatePipeline(t)
    view.ViewTime = t
    info = {"time": t, "bounds": list(warp.GetDataInformation().GetBounds()),
            "point": arrays(warp.PointData), "cell": arrays(warp.CellData), "colour": {}, "png": {}}
    for assoc, names in (("POINTS", info["point"]), ("CELLS", info["cell"])):
        for name in names:
            pv.ColorBy(display, (assoc, name))
            display.RescaleTransferFunctionToDataRange(False, True)
            rgb = pv.GetColorTransferFunction(name).RGBPoints
            info["colour"][name] = [rgb[0], rgb[-4]]
            pv.ResetCamera(view)
            png = os.path.join(png_dir, f"{stem}-{name}-{len(info['png'])}.png")
            pv.SaveScreenshot(png, view, ImageResolution=[320, 240])
            info["png"][name] = png
    return info


def probe(path, png_dir):
    reader = pv.OpenDataFile(path)
    reader.UpdatePipeline()
    times = list(getattr(reader, "TimestepValues", None) or [0.0])
    view = pv.CreateRenderView()
    warp = pv.WarpByVector(Input=reader, Vectors=["POINTS", "displacement"], ScaleFactor=1.0)
    display = pv.Show(warp, view)
    stem = os.path.basename(os.path.dirname(path)) + "-" + os.path.basename(path)
    frames = [frame(warp, display, view, t, stem, png_dir) for t in sorted({times[0], times[-1]})]
    fields = [a.Name for a in reader.FieldData]
    pv.Delete(display)
    return {"file": path, "reader": type(reader).__name__, "times": times, "field_data": fields, "frames": frames}


if __name__ == "__main__":
    png_dir = sys.argv[1]
    print("PROBE=" + json.dumps([probe(p, png_dir) for p in sys.argv[2:]]))
