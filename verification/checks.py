"""Verification checks: each compares one number with a reference under a stated tolerance.

A check function returns a list of :class:`Check`; :data:`REGISTRY` lists them with the suite
they belong to ("quick" ones also run in the full suite).  ``python -m verification`` (or
``ancf-plate verify``) runs them and writes the report (:mod:`verification.report`).
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field

import numpy as np

from formulation.api import set_key
from formulation.physics.scene import load_scene, parse_scene
from verification.analytic import load_cases as lc
from verification.analytic import modal as modal_ref
from verification.analytic.references import elastica_tip, euler_bernoulli_frequency, laminate_free_curvature, roll_up_tip
from verification.direct.model import build_model
from verification.direct.post import strains_at
from verification.paper import CROSS_CHECK, PRODUCT, SCENES, case1
from verification.peers import exudyn as peer_exudyn
from verification.peers import exudyn_modal
from verification.solving import newton_iterations, relative_difference, sweep, timed_solve
from verification.studies import modal as modal_study


@dataclass
class Check:
    case: str
    quantity: str
    value: float
    reference: float
    source: str  # where the reference comes from
    tolerance: float  # relative unless absolute is True
    backend: str = "direct"
    absolute: bool = False
    wall: float = 0.0
    extra: dict = field(default_factory=dict)

    @property
    def error(self):
        diff = abs(self.value - self.reference)
        return diff if self.absolute else diff / max(abs(self.reference), 1e-300)

    @property
    def passed(self):
        return bool(np.isfinite(self.value)) and self.error <= self.tolerance

    def as_dict(self):
        return {**asdict(self), "error": self.error, "passed": self.passed}


REGISTRY = []


class SkipCheck(Exception):
    """A check that cannot run here (an optional peer not installed): reported as not run, not failed."""


def check(quick=False):
    def deco(fn):
        REGISTRY.append((fn, quick))
        return fn
    return deco


# --------------------------------------------------------------------------- scenes of the references
E_STRIP, H_STRIP = 200e9, 1e-3


def with_values(data, values):
    """Scene tables ``data`` with the key paths of ``values`` set (formulation.api.set_key), as a Scene."""
    for path, value in values.items():
        data = set_key(data, path, value)
    return parse_scene(data)


def elastica_load(alpha, length=1.0, width=0.05, thickness=H_STRIP):
    """The elastica strip's values of a dead transverse tip load P = alpha EI / L^2 (key paths for
    Simulation.set): P / 2 on each tip corner, and the load steps it needs."""
    P = alpha * E_STRIP * width * thickness**3 / 12 / length**2
    return {"title": f"elastica strip, P L^2 / EI = {alpha:g}", "loads.point[0].force": [0, 0, P / 2],
            "loads.point[1].force": [0, 0, P / 2], "analysis.load_steps": max(10, int(2 * alpha))}


def elastica_scene(alpha, nx, length=1.0, width=0.05, form="exact", thickness=H_STRIP, nu=0.0, ny=1):
    """A cantilever strip (nu = 0 unless given) under a dead transverse tip load P = alpha EI / L^2."""
    return with_values({
        "plate": {"length": length, "width": width},
        "materials": {"steel": {"youngs_modulus": E_STRIP, "poisson_ratio": nu, "density": 7800.0}},
        "laminate": {"base": {"material": "steel", "thickness": thickness}},
        "mesh": {"nx": nx, "ny": ny}, "boundary": {"clamped": ["x=0"]},
        "loads": {"point": [{"at": [length, 0.0]}, {"at": [length, width]}]},
        "analysis": {"curvature": form, "max_iterations": 40},
        "outputs": {"points": [{"name": "tip", "at": [length, width / 2]}]},
    }, elastica_load(alpha, length, width, thickness))


def bimorph_voltage(voltage, steps=8, unimorph=False):
    """The piezo strip's values of an actuator voltage (key paths for Simulation.set): bimorph top +V, bottom -V;
    unimorph top +V; and the load steps."""
    values = {"title": f"{'unimorph' if unimorph else 'bimorph'} strip, {voltage:g} V", "patches.piezo.top.voltage": voltage,
              "analysis.load_steps": steps}
    if not unimorph:
        values["patches.piezo.bottom.voltage"] = -voltage
    return values


def bimorph_scene(voltage, nx, length=0.5, width=1e-3, unimorph=False, steps=8, form="exact"):
    """A nu = 0 strip fully covered by piezo layers; bimorph: top +V, bottom -V (a pure moment);
    unimorph: top actuator only (membrane and bending coupled through B)."""
    top = {"material": "pzt", "thickness": 0.25e-3, "role": "actuator"}
    patch = {"name": "piezo", "x": [0.0, length], "y": [0.0, width], "top": top}
    if not unimorph:
        patch["bottom"] = dict(top)
    return with_values({
        "plate": {"length": length, "width": width},
        "materials": {"base": {"youngs_modulus": 1e9, "poisson_ratio": 0.0, "density": 1200.0},
                      "pzt": {"youngs_modulus": 2e9, "poisson_ratio": 0.0, "density": 1800.0, "e31": -10.0, "permittivity": 1e-8}},
        "laminate": {"base": {"material": "base", "thickness": 0.5e-3}}, "patches": [patch],
        "mesh": {"nx": nx, "ny": 1}, "boundary": {"clamped": ["x=0"]},
        "analysis": {"curvature": form, "max_iterations": 40},
        "outputs": {"points": [{"name": "tip", "at": [length, width / 2]}, {"name": "probe", "at": [0.75 * length, width / 2]}]},
    }, bimorph_voltage(voltage, steps, unimorph))


def free_curvature(scene):
    """CLT curvature and strain of the scene's (only) laminated stack."""
    model = build_model(scene)
    sec = next(s for c, s in model.sections.items() if c)
    return laminate_free_curvature(sec.A, sec.B, sec.D, model.n_act[0], model.m_act[0])


