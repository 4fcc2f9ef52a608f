"""The one check of every number read from a scene (finite, of bounded magnitude), shared by the
scene parser and the histories."""

from __future__ import annotations

import math

#: the largest magnitude of any number in a scene (SI units): far beyond every physical value, and low
#: enough that the products of the laminate and element integrals stay finite in double precision
MAX_MAGNITUDE = 1e30


def short_repr(val):
    """repr of a scene value, cut to 60 characters (an error line stays one short line)."""
    text = repr(val)
    return text if len(text) <= 60 else text[:57] + "..."


def as_number(val):
    """(float, None) for a finite number of magnitude <= MAX_MAGNITUDE, else (None, what is wrong)."""
    if isinstance(val, bool) or not isinstance(val, (int, float)):
        return None, f"must be a number, got {short_repr(val)}"
    if isinstance(val, int) and abs(val) > MAX_MAGNITUDE:
        return None, f"must be at most {MAX_MAGNITUDE:g} in magnitude, got {short_repr(val)}"
    val = float(val)
    if not math.isfinite(val):
        return None, f"must be finite, got {val}"
    if abs(val) > MAX_MAGNITUDE:
        return None, f"must be at most {MAX_MAGNITUDE:g} in magnitude, got {val:g}"
    return val, None
