"""Eigenvalue analyses (modal, linear buckling): what both back ends share that is not physics.

Each back end linearises its own discrete problem and solves its own eigenproblem (the direct back end:
SciPy's ARPACK on an explicitly condensed system; the FEniCSx back end: SLEPc on the distributed one);
here are only the conversion of eigenvalues into result entries, the selection of the buckling factors,
and the step of the central difference that the direct back end differentiates its tangent with.

Modal:      K x = omega^2 M x,          entries {"index", "frequency" (Hz), "omega" (rad/s)}, lowest first.
Buckling:   (K + lam K_sigma) x = 0,    solved as -K_sigma x = nu K x (K positive definite) with
            lam = 1 / nu:  entries {"index", "load_factor"}, the lowest positive lam first (nu > 0).
"""

from __future__ import annotations

import math

import numpy as np

#: relative size of the step (a strain or rotation increment) of a central difference of the tangent
DIFFERENCE_STEP = 1e-5


#: the shift-and-invert shift of a free plate (no support: its stiffness has six rigid-body modes at omega = 0) relative
#: to max_i K_ii / max_i M_ii (about the largest eigenvalue): below every eigenvalue, so the nearest ones are the lowest
FREE_SHIFT = 1e-8


def modal_shift(supported, k_max, m_max):
    """The shift of a modal analysis's shift-and-invert: 0 for a supported plate (K positive definite), else
    -FREE_SHIFT k_max / m_max (K singular; K - shift M is positive definite)."""
    return 0.0 if supported else -FREE_SHIFT * float(k_max) / float(m_max)


def frequency_entries(omega2, modes):
    """The lowest ``modes`` eigenvalues omega^2 (rad^2/s^2) as result entries, lowest first.

    Round-off can leave an eigenvalue of a (nearly) singular K a little below zero; those are reported
    as omega = 0 (a mechanism), not as a NaN."""
    values = np.sort(np.asarray(omega2, dtype=float))[:modes]
    out = []
    for k, w2 in enumerate(values):
        omega = math.sqrt(max(float(w2), 0.0))
        out.append({"index": k + 1, "frequency": omega / (2.0 * math.pi), "omega": omega})
    return out


def buckling_entries(nu, modes):
    """Buckling entries from the eigenvalues nu = 1 / lam of -K_sigma x = nu K x: the positive ones, largest
    nu (lowest load factor) first.  Also returns the order of the kept ones in ``nu`` (for the shapes)."""
    nu = np.asarray(nu, dtype=float)
    keep = [int(i) for i in np.argsort(-nu) if nu[i] > 0.0][:modes]
    return [{"index": k + 1, "load_factor": 1.0 / float(nu[i])} for k, i in enumerate(keep)], keep


def difference_step(direction_max):
    """The step h of a central difference along a direction whose largest (dimensionless) entry is
    ``direction_max``: h direction_max = DIFFERENCE_STEP (truncation ~ 1e-10, round-off ~ 1e-11 relative)."""
    return DIFFERENCE_STEP / max(float(direction_max), 1e-300)
