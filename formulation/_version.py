"""The package version: the installed distribution's, else pyproject.toml's (a source tree on PYTHONPATH)."""

from __future__ import annotations

import re
from importlib import metadata
from pathlib import Path


def _version():
    try:
        return metadata.version("ancf-plate")
    except metadata.PackageNotFoundError:
        text = (Path(__file__).resolve().parent.parent / "pyproject.toml").read_text()
        return re.search(r'^version = "([^"]+)"', text, re.M).group(1)


__version__ = _version()
