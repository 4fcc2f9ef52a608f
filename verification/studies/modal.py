"""Scenes of the modal and buckling checks, and their error against mesh size and run time.

The references are verification.analytic.modal.  Every strip has nu = 0 (a beam: no anticlastic coupling) and
two elements across (with one, the consistent mass couples the bending modes to the cross-width ones: the
frequencies converge to (omega / Omega_width)^2 below Euler-Bernoulli, -2.6e-7, -1.0e-5, -7.8e-5 for modes 1-3
at 32 x 1; -9e-9, -3.3e-7, -2.5e-6 at 32 x 2); the plates are square, 0.5 m, 2 mm aluminium.  Mode shapes tell bending from
torsion and in-plane modes (``bending_modes``): bending moves both long edges the same way out of the plane.
"""

from __future__ import annotations

import math

import numpy as np

from formulation.physics.scene import parse_scene
from formulation.physics.section_data import cover_data
from meshes import mesh_for_scene
from verification.analytic import modal as ref
from verification.solving import timed_solve

E_STRIP, H_STRIP, RHO_STRIP, L_STRIP, W_STRIP = 200e9, 1e-3, 7800.0, 1.0, 0.05
EI_STRIP = E_STRIP * W_STRIP * H_STRIP**3 / 12.0
RHOA_STRIP = RHO_STRIP * W_STRIP * H_STRIP
SUPPORTS = {"CF": {"clamped": ["x=0"]}, "CC": {"clamped": ["x=0", "x=L"]}, "SS": {"pinned": ["x=0", "x=L"]}}

PZT = {"youngs_modulus": 60e9, "poisson_ratio": 0.0, "density": 7500.0, "e31": -6.5, "permittivity": 1.3e-8}


def strip_scene(nx, kind="modal", ends="CF", modes=6, about="reference", tip_force=0.0, patches=(), form="exact",
                electrodes=None, load_steps=4, ny=2):
    """The steel strip; ``tip_force`` an axial dead force (N, > 0 tension) split on the two tip corners."""
    an = {"kind": kind, "modes": modes, "about": about, "curvature": form, "load_steps": load_steps}
    if electrodes:
        an["electrodes"] = electrodes
    data = {
        "title": f"strip {ends}, {kind}", "plate": {"length": L_STRIP, "width": W_STRIP},
        "materials": {"steel": {"youngs_modulus": E_STRIP, "poisson_ratio": 0.0, "density": RHO_STRIP}, "pzt": PZT},
        "laminate": {"base": {"material": "steel", "thickness": H_STRIP}}, "patches": list(patches),
        "mesh": {"nx": nx, "ny": ny}, "boundary": SUPPORTS[ends], "analysis": an,
    }
    if tip_force:
        data["loads"] = {"point": [{"at": [L_STRIP, y], "force": [tip_force / 2, 0.0, 0.0]} for y in (0.0, W_STRIP)]}
    return parse_scene(data)


def actuator_patch(voltage, h=0.2e-3):
    """Actuator layers of the same voltage on both faces of the whole strip: a membrane resultant, no moment."""
    lay = {"material": "pzt", "thickness": h, "role": "actuator", "voltage": voltage}
    return {"name": "act", "x": [0.0, L_STRIP], "y": [0.0, W_STRIP], "top": lay, "bottom": dict(lay)}


def bimorph_patch(h=0.25e-3, electrode="element"):
    """Sensor layers on both faces of the whole strip (a symmetric bimorph)."""
    lay = {"material": "pzt", "thickness": h, "role": "sensor", "electrode": electrode}
    return {"name": "bimorph", "x": [0.0, L_STRIP], "y": [0.0, W_STRIP], "top": lay, "bottom": dict(lay)}


E_PLATE, NU_PLATE, H_PLATE, RHO_PLATE, A_PLATE = 70e9, 0.3, 2e-3, 2700.0, 0.5
D_PLATE = E_PLATE * H_PLATE**3 / (12.0 * (1.0 - NU_PLATE**2))


