"""Compare two verification.json reports number by number: ``python -m verification.compare_reports OLD NEW``.

Prints every check, work-precision and stability value whose relative change exceeds ``--rtol``
(default 1e-10), and the largest change per section; exit 1 if any exceeds it.  Used to show that a
refactoring left every reported number unchanged.
"""

from __future__ import annotations

import argparse
import json
import math
import sys


def _key(row, fields):
    return tuple(str(row.get(f)) for f in fields)


def _values(rows, fields, value):
    return {_key(r, fields): r.get(value) for r in rows}


SECTIONS = {"checks": (("case", "quantity", "backend"), "value"),
            "work_precision": (("case", "backend", "mesh", "form"), "result"),
            "stability": (("case", "backend", "mesh", "form"), "result")}


def compare(old, new, rtol):
    bad, worst = [], {}
    for section, (fields, value) in SECTIONS.items():
        a, b = _values(old.get(section, []), fields, value), _values(new.get(section, []), fields, value)
        for key in sorted(set(a) & set(b)):
            x, y = a[key], b[key]
            if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in (x, y)):
                continue
            rel = abs(y - x) / max(abs(x), 1e-300)
            worst[section] = max(worst.get(section, 0.0), rel)
            if rel > rtol:
                bad.append((section, key, x, y, rel))
        for key in sorted(set(a) ^ set(b)):
            bad.append((section, key, a.get(key), b.get(key), math.inf))
    return bad, worst


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m verification.compare_reports", description=__doc__.splitlines()[0])
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("--rtol", type=float, default=1e-10)
    args = ap.parse_args(argv)
    with open(args.old) as f_old, open(args.new) as f_new:
        bad, worst = compare(json.load(f_old), json.load(f_new), args.rtol)
    for section, rel in worst.items():
        print(f"{section}: largest relative change {rel:.2e}")
    for section, key, x, y, rel in bad:
        print(f"  {section} {' / '.join(key)}: {x!r} -> {y!r} ({rel:.2e})")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
