"""The one plotting helper of the paper cases and the verification report.

matplotlib's object interface (a ``Figure``, no pyplot): no GUI backend to choose, no global
figure state to close; PNGs at 120 dpi.
"""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure

DPI = 120


def axes(title, xlabel, ylabel, zlabel=None, size=(6, 4)):
    """(figure, axes): one titled and labelled axes, 3-D when ``zlabel`` is given."""
    fig = Figure(figsize=size)
    ax = fig.add_subplot(projection="3d") if zlabel else fig.add_subplot()
    ax.set_title(title)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if zlabel:
        ax.set_zlabel(zlabel)
    return fig, ax


def save(fig, path):
    """Tight layout, then the PNG at ``path`` (its directory made if missing)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