# --------------------------------------------------------------------------- the checks
@check(quick=True)
def case1_vs_abaqus():
    """The product (FEniCSx) against ABAQUS, the direct back end's tip beside it (verification.paper.case1.run)."""
    out = []
    rows = {form: case1.run(form, 48) for form in ("exact", "simplified")}
    for form, r in rows.items():
        out.append(Check("paper case 1 (48 el.)", f"tip u_z, {form} curvature (m)", r["tip_uz"], case1.ABAQUS_TIP,
                         "ABAQUS, paper sec. 3.1", 0.02, backend=PRODUCT, wall=r["wall_s"]))
        out.append(Check("paper case 1 (48 el.)", f"tip u_z, {form} curvature: |fenicsx - direct| / |direct|",
                         r["difference"]["tip_uz"], 0.0, "direct back end, same mesh and Gauss rule", 1e-8, backend=PRODUCT,
                         absolute=True, wall=r[f"{CROSS_CHECK}_wall_s"]))
    out.append(Check("paper case 1 (48 el.)", "tip u_z, simplified vs exact (m)", rows["simplified"]["tip_uz"], rows["exact"]["tip_uz"],
                     "paper: the two forms agree", 0.005, backend=PRODUCT))
    return out


@check(quick=True)
def elastica_quick():
    return _elastica((1.0, 5.0), 16)


@check()
def elastica_full():
    return _elastica((1.0, 2.0, 5.0, 10.0, 20.0), 32)


def sweeps_by_mesh(values, mesh_of):
    """{mesh: [values on it]} in the order of ``values``: the sweeps one Simulation each can run."""
    groups = {}
    for v in values:
        groups.setdefault(mesh_of(v), []).append(v)
    return groups


def _elastica(alphas, nx):
    """The tip load swept on one Simulation per mesh (the larger rotations need a finer mesh for the same tolerance)."""
    out = []
    tol = 2e-3 if nx < 32 else 2e-4
    for nx_a, group in sweeps_by_mesh(alphas, lambda alpha: nx if alpha <= 10 else 2 * nx).items():
        runs = sweep(elastica_scene(group[0], nx_a), [elastica_load(alpha) for alpha in group])
        for alpha, (sol, wall) in zip(group, runs, strict=True):
            x, z, _ = elastica_tip(alpha)
            d = sol.points["tip"]
            out.append(Check(f"elastica strip, PL^2/EI = {alpha:g} ({nx_a} el.)", "tip deflection w/L", d[2], z,
                             "Euler elastica (Bisshopp-Drucker), shooting in verification.analytic.references", tol, wall=wall,
                             extra={"newton_iterations": newton_iterations(sol)}))
            out.append(Check(f"elastica strip, PL^2/EI = {alpha:g} ({nx_a} el.)", "tip x/L", 1.0 + d[0], x,
                             "Euler elastica (Bisshopp-Drucker)", tol, wall=0.0))
    return out


