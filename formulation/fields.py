"""Field files of both back ends, written once: one VTU grid per state, a PVD collection for a series.

Every state (a static solution, a recorded time, a mode) is one VTK XML unstructured grid (``.vtu``)
of quadrilaterals in the reference configuration carrying every field (inline base64 binary, UInt64
headers, zlib-compressed in blocks as VTK's vtkZLibDataCompressor writes them; Float64 values, or Float32
with ``[outputs.fields] precision = "float32"``: :class:`FieldFormat`): ParaView's *Warp By Vector* with
``displacement`` draws the deformed plate, and any field colours it.  The grid is normally the finer sampling of the cubic field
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
Every frame file carries the field ``TimeValue`` (ParaView's convention); ``field_data`` adds numbers per
frame (a mode's ``frequency`` in Hz or ``load_factor``: :func:`mode_field_data`).  A dynamic run's frames
are its recorded times at most every ``[outputs.fields] interval`` (:func:`frame_indices`).

Files are written under their final names into ``out_dir`` (the run's staging directory,
formulation.results.OutputDirectory, which moves ``name.pvd`` and the directory ``name/`` into
--out when the run is over), by one process: under MPI the FEniCSx back end gathers the fields to
rank 0, which writes (no .pvtu pieces).  Returns the names written into ``out_dir``.
"""

from __future__ import annotations

import base64
import math
import xml.etree.ElementTree as ET
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

VTK_QUAD = 9
_TYPES = {np.dtype(np.float64): "Float64", np.dtype(np.float32): "Float32", np.dtype(np.int64): "Int64",
          np.dtype(np.uint8): "UInt8"}
_DTYPES = {"Float64": "<f8", "Float32": "<f4", "Int64": "<i8", "UInt8": "u1"}
#: uncompressed bytes per zlib block (VTK's default) and the zlib level: measured on 51 frames of a 400-element plate
#: (3 x 3 per element, Float64), level 1 18.1 MB in 1.3 s, 6 17.8 MB in 2.7 s, 9 17.8 MB in 14.8 s (uncompressed 43.8 MB)
BLOCK_SIZE = 32768
ZLIB_LEVEL = 1
#: a dynamic run's field files hold at most this many frames unless ``[outputs.fields] interval`` says otherwise
MAX_FRAMES = 101


@dataclass(frozen=True)
class FieldFormat:
    """How the arrays are stored: zlib-compressed or not, values in "float64" or "float32"."""

    compress: bool = True
    precision: str = "float64"

    @classmethod
    def of(cls, scene):
        """The format a scene asks for (``[outputs.fields] precision``)."""
        return cls(precision=scene.field_output.precision)


def frame_indices(times, interval=None):
    """The recorded times (indices) a dynamic run's field files keep: the first, then each first one at least
    ``interval`` after the last kept, and the last; without an interval every k-th, k = ceil((n - 1) / (MAX_FRAMES - 1))."""
    n = len(times)
    if n <= 2:
        return list(range(n))
    if interval is None:
        k = max(1, math.ceil((n - 1) / (MAX_FRAMES - 1)))
        keep = list(range(0, n, k))
    else:
        keep = [0]
        for i in range(1, n):
            if times[i] - times[keep[-1]] >= interval * (1 - 1e-9):
                keep.append(i)
    return keep if keep[-1] == n - 1 else keep + [n - 1]


def mode_field_data(modes):
    """Per mode (result.json's "modes" entries) the field data of its frame: mode number, frequency (Hz) and
    omega (rad/s) of a modal analysis, or the load factor of a buckling one."""
    keys = ("index", "frequency", "omega", "load_factor")
    return [{("mode" if k == "index" else k): float(m[k]) for k in keys if m.get(k) is not None} for m in modes]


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


def _encode(raw, compress):
    """Inline binary: base64 of a UInt64 byte count and the data; compressed, base64 of the header [blocks, block
    size, last block's size, each block's compressed size] followed by base64 of the zlib blocks (VTK's layout)."""
    if not compress:
        return base64.b64encode(np.uint64(len(raw)).tobytes() + raw).decode("ascii")
    blocks = [zlib.compress(raw[i:i + BLOCK_SIZE], ZLIB_LEVEL) for i in range(0, len(raw), BLOCK_SIZE)]
    last = len(raw) - (len(blocks) - 1) * BLOCK_SIZE if blocks else 0
    header = np.array([len(blocks), BLOCK_SIZE, last, *map(len, blocks)], dtype="<u8")
    return base64.b64encode(header.tobytes()).decode("ascii") + base64.b64encode(b"".join(blocks)).decode("ascii")


def _decode(text, compressed):
    """The raw bytes of an inline binary DataArray (:func:`_encode`)."""
    if not compressed:
        raw = base64.b64decode(text)
        return raw[8:8 + int(np.frombuffer(raw[:8], dtype="<u8")[0])]
    blocks = int(np.frombuffer(base64.b64decode(text[:12])[:8], dtype="<u8")[0])
    head_chars = 4 * math.ceil(8 * (3 + blocks) / 3)
    sizes = np.frombuffer(base64.b64decode(text[:head_chars]), dtype="<u8")[3:3 + blocks]
    data = base64.b64decode(text[head_chars:])
    ends = np.cumsum(sizes)
    return b"".join(zlib.decompress(data[e - s:e]) for s, e in zip(sizes.tolist(), ends.tolist(), strict=True))


