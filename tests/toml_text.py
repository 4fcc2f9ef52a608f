"""A small TOML writer for the test scenes (dicts of tables, arrays of tables, strings, numbers, lists)."""

from __future__ import annotations

import math


def _value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, float) and not math.isfinite(v):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(v)


def _key(k):
    return k if k.replace("_", "").replace("-", "").isalnum() else _value(k)


def _is_table_array(v):
    return isinstance(v, list) and v and all(isinstance(x, dict) for x in v)


def dumps(data, prefix=""):
    """TOML text of ``data``: scalars and inline values first, then sub-tables and arrays of tables."""
    lines, later = [], []
    for k, v in data.items():
        name = f"{prefix}.{_key(k)}" if prefix else _key(k)
        if isinstance(v, dict) and v and all(isinstance(x, dict) for x in v.values()):
            later.append(dumps(v, name))
        elif isinstance(v, dict):
            later.append(f"[{name}]\n" + dumps(v, name))
        elif _is_table_array(v):
            for item in v:
                later.append(f"[[{name}]]\n" + dumps(item, name))
        else:
            lines.append(f"{_key(k)} = {_value(v)}")
    return "\n".join(lines + later) + "\n"