@check(quick=True)
def roll_up_quick():
    return _roll_up((0.5, 1.0), 16, 2e-3)


@check()
def roll_up_full():
    return _roll_up((0.25, 0.5, 1.0, 1.25), 32, 1e-4)


def _roll_up(fractions, nx, tol):
    """A bimorph strip rolled by its voltage into fractions of a full circle (k L = 2 pi fraction)."""
    length = 0.5
    _, kap1 = free_curvature(bimorph_scene(1.0, 1))
    volts = [2 * math.pi * frac / (length * kap1[0]) for frac in fractions]
    steps = [max(4, int(16 * frac)) for frac in fractions]
    runs = sweep(bimorph_scene(volts[0], nx, steps=steps[0]), [bimorph_voltage(v, n) for v, n in zip(volts, steps, strict=True)])
    out = []
    for frac, volt, (sol, wall) in zip(fractions, volts, runs, strict=True):
        d = sol.points["tip"]
        x, z = roll_up_tip(kap1[0] * volt, length)
        err = math.hypot(length + d[0] - x, d[2] - z) / length
        out.append(Check(f"bimorph roll-up to {frac:g} circle ({nx} el.)", "|r_tip - r_arc| / L", err, 0.0,
                         "circular arc of curvature M_E / D (pure bending)", tol, absolute=True, wall=wall,
                         extra={"voltage": volt}))
    return out


@check(quick=True)
def small_voltage_laminate_theory():
    """Curvature far from the clamp at 0.1 mV against classical laminate theory: bimorph and unimorph.

    The voltage is small enough for geometric linearity: at 1 V these compliant strips rotate by
    ~0.02 rad and the tiny unimorph membrane strain (2.7e-6) is then resolved only on fine meshes
    (24% off at 16 elements, 2e-5 at 64: membrane locking of the cubic element under rotation)."""
    out = []
    for unimorph in (False, True):
        scene = bimorph_scene(1e-4, 16, width=0.05, unimorph=unimorph, steps=1)
        eps_ref, kap_ref = free_curvature(scene)
        sol, wall = timed_solve(scene)
        eps, kap = strains_at(build_model(scene), sol.q.ravel(), (0.375, 0.025))
        name = "unimorph" if unimorph else "bimorph"
        out.append(Check(f"{name} strip at 0.1 mV (16 el.)", "kappa_xx at x = 0.75 L (1/m)", kap[0], kap_ref[0],
                         "classical laminate theory (A, B, D of the stack)", 1e-5, wall=wall))
        if unimorph:
            out.append(Check(f"{name} strip at 0.1 mV (16 el.)", "eps_xx at x = 0.75 L", eps[0], eps_ref[0],
                             "classical laminate theory", 1e-5))
    return out


def first_frequency_scene(time_step=None, end_periods=4.2, nx=8):
    """A nu = 0 strip released from a small static tip deflection, and its Euler-Bernoulli period."""
    L, W, H, E, rho = 0.5, 0.05, 1e-3, 200e9, 7800.0
    period = 2 * math.pi / euler_bernoulli_frequency(E * W * H**3 / 12, rho * W * H, L)
    scene = parse_scene({
        "title": "free vibration strip", "plate": {"length": L, "width": W},
        "materials": {"steel": {"youngs_modulus": E, "poisson_ratio": 0.0, "density": rho}},
        "laminate": {"base": {"material": "steel", "thickness": H}},
        "mesh": {"nx": nx, "ny": 1}, "boundary": {"clamped": ["x=0"]},
        "histories": {"release": {"kind": "release"}},
        "loads": {"point": [{"at": [L, 0.0], "force": [0, 0, -5e-4], "history": "release"},
                            {"at": [L, W], "force": [0, 0, -5e-4], "history": "release"}]},
        "analysis": {"kind": "dynamic", "end_time": end_periods * period, "time_step": time_step or period / 100,
                     "initial": "static", "load_steps": 1},
        "outputs": {"points": [{"name": "tip", "at": [L, W / 2]}]},
    })
    return scene, period


