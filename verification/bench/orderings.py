"""Benchmark: MUMPS fill-reducing orderings on the real plate tangents, both back ends' matrices.

    python -m verification.bench.orderings [--quick] [--grids 24x12,48x24,96x48] [--repeat 3]
                                           [--orderings pord,amf,amd,qamd] [--no-parallel] [--json FILE]

The matrices: the tangent of case 3b refined (exact curvature, actuators at full load, reference
state: the pattern, and so the ordering's fill, is that of every Newton iteration), assembled by the
direct back end (SciPy CSR, its numbering) and by the FEniCSx back end (dolfinx's numbering, on one
and on two MPI ranks).  Each is factored LDL^T (PETSc "cholesky", MUMPS's symmetric mode, as both
back ends solve) with each ordering: ICNTL(7) = 4 PORD (MUMPS's default here), 2 AMF, 0 AMD,
6 QAMD; on two ranks also PT-SCOTCH (ICNTL(28) = 2 parallel analysis, ICNTL(29) = 1).  Debian 12's
MUMPS 5.5 has no METIS or SCOTCH (ICNTL(7) = 3, 5 fall back to PORD; the INFOG(7) column says which
ordering MUMPS used).  Printed per matrix and ordering: analysis (ordering + symbolic), numeric
factorization (best of --repeat; what every Newton iteration pays), one solve, the factor entries
(INFOG(29)), the elimination's floating-point operations (RINFOG(3)) and the relative residual of
the solve.  Fill and flops do not depend on the machine's load; the times do (the machine is shared).  Two-rank runs go to a worker under
``mpirun -n 2``.  Orderings are interleaved (repeat loops over them) so that the machine's load
hits them alike.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from verification.bench import header, write_json

SCENE = "verification/paper/scenes/case3b.toml"
#: name -> MUMPS ICNTL settings
ORDERINGS = {"pord": {7: 4}, "amf": {7: 2}, "amd": {7: 0}, "qamd": {7: 6}, "ptscotch": {28: 2, 29: 1}}
USED = {0: "amd", 1: "given", 2: "amf", 3: "scotch", 4: "pord", 5: "metis", 6: "qamd"}
PREFIX = "ancf_bench_ord_"


def scene_of(grid):
    from formulation.physics.scene import load_scene

    nx, ny = (int(v) for v in grid.split("x"))
    return load_scene(SCENE, {"mesh": {"nx": nx, "ny": ny}})


def direct_matrix(grid):
    """The direct back end's tangent (reduced numbering) as a sequential PETSc matrix."""
    from petsc4py import PETSc

    from verification.direct.model import System, build_model

    system = System(build_model(scene_of(grid)), reduced=True)
    K = system.residual(system.initial(), 1.0)[1].tocsr()
    K.sort_indices()
    A = PETSc.Mat().createAIJ(size=K.shape, csr=(K.indptr.astype(PETSc.IntType), K.indices.astype(PETSc.IntType), K.data),
                              comm=PETSc.COMM_SELF)
    A.assemble()
    return A


def fenicsx_matrix(grid, comm):
    """The FEniCSx back end's tangent (dolfinx numbering, distributed over ``comm``)."""
    from formulation.fenicsx.problem import PlateProblem

    problem = PlateProblem(scene_of(grid), comm=comm)
    return problem.tangent(problem.initial(), 1.0)


class Factorization:
    """One KSP (preonly + MUMPS LDL^T) with one ordering's ICNTL options, on matrix A."""

    def __init__(self, A, name):
        from petsc4py import PETSc

        self.A, self.name = A.copy(), name  # its own copy: a refactorization changes the values
        A = self.A
        self.ksp = PETSc.KSP().create(A.getComm())
        prefix = f"{PREFIX}{name}_"
        self.ksp.setOptionsPrefix(prefix)
        self.opts = {"ksp_type": "preonly", "pc_type": "cholesky", "pc_factor_mat_solver_type": "mumps"}
        self.opts.update({f"mat_mumps_icntl_{k}": v for k, v in ORDERINGS[name].items()})
        db = PETSc.Options()
        for k, v in self.opts.items():
            db[prefix + k] = v
        A.setOption(PETSc.Mat.Option.SYMMETRIC, True)
        self.ksp.setOperators(A)
        self.ksp.setFromOptions()
        self.b, self.x = A.createVecs()
        self.b.setRandom()
        self.b.scale(1.0 / self.b.norm())

    def first(self):
        """Seconds of the first set-up: analysis (ordering, symbolic) + the numeric factorization."""
        self.A.getComm().tompi4py().Barrier()
        t0 = time.perf_counter()
        self.ksp.setUp()
        return time.perf_counter() - t0

    def refactor(self):
        """Seconds of a numeric refactorization (same pattern: what a Newton iteration pays)."""
        self.scale = 0.5 if getattr(self, "scale", 0.5) == 2.0 else 2.0
        self.A.scale(self.scale)  # new values (exact in binary: x2, then /2) on the same pattern
        self.ksp.setOperators(self.A)
        self.A.getComm().tompi4py().Barrier()
        t0 = time.perf_counter()
        self.ksp.setUp()
        return time.perf_counter() - t0

    def solve(self):
        self.A.getComm().tompi4py().Barrier()
        t0 = time.perf_counter()
        self.ksp.solve(self.b, self.x)
        wall = time.perf_counter() - t0
        r = self.b.duplicate()
        self.A.mult(self.x, r)
        r.axpy(-1.0, self.b)
        return wall, r.norm() / self.b.norm()

    def infog(self):
        F = self.ksp.getPC().getFactorMatrix()
        return {"error": min(0, F.getMumpsInfog(1)), "used": USED.get(F.getMumpsInfog(7), str(F.getMumpsInfog(7))),
                "factor_entries": _entries(F.getMumpsInfog(29)), "flops": float(F.getMumpsRinfog(3))}

    def close(self):
        from petsc4py import PETSc

        db = PETSc.Options()
        for k in self.opts:
            db.delValue(self.ksp.getOptionsPrefix() + k)
        for obj in (self.ksp, self.b, self.x, self.A):
            obj.destroy()


