"""Modified Newton in statics (formulation.algorithms.stepping.TangentReuse): its decisions, its answers
on a problem with a known solution, and the same decisions in both back ends."""

import numpy as np

from formulation.algorithms.newton import StopTest
from formulation.algorithms.stepping import LoadSteppingRun, TangentReuse, step_loads
from tests.formulation.algorithms.test_load_stepping import P, cardano


def test_reuse_decisions():
    """The rule as documented: the first two iterations factor; once an update contracted 1e-2 times the kept
    factorization is tried; a kept update larger than the previous is rejected (the next iteration factors);
    one that contracts less than 1e-2 times is taken, the next iteration factors."""
    r = TangentReuse()
    r.start(25)
    seq = []
    for energy in (1e-2, 1e-6, 1e-5, 1e-9, 5e-10, 1e-15, 1e-20, 1e-21):
        fresh = r.fresh()
        seq.append((fresh, r.accept(energy)))
    assert seq == [(True, True), (True, True),      # 1e-6 <= 1e-2 * 1e-2: converging
                   (False, False), (True, True),    # kept 1e-5 > 1e-6: rejected; fresh 1e-9
                   (False, True), (True, True),     # kept 5e-10: taken but slow; fresh 1e-15
                   (False, True), (False, True)]    # kept 1e-20, 1e-21 (<= previous; the last one slow)
    r.converged()
    r.start(25)  # 8 iterations <= 25 / 2: the next solve may reuse
    assert r.budget
    r.start(10)  # the last solve did not converge: full Newton
    assert not r.budget and r.fresh() and r.fresh() and r.fresh()


def test_modified_newton_on_the_cubic_meets_cardano():
    """u + u^3 = 10 lam with the shared stepping and TangentReuse (a derivative kept while it serves): every step
    within 4e-10 of Cardano's root (measured 3.7e-11: a kept derivative's last update leaves an error of first
order in it, full Newton's of second; the stop tolerance 1e-16 in energy is ~1e-8 in u), with fewer
derivatives than iterations."""
    stop, reuse, kept = StopTest(1e-16), TangentReuse(), {}
    counts = {"factorizations": 0, "iterations": 0}

    def solve_at(guess, lam):
        u = guess.copy()
        reuse.start(25)
        for it in range(1, 26):
            r = u + u**3 - P * lam
            if reuse.fresh():
                kept["k"] = 1.0 + 3.0 * u**2
                counts["factorizations"] += 1
            du = -r / kept["k"]
            energy = abs(float(du @ r))
            counts["iterations"] += 1
            if not reuse.accept(energy):
                continue
            if stop.converged(energy, float(np.abs(r).max()), lambda: 1e-300, exact=reuse.exact):
                reuse.converged()
                return u + du, it, float(np.abs(r).max())
            u = u + du
        raise FloatingPointError("no convergence")

    run = LoadSteppingRun()
    lams = []
    step_loads(solve_at, np.zeros(1), 10, 4, run, stop, on_step=lambda lam, u, its, rn: lams.append((lam, float(u[0]))))
    assert len(lams) == 10 and run.cutbacks == 0
    err = max(abs(u - cardano(lam)) / cardano(lam) for lam, u in lams)
    assert err <= 4e-10
    assert counts["factorizations"] < counts["iterations"]


def test_direct_modified_newton_matches_full_newton_on_case1():
    """Paper case 1 (the roll-up, 48 elements): modified Newton takes the same 10 load steps without cut-backs,
    with fewer factorizations than full Newton (67 of 75 measured), and every step's state within 1e-8 of
    full Newton's, relative to the largest displacement (measured 1.4e-9)."""
    from formulation.physics.scene import load_scene
    from verification.direct.static import solve_static

    scene = load_scene("verification/paper/scenes/case1.toml")
    full = solve_static(scene, progress=False, modified_newton=False)
    mod = solve_static(scene, progress=False)
    assert [lam for lam, _ in mod.states] == [lam for lam, _ in full.states] and mod.cutbacks == 0
    assert full.factorizations == sum(full.iterations) and mod.factorizations < full.factorizations
    a, b = np.array([u for _, u in full.states]), np.array([u for _, u in mod.states])
    assert np.abs(b - a).max() <= 1e-8 * np.abs(a[-1] - a[0]).max()
