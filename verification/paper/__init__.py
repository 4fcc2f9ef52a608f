"""The paper's examples (DIGEST secs. 3.1-3.4): one module per case, its scene file in ``scenes/``."""

from pathlib import Path

#: the paper's scene files, each with its assumptions written beside the numbers they affect
SCENES = Path(__file__).parent / "scenes"