@check(quick=True)
def first_frequency():
    """Free vibration of a nu = 0 strip: period from zero crossings against Euler-Bernoulli."""
    scene, period = first_frequency_scene()
    sol, wall = timed_solve(scene)
    t, uz = sol.history["t"], sol.history["tip_uz"]
    s = np.sign(uz)
    idx = np.flatnonzero(s[:-1] * s[1:] < 0)
    tc = t[idx] - uz[idx] * (t[idx + 1] - t[idx]) / (uz[idx + 1] - uz[idx])
    measured = 2 * (tc[-1] - tc[0]) / (len(tc) - 1)
    return [Check("strip free vibration (8 el., 100 steps/period)", "first period (s)", measured, period,
                  "Euler-Bernoulli cantilever 1.8751^2 sqrt(EI / rho A L^4)", 0.01, wall=wall)]


def corner_plate_scene(nx=6, ny=4, force=-20.0):
    """A mechanical 0.6 m x 0.4 m cantilever plate (the case 2 base, no piezo) under a corner force."""
    return parse_scene({
        "title": "plate under a corner force", "plate": {"length": 0.6, "width": 0.4},
        "materials": {"al": {"youngs_modulus": 73e9, "poisson_ratio": 0.3, "density": 2700.0}},
        "laminate": {"base": {"material": "al", "thickness": 2e-3}},
        "mesh": {"nx": nx, "ny": ny}, "boundary": {"clamped": ["x=0"]},
        "loads": {"point": [{"at": [0.6, 0.4], "force": [0, 0, force]}]},
        "analysis": {"load_steps": 10, "max_iterations": 40},
        "outputs": {"points": [{"name": "corner", "at": [0.6, 0.4]}]},
    })


@check(quick=True)
def exudyn_peer():
    """Exudyn's ObjectANCFThinPlate on the same meshes and nodal loads (optional extra)."""
    if not peer_exudyn.available():
        raise SkipCheck("Exudyn is not installed (optional extra: pip install exudyn; no wheel for every Python)")
    cases = [("paper case 1 (48 el.)", load_case1(), "tip"), ("elastica strip, PL^2/EI = 5 (16 el.)", elastica_scene(5.0, 16), "tip"),
             ("plate corner force 20 N (6 x 4 el.)", corner_plate_scene(), "corner")]
    out = []
    for name, scene, point in cases:
        ours, wall = timed_solve(scene)
        d = ours.points[point]
        peer, wall_peer = peer_exudyn.solve_static_exudyn(scene)
        out.append(Check(name, "u_z, Exudyn vs direct (m)", float(peer[point][2]), d[2],
                         "direct back end, same mesh and nodal loads; Exudyn's curvature measure differs", 1e-4,
                         backend="exudyn", wall=wall_peer, extra={"direct_wall": wall, "ratio": wall_peer / wall}))
    return out


def small_release_scene(rho_inf, steps_per_period, periods=1.0, force=-1e-4):
    """The first_frequency strip (8 x 1) released from a tip force ``force`` (w/L = 1e-5 at -1e-4 N: linear),
    rho_inf and T / steps_per_period."""
    scene, period = first_frequency_scene(end_periods=periods)
    raw = scene.raw
    raw["analysis"].update(time_step=period / steps_per_period, rho_inf=rho_inf)
    for load in raw["loads"]["point"]:
        load["force"] = [0.0, 0.0, force / 2]
    return parse_scene(raw), period


