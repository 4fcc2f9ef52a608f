"""Time histories of loads and actuator voltages: f(t) multiplies the scene's value.

Declared in a scene as ``[histories.NAME]`` tables and referred to by ``history = "NAME"``:

    kind = "constant"                  f = 1              (the default history, and the default kind)
    kind = "step",     t0 = 0.0        f = 0 for t < t0, 1 for t >= t0
    kind = "ramp",     t_ramp = 0.1    f = min(t / t_ramp, 1)
    kind = "harmonic", frequency = 5.0, amplitude = 1.0, phase = 0.0, offset = 0.0
                                       f = offset + amplitude sin(2 pi frequency t + phase)
    kind = "table",    t = [...], value = [...]   piecewise linear, constant beyond the ends
    kind = "release"                   f = 1 at t = 0, 0 for t > 0 (free vibration from a static state)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from formulation.physics.numbers import as_number

PARAMS = {
    "constant": {},
    "step": {"t0": 0.0},
    "ramp": {"t_ramp": None},
    "harmonic": {"frequency": None, "amplitude": 1.0, "phase": 0.0, "offset": 0.0},
    "table": {"t": None, "value": None},
    "release": {},
}


@dataclass(frozen=True)
class History:
    name: str
    kind: str = "constant"
    params: tuple = ()  # sorted (key, value) pairs

    def __call__(self, t):
        p = dict(self.params)
        if self.kind == "constant":
            return 1.0
        if self.kind == "step":
            return 1.0 if t >= p["t0"] else 0.0
        if self.kind == "ramp":
            return min(max(t, 0.0) / p["t_ramp"], 1.0)
        if self.kind == "harmonic":
            return p["offset"] + p["amplitude"] * math.sin(2 * math.pi * p["frequency"] * t + p["phase"])
        if self.kind == "table":
            return float(np.interp(t, p["t"], p["value"]))
        if self.kind == "release":
            return 1.0 if t <= 0.0 else 0.0
        raise ValueError(self.kind)

    def describe(self):
        """The history in words, with its units (``ancf-plate check``)."""
        p = dict(self.params)
        if self.kind == "step":
            return f"step: f = 0 before t0 = {p['t0']:g} s, then 1"
        if self.kind == "ramp":
            return f"ramp: f = t / {p['t_ramp']:g} s up to 1"
        if self.kind == "harmonic":
            return (f"harmonic: f = {p['offset']:g} + {p['amplitude']:g} sin(2 pi {p['frequency']:g} Hz t + {p['phase']:g} rad), "
                    f"period {1 / p['frequency']:g} s")
        if self.kind == "table":
            return f"table: {len(p['t'])} points, t from {p['t'][0]:g} s to {p['t'][-1]:g} s, f from {min(p['value']):g} to {max(p['value']):g}"
        return {"constant": "constant: f = 1", "release": "release: f = 1 at t = 0, then 0"}[self.kind]


CONSTANT = History("constant")


def parse_history(name, table, error):
    """A History from its scene table; ``error(key, message)`` raises the scene's error type."""
    kind = table.get("kind", "constant")
    if not isinstance(kind, str) or kind not in PARAMS:
        error("kind", f"must be one of {', '.join(map(repr, PARAMS))}, got {kind!r:.60}")
    allowed = PARAMS[kind]
    for key in table:
        if key != "kind" and key not in allowed:
            error(key, f"unknown key for a {kind} history (allowed: {', '.join(allowed) or 'none'})")
    params = {}
    for key, default in allowed.items():
        val = table.get(key, default)
        if val is None:
            error(key, "missing")
        if key in ("t", "value"):
            if not isinstance(val, list) or len(val) < 2:
                error(key, "must be a list of at least 2 numbers")
            val = tuple(_entry(v, key, k, error) for k, v in enumerate(val))
        else:
            val = _entry(val, key, None, error)
        params[key] = val
    if kind == "ramp" and params["t_ramp"] <= 0:
        error("t_ramp", "must be > 0")
    if kind == "harmonic" and params["frequency"] <= 0:
        error("frequency", "must be > 0")
    if kind == "table":
        if len(params["t"]) != len(params["value"]):
            error("value", f"needs as many entries as t ({len(params['t'])}), got {len(params['value'])}")
        if np.any(np.diff(params["t"]) <= 0):
            error("t", "must be strictly increasing")
    return History(name, kind, tuple(sorted(params.items())))


def _entry(val, key, k, error):
    num, problem = as_number(val)
    if problem:
        error(key if k is None else f"{key}[{k}]", problem)
    return num
