"""Making and saving figures without pyplot.

Figures are ``matplotlib.figure.Figure`` objects drawn on the Agg canvas directly, so
slipmj never touches pyplot's global state or the user's matplotlib backend (nothing
happens at import), and a figure is freed when it goes out of scope.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib
from matplotlib.figure import Figure

from slipmj.atomic import atomic_path


def new_figure(nrows: int = 1, ncols: int = 1, *, figsize, **subplot_kw):
    """A Figure and its axes, as ``plt.subplots`` would return them."""
    fig = Figure(figsize=figsize)
    axes = fig.subplots(nrows, ncols, **subplot_kw)
    return fig, axes


def colours() -> list[str]:
    """The colour cycle of the current matplotlib style."""
    return matplotlib.rcParams["axes.prop_cycle"].by_key()["color"]


def save_figure(fig: Figure, path, *, dpi: int = 120) -> Path:
    """Writes ``fig`` as PNG to ``path`` atomically (temporary file, then rename)."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, bbox_inches="tight", format="png")
    return Path(path)