def exudyn_dynamic_histories(rho_inf, steps_per_period, periods=1.0, force=-1e-4):
    """(times, Exudyn tip u_z, direct tip u_z, Exudyn wall, direct wall) of the released strip."""
    scene, _ = small_release_scene(rho_inf, steps_per_period, periods, force)
    t_peer, peer, wall_peer = peer_exudyn.solve_dynamic_exudyn(scene)
    ours, wall = timed_solve(scene)
    t, uz = ours.history["t"], ours.history["tip_uz"]
    if len(t) != len(t_peer) or np.abs(t - t_peer).max() > 1e-9 * t[-1]:
        raise RuntimeError("Exudyn's output times differ from the scene's")
    return t, peer["tip"][:, 2], uz, wall_peer, wall


@check(quick=True)
def exudyn_dynamic_peer():
    """Small-amplitude free vibration against Exudyn's generalized-alpha (optional extra): released from a
    static state, rho_inf = 1 and 0.9, one period at T/50 (the release start: the load is off in a_0)."""
    if not peer_exudyn.available():
        raise SkipCheck("Exudyn is not installed (optional extra: pip install exudyn; no wheel for every Python)")
    out = []
    for rho in (1.0, 0.9):
        t, peer, uz, wall_peer, wall = exudyn_dynamic_histories(rho, 50)
        err = float(np.abs(peer - uz).max() / np.abs(uz).max())
        out.append(Check(f"strip free vibration, w/L = 1e-5, rho_inf = {rho:g}, T/50, 1 period (8 el.)",
                         "max |u_z Exudyn - u_z direct| / max |u_z|", err, 0.0,
                         "Exudyn ObjectANCFThinPlate, generalized-alpha (Arnold-Bruls), same mesh, release and steps",
                         1e-8, backend="exudyn", absolute=True, wall=wall_peer, extra={"direct_wall": wall}))
    return out


def load_case1():
    return load_scene(case1.SCENE)


def agreement_checks(cases):
    """Output-point displacements and sensor voltages of the two back ends on the same mesh and rule."""
    out = []
    for name, scene in cases:
        ref, wall_d = timed_solve(scene)
        got, wall_f = timed_solve(scene, "fenicsx")
        for point, u_ref in ref.points.items():
            err = relative_difference(got.points[point], u_ref)
            out.append(Check(name, f"u at {point}: max|u_fenicsx - u_direct| / max|u_direct|", err, 0.0,
                             "direct back end, same mesh and Gauss rule", 1e-8, backend="fenicsx", absolute=True, wall=wall_f,
                             extra={"direct_wall": wall_d}))
        for layer, volts in ref.sensor_voltages.items():
            err = relative_difference(got.sensor_voltages[layer], volts)
            out.append(Check(name, f"sensor voltages {layer}: max rel. difference", err, 0.0, "direct back end", 1e-8,
                             backend="fenicsx", absolute=True))
    return out


def _scene_file(case, **over):


    return load_scene(SCENES / f"{case}.toml", over or None)


@check(quick=True)
def backends_agree_quick():
    return agreement_checks([
        ("paper case 1, 8 el.", _scene_file("case1", mesh={"nx": 8}, analysis={"load_steps": 5})),
        ("paper case 3a (6 x 4), 400 V", _scene_file("case3a")),
        ("paper case 3c, 8 x 4, 500 V", _scene_file("case3c", mesh={"nx": 12, "ny": 4}, analysis={"load_steps": 4})),
    ])


@check()
def backends_agree_full():
    cases = [("paper case 1, 48 el.", _scene_file("case1")), ("paper case 2 (6 x 4), 100 N", _scene_file("case2")),
             ("paper case 3b, 24 x 12, 1000 V", _scene_file("case3b")), ("paper case 3c, 24 x 12, 500 V", _scene_file("case3c"))]
    for form in ("simplified", "linear"):
        cases.append((f"paper case 3a, {form} curvature", _scene_file("case3a", analysis={"curvature": form})))
    return agreement_checks(cases)


# --------------------------------------------------------------------------- distributed loads, supports
#: the relative error of the quarter plates on 16 x 16 elements (measured 1.03e-3 simply supported, 1.96e-3
#: clamped, both back ends: the discretisation error, order 2) with the tolerances at about twice it
PLATE_TOLERANCE = {"simply": 2e-3, "clamped": 4e-3}