def _data_array(name, arr, field_data=False, fmt=FieldFormat()):
    """One <DataArray> element, inline binary (:func:`_encode`); field data needs its NumberOfTuples and stays Float64."""
    arr = np.asarray(arr)
    if arr.dtype.kind == "f":
        arr = arr.astype("<f4" if fmt.precision == "float32" and not field_data else "<f8")
    elif arr.dtype.kind in "iu" and arr.dtype != np.uint8:
        arr = arr.astype("<i8")
    elif arr.dtype.kind == "b":
        arr = arr.astype(np.uint8)
    ncomp = 1 if arr.ndim == 1 else int(np.prod(arr.shape[1:]))
    data = _encode(np.ascontiguousarray(arr).tobytes(), fmt.compress)
    tuples = f' NumberOfTuples="{len(arr)}"' if field_data else ""
    return (f'<DataArray type="{_TYPES[arr.dtype]}" Name={quoteattr(name)} NumberOfComponents="{ncomp}"{tuples} '
            f'format="binary">{data}</DataArray>')


def _string_array(name, text):
    """A one-tuple string <DataArray> (field data): the bytes of ``text`` and a terminating 0, as ASCII numbers."""
    values = " ".join(str(b) for b in text.encode("utf-8") + b"\0")
    return f'<DataArray type="String" Name={quoteattr(name)} NumberOfTuples="1" format="ascii">{values}</DataArray>'


def vtu_text(grid, fields, time_value=0.0, label=None, fmt=FieldFormat(), field_data=None):
    """The VTK XML UnstructuredGrid text of one state; ``field_data`` {name: number} beside TimeValue."""
    pdata, cdata = grid.split(fields)
    cells = np.asarray(grid.cells, dtype=np.int64)
    numbers = {"TimeValue": float(time_value), **(field_data or {})}
    fd = [_data_array(k, np.array([float(v)]), field_data=True, fmt=fmt) for k, v in numbers.items()]
    if label is not None:
        fd.append(_string_array("label", str(label)))
    compressor = ' compressor="vtkZLibDataCompressor"' if fmt.compress else ""
    parts = [
        '<?xml version="1.0"?>',
        f'<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64"{compressor}>',
        "<UnstructuredGrid>",
        "<FieldData>", *fd, "</FieldData>",
        f'<Piece NumberOfPoints="{len(grid.points)}" NumberOfCells="{len(cells)}">',
        "<PointData>", *(_data_array(k, v, fmt=fmt) for k, v in pdata.items()), "</PointData>",
        "<CellData>", *(_data_array(k, v, fmt=fmt) for k, v in cdata.items()), "</CellData>",
        "<Points>", _data_array("Points", np.asarray(grid.points, dtype=float), fmt=fmt), "</Points>",
        "<Cells>",
        _data_array("connectivity", cells.ravel(), fmt=fmt),
        _data_array("offsets", 4 * np.arange(1, len(cells) + 1, dtype=np.int64), fmt=fmt),
        _data_array("types", np.full(len(cells), VTK_QUAD, dtype=np.uint8), fmt=fmt),
        "</Cells>", "</Piece>", "</UnstructuredGrid>", "</VTKFile>", "",
    ]
    return "\n".join(parts)


def write_grid(out_dir, name, grid, fields, time_value=0.0, label=None, fmt=FieldFormat()):
    """``out_dir/name.vtu``: one state.  Returns [name.vtu]."""
    path = Path(out_dir) / f"{name}.vtu"
    path.write_text(vtu_text(grid, fields, time_value, label, fmt))
    return [path.name]


def _time_value(k, label):
    if isinstance(label, (int, float, np.integer, np.floating)) and not isinstance(label, bool):
        return float(label), None
    return float(k), str(label)


def write_series(out_dir, name, grid, frames, fmt=FieldFormat(), field_data=None):
    """``out_dir/name.pvd`` and ``out_dir/name/name_%06d.vtu``, one per frame (see the module docstring);
    ``field_data`` a list of {name: number}, one per frame.

    Returns [name.pvd, name] (the collection and the directory of its grids)."""
    out_dir = Path(out_dir)
    (out_dir / name).mkdir()
    entries = []
    for k, (label, fields) in enumerate(frames):
        t, text = _time_value(k, label)
        fname = f"{name}/{name}_{k:06d}.vtu"
        (out_dir / fname).write_text(vtu_text(grid, fields, t, text, fmt, field_data[k] if field_data else None))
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
    compressed = root.get("compressor") is not None

    def decode(el):
        if el.get("type") == "String":
            return bytes(int(v) for v in el.text.split()).rstrip(b"\0").decode("utf-8")
        arr = np.frombuffer(_decode(el.text.strip(), compressed), dtype=_DTYPES[el.get("type")])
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
