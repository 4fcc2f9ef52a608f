"""Error against run time of the pressure plates, per mesh and per back end.

Square plates under uniform pressure, simply supported and clamped, small deflection (verification.analytic.
load_cases.square_plate: the quarter model with symmetry planes), against Navier's series and Timoshenko's
superposition.  Rows in the format of verification.studies.stability.work_precision (the report's table,
observed orders and plot).  ``python -m verification.studies.pressure_plates`` prints the table.
"""

from __future__ import annotations

import sys

from verification.analytic import load_cases as lc
from verification.solving import newton_iterations, timed_solve

SUPPORTS = {"simply": "simply supported (Navier)", "clamped": "clamped (Timoshenko)"}


def rows(meshes=(2, 4, 8, 16), backends=("direct", "fenicsx")):
    """One row per support, back end and mesh (n x n elements on the quarter, 2n x 2n on the full plate)."""
    out = []
    for support, label in SUPPORTS.items():
        ref = lc.square_plate_reference(support)
        for backend in backends:
            for n in meshes:
                sol, wall = timed_solve(lc.square_plate(support, n, quarter=True), backend)
                w = sol.points["centre"][2]
                out.append(dict(case=f"square plate, uniform pressure, {label}", backend=backend,
                                mesh=f"{n} x {n} (quarter)", form="exact", result=w, reference=ref,
                                reference_kind="analytic (series)", error=abs(w - ref) / ref, wall=wall,
                                newton=newton_iterations(sol)))
    return out


def table(rs):
    lines = ["| case | back end | mesh | w_max (m) | reference (m) | error | wall (s) |", "|---|---|---|---:|---:|---:|---:|"]
    lines += [f"| {r['case']} | {r['backend']} | {r['mesh']} | {r['result']:.8e} | {r['reference']:.8e} | {r['error']:.3e} | "
              f"{r['wall']:.3f} |" for r in rs]
    return lines


if __name__ == "__main__":
    print("\n".join(table(rows())), file=sys.stdout)
