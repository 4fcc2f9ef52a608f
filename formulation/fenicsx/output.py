"""Field files of the FEniCSx back end.

Statics: ``plate.xdmf`` (+ ``.h5``) written collectively by dolfinx (P1 displacement, DG0 sensor
voltages; ``plate.bp`` too where ADIOS2 exists).  Dynamics: one XDMF time series with one grid (and
every field) per recorded time, the same file layout as the direct back end's
(formulation.results.write_time_series): rank 0 gathers the vertices by their global index and the
cells in grid-id order, so cell data index = element id of result.json.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from formulation.fenicsx import dofs as dx
from formulation.fenicsx import fem_compat as fc
from formulation.results import write_time_series as write_series_file

#: basix vertex order (0,0),(1,0),(0,1),(1,1) -> VTK/XDMF quadrilateral (counter-clockwise)
BASIX_TO_VTK = (0, 1, 3, 2)


def write_static_fields(problem, u, out):
    """plate.xdmf (+ .h5, + .bp with ADIOS2) of the state u."""
    problem.set_state(u, 1.0)
    disp = problem.displacement_p1()
    return fc.write_fields(problem.comm, Path(out) / "plate", problem.dmesh, [disp], problem.sensor_fields())


def _global_vertices(problem):
    """(global vertex index of each local V9 block, coordinates (owned vertices, 3))."""
    lay = problem.layout
    imap = problem.V9.dofmap.index_map
    start = imap.local_range[0]
    glob = np.concatenate([start + np.arange(imap.size_local), np.asarray(imap.ghosts, dtype=np.int64)])
    coords = problem.V9.tabulate_dof_coordinates()[: lay.n_vertices]
    return glob, coords


def gather_plate(problem):
    """On rank 0: vertex coordinates (global order), cells (grid-id order, VTK vertex order); else None."""
    glob, coords = _global_vertices(problem)
    C = problem.mesh.num_owned
    cells = glob[dx.block_table(problem.V9, C)][:, list(BASIX_TO_VTK)] if C else np.zeros((0, 4), np.int64)
    parts = problem.comm.gather((glob[: len(coords)], coords, problem.mesh.cell_ids, cells), root=0)
    if problem.comm.rank:
        return None
    n = sum(len(p[0]) for p in parts)
    points = np.zeros((n, 3))
    for g, x, _, _ in parts:
        points[g] = x
    ids = np.concatenate([p[2] for p in parts])
    allc = np.concatenate([p[3] for p in parts])
    return points, allc[np.argsort(ids)], np.sort(ids)


def write_time_series(problem, path, frames):
    """XDMF time series (rank 0 writes) of frames [(t, {"displacement": (owned vertices, 3), "sensor_voltage": (cells,)})]."""
    plate = gather_plate(problem)
    glob, coords = _global_vertices(problem)
    series = []
    for t, fields in frames:
        parts = problem.comm.gather((glob[: len(coords)], fields["displacement"], problem.mesh.cell_ids, fields["sensor_voltage"]), root=0)
        if problem.comm.rank == 0:
            disp = np.zeros((len(plate[0]), 3))
            for g, d, _, _ in parts:
                disp[g] = d
            ids = np.concatenate([p[2] for p in parts])
            volt = np.concatenate([p[3] for p in parts])[np.argsort(ids)]
            series.append((t, {"displacement": disp}, {"sensor_voltage": volt}))
    if problem.comm.rank == 0:
        write_series_file(path, plate[0][:, :2], plate[1], series)
