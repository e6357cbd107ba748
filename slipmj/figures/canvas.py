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
from slipmj.errors import InputError


def new_figure(nrows: int = 1, ncols: int = 1, *, figsize, **subplot_kw):
    """A Figure and its axes, as ``plt.subplots`` would return them."""
    fig = Figure(figsize=figsize)
    axes = fig.subplots(nrows, ncols, **subplot_kw)
    return fig, axes


def colours() -> list[str]:
    """The colour cycle of the current matplotlib style."""
    return matplotlib.rcParams["axes.prop_cycle"].by_key()["color"]


def image_format(path) -> str:
    """The image format ``path`` asks for by its suffix ("png" without one).

    Raises:
      InputError: a suffix matplotlib cannot write (checked before anything is drawn).
    """
    suffix = Path(path).suffix.lower().lstrip(".")
    if not suffix:
        return "png"
    formats = Figure().canvas.get_supported_filetypes()
    if suffix not in formats:
        raise InputError(f"{path}: cannot draw a .{suffix} file (expected "
                         f"{', '.join('.' + f for f in sorted(formats))}, or no suffix for PNG)")
    return suffix


def save_figure(fig: Figure, path, *, dpi: int = 120) -> Path:
    """Writes ``fig`` to ``path`` atomically (temporary file, then rename), in the format
    of its suffix (:func:`image_format`: PNG without one)."""
    fmt = image_format(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, bbox_inches="tight", format=fmt)
    return Path(path)