@check(quick=True)
def pressure_loads():
    """Uniform pressure on square plates (quarter models), a cantilever under its own weight and an end line
    force, against closed forms, in both back ends; the two back ends on a follower pressure at large deflection."""
    out = []
    for support in ("simply", "clamped"):
        ref = lc.square_plate_reference(support)
        for backend in ("direct", "fenicsx"):
            res, wall = timed_solve(lc.square_plate(support, 16, quarter=True), backend)
            name = "simply supported" if support == "simply" else "clamped"
            out.append(Check(f"square plate, uniform pressure, {name} (quarter, 16 x 16)", "centre w (m)", res.points["centre"][2], ref,
                             "Navier's series" if support == "simply" else "Timoshenko's superposition (0.00126532 q a^4 / D)",
                             PLATE_TOLERANCE[support], backend=backend, wall=wall))
    for backend in ("direct", "fenicsx"):
        res, wall = timed_solve(lc.weight_cantilever(8), backend)
        out.append(Check("cantilever under its own weight (8 el.)", "tip w (m)", res.points["tip"][2],
                         lc.weight_cantilever_reference(), "q L^4 / (8 EI); (w / L)^2 = 2e-6 nonlinearity", 1e-5,
                         backend=backend, wall=wall))
        _, z, _ = elastica_tip(5.0)
        res, wall = timed_solve(lc.line_elastica(elastica_scene(5.0, 16)), backend)
        out.append(Check("elastica strip, end line force, PL^2/EI = 5 (16 el.)", "tip deflection w/L", res.points["tip"][2], z,
                         "Euler elastica (Bisshopp-Drucker)", 4e-3, backend=backend, wall=wall))
    return out + agreement_checks([(f"strip under a {kind} pressure, 4 x 2, w ~ 0.8 L", lc.pressure_strip(follower))
                                   for kind, follower in (("dead", False), ("follower", True))])
# --------------------------------------------------------------------------- modal analysis and linear buckling
def _modes(scene, backend="direct"):
    sol, wall = timed_solve(scene, backend)
    return [m.frequency if scene.analysis.kind == "modal" else m.load_factor for m in sol.modes], wall


