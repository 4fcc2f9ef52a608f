"""Field files of both back ends, written once: one VTU grid per state, a PVD collection for a series.

Every state (a static solution, a recorded time, a mode) is one VTK XML unstructured grid (``.vtu``)
of quadrilaterals in the reference configuration carrying every field in double precision (Float64
data, UInt64 headers, inline base64): ParaView's *Warp By Vector* with ``displacement`` draws the
deformed plate, and any field colours it.  The grid is normally the finer sampling of the cubic field
(formulation.physics.sampling), so the bent shape is drawn within an element.

    write_grid(out_dir, name, grid, fields)    -> name.vtu
    write_series(out_dir, name, grid, frames)  -> name.pvd + name/name_000000.vtu, one file per frame

``grid`` is a :class:`Grid`: points (P, 3), quadrilateral cells (C, 4) counter-clockwise, and the
fields that are the same in every frame (``constant``, e.g. ``element``, ``laminated``,
``has_sensor``, ``cover`` (:func:`cover_ids`)).  ``fields`` / each frame's field dict maps a name to an array whose first axis has
length P (point data: ``displacement`` (P, 3), ...) or C (cell data: ``sensor_voltage`` (C,),
``membrane_strain`` (C, 3), ``curvature`` (C, 3), ...); anything else is a ValueError.  ``frames`` is a
list of (label, {name: array}): a number label is the frame's time value in the PVD (the time in s of a
dynamic run; a mode's frequency or number), a string label (e.g. ``"mode 2: 81.3 Hz"``) is kept as
the DataSet's ``name`` and the frame's string field ``label``, its time value being the frame index.
Every frame file carries the field ``TimeValue`` (ParaView's convention).

Files are written under their final names into ``out_dir`` (the run's staging directory,
formulation.results.OutputDirectory, which moves ``name.pvd`` and the directory ``name/`` into
--out when the run is over), by one process: under MPI the FEniCSx back end gathers the fields to
rank 0, which writes (no .pvtu pieces).  Returns the names written into ``out_dir``.
"""

from __future__ import annotations

import base64
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

VTK_QUAD = 9
_TYPES = {np.dtype(np.float64): "Float64", np.dtype(np.int64): "Int64", np.dtype(np.uint8): "UInt8"}


def cover_ids(covers):
    """Per element the id of its patch cover (the names of the patches over it): 0 bare, k >= 1 the k-th
    distinct cover in sorted order; the ``cover`` field, whose regions ``show`` outlines."""
    keys = [tuple(sorted(c)) for c in covers]
    ids = {c: k + 1 for k, c in enumerate(sorted({c for c in keys if c}))}
    return np.array([ids.get(c, 0) for c in keys], dtype=np.int64)


@dataclass
class Grid:
    """Quadrilateral cells on points in the reference configuration, with the frame-independent fields."""

    points: np.ndarray  # (P, 3)
    cells: np.ndarray  # (C, 4) counter-clockwise point ids
    constant: dict = field(default_factory=dict)  # name -> (P, ...) or (C, ...) array

    def split(self, fields):
        """(point data, cell data) of ``fields`` and the constant fields, by the length of their first axis."""
        P, C = len(self.points), len(self.cells)
        pdata, cdata = {}, {}
        for name, arr in {**self.constant, **fields}.items():
            arr = np.asarray(arr)
            n = arr.shape[0] if arr.ndim else -1
            if n == P and n != C:
                pdata[name] = arr
            elif n == C and n != P:
                cdata[name] = arr
            else:
                raise ValueError(f"field {name!r}: first axis {n}, expected {P} (points) or {C} (cells)")
        return pdata, cdata


def _data_array(name, arr, field_data=False):
    """One <DataArray> element, binary (base64 of a UInt64 byte count and the raw little-endian data); field data
    needs its NumberOfTuples."""
    arr = np.asarray(arr)
    if arr.dtype.kind == "f":
        arr = arr.astype("<f8")
    elif arr.dtype.kind in "iu" and arr.dtype != np.uint8:
        arr = arr.astype("<i8")
    elif arr.dtype.kind == "b":
        arr = arr.astype(np.uint8)
    ncomp = 1 if arr.ndim == 1 else int(np.prod(arr.shape[1:]))
    raw = np.ascontiguousarray(arr).tobytes()
    data = base64.b64encode(np.uint64(len(raw)).tobytes() + raw).decode("ascii")
    tuples = f' NumberOfTuples="{len(arr)}"' if field_data else ""
    return (f'<DataArray type="{_TYPES[arr.dtype]}" Name={quoteattr(name)} NumberOfComponents="{ncomp}"{tuples} '
            f'format="binary">{data}</DataArray>')


def _string_array(name, text):
    """A one-tuple string <DataArray> (field data): the bytes of ``text`` and a terminating 0, as ASCII numbers."""
    values = " ".join(str(b) for b in text.encode("utf-8") + b"\0")
    return f'<DataArray type="String" Name={quoteattr(name)} NumberOfTuples="1" format="ascii">{values}</DataArray>'