def plate_scene(n, supports="SS", kind="modal", modes=6, voltage=None, form="exact"):
    """The square plate, every edge pinned (SS) or clamped (CC); ``voltage``: actuator layers (0.1 mm, same
    nu) on both faces of the whole plate (equal biaxial compression for V > 0 with these constants)."""
    edges = ["x=0", "x=L", "y=0", "y=W"]
    patches = []
    mats = {"al": {"youngs_modulus": E_PLATE, "poisson_ratio": NU_PLATE, "density": RHO_PLATE},
            "pzt": {**PZT, "poisson_ratio": NU_PLATE}}
    if voltage is not None:
        lay = {"material": "pzt", "thickness": 0.1e-3, "role": "actuator", "voltage": voltage}
        patches = [{"name": "act", "x": [0.0, A_PLATE], "y": [0.0, A_PLATE], "top": lay, "bottom": dict(lay)}]
    return parse_scene({
        "title": f"square plate {supports}, {kind}", "plate": {"length": A_PLATE, "width": A_PLATE},
        "materials": mats, "laminate": {"base": {"material": "al", "thickness": H_PLATE}}, "patches": patches,
        "mesh": {"nx": n, "ny": n}, "boundary": {"pinned" if supports == "SS" else "clamped": edges},
        "analysis": {"kind": kind, "modes": modes, "curvature": form},
    })


def string_beam_scene(nx, tension, modes=3, load_steps=2, prescribed=False):
    """The steel strip simply supported at both ends ([[boundary.fix]] u_z on x = 0 and x = L), held in-plane at
    x = 0 (u_x) and at (0, 0) (u_y), pulled by a line force tension / W along x on x = L: N_xx = tension / W
    uniform, so the string-beam formula holds exactly (nu = 0); modal about the static state.  ``prescribed``: the end
    x = L moved by T L / EA ([[boundary.fix]] u_x with a displacement) instead of the line force."""
    fixes = [{"edge": e, "components": ["uz"]} for e in ("x=0", "x=L")]
    fixes += [{"edge": "x=0", "components": ["ux"]}, {"at": [0.0, 0.0], "components": ["uy"]}]
    loads = {"line": [{"edge": "x=L", "force": [tension / W_STRIP, 0.0, 0.0]}]}
    if prescribed:  # the end moved by T L / EA instead (a uniform strain, the same N_xx)
        fixes.append({"edge": "x=L", "components": ["ux"], "displacement": [tension * L_STRIP / (E_STRIP * W_STRIP * H_STRIP)]})
        loads = {}
    return parse_scene({
        "title": "strip under tension", "plate": {"length": L_STRIP, "width": W_STRIP},
        "materials": {"steel": {"youngs_modulus": E_STRIP, "poisson_ratio": 0.0, "density": RHO_STRIP}},
        "laminate": {"base": {"material": "steel", "thickness": H_STRIP}},
        "mesh": {"nx": nx, "ny": 2}, "boundary": {"fix": fixes},
        "loads": loads, "analysis": {"kind": "modal", "modes": modes, "about": "static", "load_steps": load_steps},
    })


def string_beam(tension, count=3):
    """omega_n^2 = ((n pi / L)^4 EI + (n pi / L)^2 T) / rho_A of the strip, in Hz."""
    return [math.sqrt(((n * math.pi / L_STRIP) ** 4 * EI_STRIP + (n * math.pi / L_STRIP) ** 2 * tension) / RHOA_STRIP) / (2 * math.pi)
            for n in range(1, count + 1)]


def uniaxial_plate_scene(n, line_force, form="exact", modes=1):
    """The square aluminium plate simply supported on every edge ([[boundary.fix]] u_z, with its derivative along the
    edge), held in-plane only at x = 0 (u_x) and at the corner (0, 0) (u_y), compressed by a line force
    -line_force (N/m) along x on x = L: N_xx = -line_force, N_yy = N_xy = 0 everywhere (a uniform state meets every
    in-plane condition)."""
    fixes = [{"edge": e, "components": ["uz"]} for e in ("x=0", "x=L", "y=0", "y=W")]
    fixes += [{"edge": "x=0", "components": ["ux"]}, {"at": [0.0, 0.0], "components": ["uy"]}]
    return parse_scene({
        "title": "square plate SS, uniaxial compression", "plate": {"length": A_PLATE, "width": A_PLATE},
        "materials": {"al": {"youngs_modulus": E_PLATE, "poisson_ratio": NU_PLATE, "density": RHO_PLATE}},
        "laminate": {"base": {"material": "al", "thickness": H_PLATE}},
        "mesh": {"nx": n, "ny": n}, "boundary": {"fix": fixes},
        "loads": {"line": [{"edge": "x=L", "force": [-line_force, 0.0, 0.0]}]},
        "analysis": {"kind": "buckling", "modes": modes, "curvature": form},
    })


def section(scene, names):
    """The per-area constants (A, B, D, rho_A, actuators, sensor slots c, z, k) of the stack under the named patches."""
    return cover_data(scene, [tuple(names)])[tuple(names)]