def _entries(infog):
    """MUMPS's INFOG(29)-style count: positive = entries, negative = millions of entries."""
    return float(infog) if infog >= 0 else -1e6 * float(infog)


def measure(A, names, repeat):
    """Rows of (analysis, numeric factorization, solve, fill, residual) for each ordering on A."""
    facs = {n: Factorization(A, n) for n in names}
    rows = {n: {"ordering": n, "unknowns": A.getSize()[0], "ranks": A.getComm().getSize()} for n in names}
    for n, f in list(facs.items()):
        rows[n]["analysis_and_factor"] = f.first()
        rows[n].update(f.infog())
        if rows[n]["error"]:  # e.g. -38: parallel analysis asked, MUMPS built without PT-SCOTCH / ParMETIS
            f.close()
            del facs[n]
    for _ in range(repeat):
        for n, f in facs.items():
            t = f.refactor()
            rows[n]["factor"] = min(rows[n].get("factor", float("inf")), t)
    for n, f in facs.items():
        rows[n]["solve"], rows[n]["rel_residual"] = f.solve()
        rows[n]["analysis"] = max(0.0, rows[n]["analysis_and_factor"] - rows[n]["factor"])
        f.close()
    return list(rows.values())


def worker(args):
    """On each rank of the mpirun: the FEniCSx matrix on all ranks, every ordering; rank 0 writes the rows."""
    from mpi4py import MPI

    comm = MPI.COMM_WORLD
    A = fenicsx_matrix(args.grid, comm)
    rows = measure(A, args.orderings.split(","), args.repeat)
    if comm.rank == 0:
        Path(args.result).write_text(json.dumps(rows))


def run_parallel(grid, names, repeat):
    from verification.bench.static_solve import mpirun

    env = dict(os.environ, OMP_NUM_THREADS="1", OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    with tempfile.TemporaryDirectory() as tmp:
        res = Path(tmp) / "r.json"
        cmd = mpirun(2) + [sys.executable, "-m", "verification.bench.orderings", "--worker", "--grid", grid,
                           "--orderings", ",".join(names), "--repeat", str(repeat), "--result", str(res)]
        proc = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=3600)
        if proc.returncode or not res.exists():
            raise RuntimeError(f"orderings worker {grid} failed:\n{proc.stdout[-2000:]}\n{proc.stderr[-4000:]}")
        return json.loads(res.read_text())


def print_rows(grid, matrix, rows):
    base = next((r for r in rows if r["ordering"] == "pord"), rows[0])
    for r in rows:
        if r["error"]:
            print(f"{grid:>8} {matrix:>10} {r['unknowns']:9d} {r['ordering']:>8}  refused by this MUMPS: INFOG(1) = {r['error']}"
                  + (" (no PT-SCOTCH / ParMETIS inside)" if r["error"] == -38 else ""), flush=True)
            continue
        print(f"{grid:>8} {matrix:>10} {r['unknowns']:9d} {r['ordering']:>8} {r['used']:>6} {r['analysis']:9.3f} "
              f"{r['factor']:9.3f} {r['factor'] / base['factor']:7.2f} {r['solve']:8.4f} {r['factor_entries'] / 1e6:9.2f} "
              f"{r['factor_entries'] / base['factor_entries']:6.2f} {r['flops'] / 1e9:8.2f} {r['flops'] / base['flops']:6.2f} "
              f"{r['rel_residual']:9.1e}", flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m verification.bench.orderings", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="12 x 6 and 24 x 12, one repeat")
    ap.add_argument("--grids", default="24x12,48x24,96x48")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--orderings", default="pord,amf,amd,qamd")
    ap.add_argument("--no-parallel", action="store_true", help="no 2-rank runs")
    ap.add_argument("--json", default=None)
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--grid", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--result", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        return worker(args)
    from mpi4py import MPI

    grids = ["12x6", "24x12"] if args.quick else args.grids.split(",")
    repeat = 1 if args.quick else args.repeat
    names = args.orderings.split(",")
    header("MUMPS orderings, LDL^T of the case 3b tangent (exact curvature, full actuator load, reference state)")
    print(f"{'grid':>8} {'matrix':>10} {'unknowns':>9} {'ordering':>8} {'used':>6} {'analysis':>9} {'factor s':>9} "
          f"{'/pord':>7} {'solve s':>8} {'fill M':>9} {'/pord':>6} {'GFlop':>8} {'/pord':>6} {'residual':>9}", flush=True)
    rows = []
    for grid in grids:
        for matrix in ("direct", "fenicsx1", "fenicsx2"):
            if matrix == "fenicsx2":
                if args.no_parallel:
                    continue
                got = run_parallel(grid, names + ["ptscotch"], repeat)
            else:
                A = direct_matrix(grid) if matrix == "direct" else fenicsx_matrix(grid, MPI.COMM_SELF)
                got = measure(A, names, repeat)
                A.destroy()
            for r in got:
                r.update(grid=grid, matrix=matrix)
            print_rows(grid, matrix, got)
            rows += got
    print("(analysis: ordering + symbolic factorization, once per solve; factor: numeric LDL^T, best of "
          f"{repeat}, every Newton iteration; fill: entries in the factors, INFOG(29); GFlop: RINFOG(3); used: INFOG(7))")
    write_json(args.json, {"benchmark": "orderings", "rows": rows})
    return rows


if __name__ == "__main__":
    main()