def vtu_text(grid, fields, time_value=0.0, label=None):
    """The VTK XML UnstructuredGrid text of one state."""
    pdata, cdata = grid.split(fields)
    cells = np.asarray(grid.cells, dtype=np.int64)
    fd = [_data_array("TimeValue", np.array([float(time_value)]), field_data=True)]
    if label is not None:
        fd.append(_string_array("label", str(label)))
    parts = [
        '<?xml version="1.0"?>',
        '<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">',
        "<UnstructuredGrid>",
        "<FieldData>", *fd, "</FieldData>",
        f'<Piece NumberOfPoints="{len(grid.points)}" NumberOfCells="{len(cells)}">',
        "<PointData>", *(_data_array(k, v) for k, v in pdata.items()), "</PointData>",
        "<CellData>", *(_data_array(k, v) for k, v in cdata.items()), "</CellData>",
        "<Points>", _data_array("Points", np.asarray(grid.points, dtype=float)), "</Points>",
        "<Cells>",
        _data_array("connectivity", cells.ravel()),
        _data_array("offsets", 4 * np.arange(1, len(cells) + 1, dtype=np.int64)),
        _data_array("types", np.full(len(cells), VTK_QUAD, dtype=np.uint8)),
        "</Cells>", "</Piece>", "</UnstructuredGrid>", "</VTKFile>", "",
    ]
    return "\n".join(parts)


def write_grid(out_dir, name, grid, fields, time_value=0.0, label=None):
    """``out_dir/name.vtu``: one state.  Returns [name.vtu]."""
    path = Path(out_dir) / f"{name}.vtu"
    path.write_text(vtu_text(grid, fields, time_value, label))
    return [path.name]


def _time_value(k, label):
    if isinstance(label, (int, float, np.integer, np.floating)) and not isinstance(label, bool):
        return float(label), None
    return float(k), str(label)


def write_series(out_dir, name, grid, frames):
    """``out_dir/name.pvd`` and ``out_dir/name/name_%06d.vtu``, one per frame (see the module docstring).

    Returns [name.pvd, name] (the collection and the directory of its grids)."""
    out_dir = Path(out_dir)
    (out_dir / name).mkdir()
    entries = []
    for k, (label, fields) in enumerate(frames):
        t, text = _time_value(k, label)
        fname = f"{name}/{name}_{k:06d}.vtu"
        (out_dir / fname).write_text(vtu_text(grid, fields, t, text))
        named = f" name={quoteattr(text)}" if text is not None else ""
        entries.append(f'<DataSet timestep="{t!r}" group="" part="0"{named} file={quoteattr(fname)}/>')
    pvd = ['<?xml version="1.0"?>', '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
           "<Collection>", *entries, "</Collection>", "</VTKFile>", ""]
    (out_dir / f"{name}.pvd").write_text("\n".join(pvd))
    return [f"{name}.pvd", name]


def read_vtu(path):
    """(points, cells, {name: array}, {field-data name: value}) of a VTU written here (tests, ``show``)."""
    root = ET.parse(path).getroot()
    piece = root.find("UnstructuredGrid/Piece")

    def decode(el):
        if el.get("type") == "String":
            return bytes(int(v) for v in el.text.split()).rstrip(b"\0").decode("utf-8")
        raw = base64.b64decode(el.text)
        n = int(np.frombuffer(raw[:8], dtype="<u8")[0])
        dtype = {"Float64": "<f8", "Int64": "<i8", "UInt8": "u1"}[el.get("type")]
        arr = np.frombuffer(raw[8:8 + n], dtype=dtype)
        ncomp = int(el.get("NumberOfComponents", "1"))
        return arr.reshape(-1, ncomp) if ncomp > 1 else arr

    points = decode(piece.find("Points/DataArray"))
    cells = decode(piece.find("Cells/DataArray[@Name='connectivity']")).reshape(-1, 4)
    data = {el.get("Name"): decode(el) for sect in ("PointData", "CellData") for el in piece.find(sect)}
    fdata = {el.get("Name"): decode(el) for el in root.find("UnstructuredGrid/FieldData")}
    return points, cells, data, fdata


def read_pvd(path):
    """[(time value, name or None, vtu path)] of a PVD collection written here."""
    path = Path(path)
    return [(float(ds.get("timestep")), ds.get("name"), path.parent / ds.get("file"))
            for ds in ET.parse(path).getroot().iter("DataSet")]


def read_frames(path):
    """[(time value, name or None, (points, cells, fields, field data))] of a .pvd, or of one .vtu (one frame)."""
    path = Path(path)
    if path.suffix == ".vtu":
        return [(0.0, None, read_vtu(path))]
    return [(t, name, read_vtu(f)) for t, name, f in read_pvd(path)]


def per_element(fields, name):
    """A sub-cell field's value per element (its first sub-cell), elements by id, from the ``element`` field."""
    _, first = np.unique(fields["element"], return_index=True)
    return np.asarray(fields[name])[first]