def bending_modes(scene, count=3):
    """(frequencies Hz, run time s) of the first ``count`` bending modes of a strip (direct back end), told by
    their shapes (the nodal mode, (nodes, 9) coordinate changes): both long edges move out of the plane the same way."""
    sol, wall = timed_solve(scene)
    nodes = mesh_for_scene(scene).nodes
    low, high = nodes[:, 1] < 1e-12, nodes[:, 1] > W_STRIP - 1e-12
    out = []
    for mode in sol.modes:
        disp = mode.shape[0]
        uz0, uz1 = disp[low, 2], disp[high, 2]
        planar = np.abs(disp[:, 2]).max() < 0.5
        if not planar and np.allclose(uz0, uz1, atol=1e-3):
            out.append(mode.frequency)
    return out[:count], wall


def strip_reference(ends="CF", tension=0.0, count=3):
    """Euler-Bernoulli bending frequencies (Hz) of the steel strip."""
    return [w / (2 * math.pi) for w in ref.beam_frequencies(EI_STRIP, RHOA_STRIP, L_STRIP, tension, ends, count)]


def strip_convergence(meshes=(4, 8, 16, 32)):
    """Rows (elements, wall s, relative error of bending modes 1-3) of the cantilever strip (direct back end)."""
    reference = strip_reference("CF")
    rows = []
    for nx in meshes:
        freqs, wall = bending_modes(strip_scene(nx, modes=8))
        rows.append((nx, wall, [abs(f - r) / r for f, r in zip(freqs, reference, strict=True)]))
    return rows


def plate_frequencies(n, supports, modes=4, backend="direct"):
    """(lowest frequencies Hz of the square plate, run wall s)."""
    sol, wall = timed_solve(plate_scene(n, supports, modes=modes), backend)
    return [m.frequency for m in sol.modes], wall


def plate_reference(supports, count=4):
    """Navier (SS) or Leissa (CC) frequencies (Hz) of the square plate."""
    rho_h = RHO_PLATE * H_PLATE
    if supports == "SS":
        return [w / (2 * math.pi) for w, _ in ref.navier_frequencies(D_PLATE, rho_h, A_PLATE, A_PLATE, count)]
    return [lam / A_PLATE**2 * math.sqrt(D_PLATE / rho_h) / (2 * math.pi) for lam in ref.LEISSA_CCCC[:count]]


def _row(case, backend, mesh, result, reference, kind, wall):
    return dict(case=case, backend=backend, mesh=mesh, form="exact", result=result, reference=reference, reference_kind=kind,
                error=abs(result - reference) / abs(reference), wall=wall, newton="-")


def work_precision(meshes=(4, 8, 16, 32), backends=("direct", "fenicsx")):
    """Rows of the report's error-against-run-time table (verification.report): strip modes 1 and 3, the square
    plates' first mode, the plate's uniaxial buckling factor, on n x 2 strips and n x n plates; ``backends`` run
    the plates."""
    rows = []
    strip = strip_reference("CF")
    for nx in meshes:
        freqs, wall = bending_modes(strip_scene(nx, modes=8))
        for k in (0, 2):
            rows.append(_row(f"cantilever strip, bending mode {k + 1}", "direct", f"{nx} x 2", freqs[k], strip[k],
                             "analytic (Euler-Bernoulli)", wall))
    for backend in backends:
        for supports, kind in (("SS", "analytic (Navier)"), ("CC", "published (Leissa 1969)")):
            reference = plate_reference(supports, 1)[0]
            for n in meshes:
                f, wall = plate_frequencies(n, supports, modes=1, backend=backend)
                rows.append(_row(f"square plate {supports}, mode 1", backend, f"{n} x {n}", f[0], reference, kind, wall))
        for n in meshes:
            sol, wall = timed_solve(uniaxial_plate_scene(n, ref.uniaxial_buckling(D_PLATE, A_PLATE)), backend, must_converge=False)
            rows.append(_row("square plate SS, uniaxial buckling factor", backend, f"{n} x {n}", sol.modes[0].load_factor,
                             1.0, "analytic (4 pi^2 D / b^2)", wall))
    return rows


def table(rows):
    """Markdown lines of work_precision rows."""
    lines = ["| case | back end | mesh | result | reference | error | wall (s) |", "|---|---|---|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['case']} | {r['backend']} | {r['mesh']} | {r['result']:.8g} | {r['reference']:.8g} ({r['reference_kind']}) | "
                     f"{r['error']:.2e} | {r['wall']:.3f} |")
    return lines


if __name__ == "__main__":  # python -m verification.studies.modal: the table of reports/modal.md
    print("\n".join(table(work_precision())))
