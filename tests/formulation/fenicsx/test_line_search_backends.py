"""The shared line search (formulation.algorithms.linesearch) gives the same iterates in both back ends.

With RISE_SLOPES = 0 (backtracking on every rise of the potential, not the default 1e6) it engages on
the elastica strip at PL^2/EI = 5 (8 el.): both back ends take the same Newton iterations per load step
and reach the same tip deflection (1e-8).  The two potentials agree to ~1e-8 (independent assemblies),
so a rise within that of the threshold may be judged differently: measured 150 and 153 shortened steps,
all but those the same steps, with the same iteration counts; 3% is allowed.  (The default threshold
leaves such borderline rises alone: it engages only on blow-ups.)"""

import numpy as np
import pytest

pytest.importorskip("dolfinx")

from formulation.algorithms import linesearch  # noqa: E402
from formulation.fenicsx.run import run_fenicsx  # noqa: E402
from verification.checks import elastica_scene  # noqa: E402
from verification.direct.run import run_direct  # noqa: E402


def test_both_back_ends_take_the_same_shortened_steps(monkeypatch):
    monkeypatch.setattr(linesearch, "RISE_SLOPES", 0.0)
    scene = elastica_scene(5.0, 8)
    direct, ok_d = run_direct(scene, progress=False)
    fenicsx, ok_f = run_fenicsx(scene, progress=False)
    assert ok_d and ok_f
    searches = direct["solver"]["line_searches"]
    assert searches > 20 and abs(fenicsx["solver"]["line_searches"] - searches) <= 0.03 * searches
    for key in ("newton_iterations", "cutbacks"):
        assert fenicsx["solver"][key] == direct["solver"][key], key
    a = np.array(direct["steps"][-1]["points"][0]["displacement"])
    b = np.array(fenicsx["steps"][-1]["points"][0]["displacement"])
    assert np.linalg.norm(b - a) <= 1e-8 * np.linalg.norm(a)
    monkeypatch.setattr(linesearch, "RISE_SLOPES", 1e6)  # the default: full steps only, fewer iterations
    plain, _ = run_direct(scene, progress=False)
    assert plain["solver"]["line_searches"] == 0
    assert sum(plain["solver"]["newton_iterations"]) < sum(direct["solver"]["newton_iterations"])