@check(quick=True)
def modal_and_buckling():
    """Frequencies and buckling factors against beam and plate theory (verification.studies.modal, analytic.modal)."""
    out = []
    freqs, wall = modal_study.bending_modes(modal_study.strip_scene(16, modes=8))
    for k, (f, r) in enumerate(zip(freqs, modal_study.strip_reference("CF"), strict=True)):
        out.append(Check("cantilever strip (16 x 2)", f"bending mode {k + 1} (Hz)", f, r, "Euler-Bernoulli", (1.5e-6, 5e-5, 4e-4)[k],
                         wall=wall if k == 0 else 0.0))
    for supports, source, tol in (("SS", "Navier (exact)", 2e-2), ("CC", "Leissa 1969, Table 4.23", 4e-2)):
        f, wall = modal_study.plate_frequencies(16, supports, modes=1)
        out.append(Check(f"square plate {supports} (16 x 16)", "mode 1 (Hz)", f[0], modal_study.plate_reference(supports, 1)[0],
                         source, tol, wall=wall))
    t0 = time.perf_counter()
    f = {el: modal_study.bending_modes(modal_study.strip_scene(32, modes=8, patches=[modal_study.bimorph_patch()], electrodes=el))[0]
         for el in ("open", "short")}
    sec = modal_study.section(modal_study.strip_scene(1, patches=[modal_study.bimorph_patch()]), ["bimorph"])
    out.append(Check("bimorph strip, element electrodes (32 x 2)", "k^2 = (f_oc^2 - f_sc^2) / f_sc^2, mode 1",
                     (f["open"][0] ** 2 - f["short"][0] ** 2) / f["short"][0] ** 2,
                     modal_ref.strip_coupling(sec.A, sec.B, sec.D, sec.sensors), "laminate constants (open sensors condensed)",
                     1.5e-2, wall=time.perf_counter() - t0))
    got, wall = _modes(modal_study.strip_scene(16, modes=1, about="static", tip_force=50.0, load_steps=2))
    out.append(Check("cantilever strip, axial tip tension 50 N (16 x 2)", "mode 1 about the static state (Hz)", got[0],
                     modal_study.strip_reference("CF", 50.0, 1)[0], "beam-column determinant (dead axial load)", 5e-4, wall=wall))
    got, wall = _modes(modal_study.string_beam_scene(16, 200.0, modes=1))
    out.append(Check("simply supported strip, line force 200 N on its end (16 x 2)", "mode 1 about the static state (Hz)",
                     got[0], modal_study.string_beam(200.0, 1)[0], "string-beam formula", 1.5e-4, wall=wall))
    N = modal_ref.uniaxial_buckling(modal_study.D_PLATE, modal_study.A_PLATE)
    got, wall = _modes(modal_study.uniaxial_plate_scene(16, N))
    out.append(Check("square plate SS, line force on x = L (16 x 16)", "uniaxial buckling factor of N = 4 pi^2 D / b^2", got[0], 1.0,
                     "Timoshenko & Gere, sec. 9.2", 4e-2, wall=wall))
    P = modal_ref.euler_column(modal_study.EI_STRIP, modal_study.L_STRIP)
    scene = modal_study.strip_scene(16, kind="buckling", modes=1, tip_force=-P, ny=1, form="linear")
    got, wall = _modes(scene)
    out.append(Check("compressed cantilever strip (16 x 1)", "buckling factor of P = pi^2 EI / 4 L^2", got[0], 1.0, "Euler column",
                     3e-6, wall=wall))
    got_f, wall_f = _modes(scene, "fenicsx")
    out.append(Check("compressed cantilever strip (16 x 1)", "buckling factor, |fenicsx - direct| / direct", abs(got_f[0] / got[0] - 1),
                     0.0, "direct back end", 1e-6, backend="fenicsx", absolute=True, wall=wall_f))
    scene = modal_study.plate_scene(16, "SS", kind="buckling", modes=1, voltage=100.0)
    sec = modal_study.section(scene, ["act"])
    got, wall = _modes(scene)
    out.append(Check("square plate SS, actuators on both faces (16 x 16)", "biaxial buckling factor", got[0],
                     modal_ref.biaxial_buckling(sec.D[0, 0], modal_study.A_PLATE) / sec.actuator_totals()[0][0],
                     "2 pi^2 D / a^2 (Timoshenko & Gere)", 3e-2, wall=wall))
    scene = modal_study.strip_scene(16, modes=4, patches=[modal_study.bimorph_patch()])
    a, _ = _modes(scene)
    b, wall_f = _modes(scene, "fenicsx")
    out.append(Check("bimorph strip, open electrodes (16 x 2)", "modes 1-4: max |f_fenicsx - f_direct| / f_direct",
                     float(np.max(np.abs(np.array(b) / np.array(a) - 1))), 0.0, "direct back end", 1e-6, backend="fenicsx",
                     absolute=True, wall=wall_f))
    return out


@check(quick=True)
def exudyn_modal_peer():
    """Eigenfrequencies of Exudyn's ANCF thin plate on the same meshes (optional extra, verification.peers.exudyn_modal)."""
    if not exudyn_modal.available():
        raise SkipCheck("Exudyn is not installed (optional extra: pip install exudyn; no wheel for every Python)")
    out = []
    for name, scene in (("cantilever strip (16 x 2)", modal_study.strip_scene(16, modes=6)),
                        ("square plate SS (8 x 8)", modal_study.plate_scene(8, "SS", modes=6)),
                        ("square plate CC (8 x 8)", modal_study.plate_scene(8, "CC", modes=6))):
        ours, wall = _modes(scene)
        peer, wall_peer = exudyn_modal.frequencies_exudyn(scene, 6)
        err = float(np.max(np.abs(np.array(peer) / np.array(ours) - 1.0)))
        out.append(Check(name, "modes 1-6: max |f_exudyn - f_direct| / f_direct", err, 0.0,
                         "direct back end, same mesh (both linearise the same plate about the reference)", 1e-8, backend="exudyn",
                         absolute=True, wall=wall_peer, extra={"direct_wall": wall}))
    return out
