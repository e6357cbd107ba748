"""Making and saving figures without pyplot, and the layout rules every figure follows.

Figures are ``matplotlib.figure.Figure`` objects drawn on the Agg canvas directly, so
slipmj never touches pyplot's global state or the user's matplotlib backend (nothing
happens at import), and a figure is freed when it goes out of scope.

Layout rules (``tests/figures`` checks them on every figure):

* constrained layout, so a legend placed outside its axes gets room instead of
  landing on data (:func:`legend_outside`);
* panels are titled with the paper's letter (:func:`panel_title`); panels the paper
  does not have say ``extra:`` instead of a letter;
* a caption under the figure states what the reader needs and the paper does not say
  (:func:`caption`).

Every figure gets the Agg canvas when it is made, so it can be laid out and measured
(``fig.canvas.draw()``) without pyplot.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import matplotlib
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.transforms import offset_copy

from slipmj.atomic import atomic_path
from slipmj.errors import InputError

#: Prefix of the title of a panel the paper does not have.
EXTRA = "extra:"
#: A legend under its axes starts this far below the axes' bottom edge (points): below
#: the tick labels and the x label at the default font sizes.
BELOW_PT = 34


def new_figure(nrows: int = 1, ncols: int = 1, *, figsize, **subplot_kw):
    """A Figure (constrained layout) and its axes, as ``plt.subplots`` would return them."""
    fig = _figure(figsize)
    axes = fig.subplots(nrows, ncols, **subplot_kw)
    return fig, axes


def new_mosaic(mosaic, *, figsize, **kw):
    """A Figure (constrained layout) and its named axes, as ``plt.subplot_mosaic``."""
    fig = _figure(figsize)
    return fig, fig.subplot_mosaic(mosaic, **kw)


def _figure(figsize) -> Figure:
    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)  # attaches itself as fig.canvas
    return fig


def colours() -> list[str]:
    """The colour cycle of the current matplotlib style."""
    return matplotlib.rcParams["axes.prop_cycle"].by_key()["color"]


def panel_title(ax, letter: str | None, text: str, **kw) -> None:
    """``a) text`` for a panel of the paper, ``extra: text`` when ``letter`` is None, and
    ``text`` alone when it is "" (the paper's figure has one unlettered panel)."""
    head = EXTRA + " " if letter is None else f"{letter}) " if letter else ""
    ax.set_title(f"{head}{text}", loc="left", fontsize=kw.pop("fontsize", 10), **kw)


def legend_outside(ax, *, where: str = "right", **kw):
    """The legend of ``ax`` beside it (``right``) or under it (``below``), off the data.

    Constrained layout makes room for it, so it covers neither these data nor a
    neighbouring panel's.
    """
    kw.setdefault("fontsize", 8)
    kw.setdefault("frameon", False)
    if where == "right":
        return ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0, **kw)
    if where == "below":
        kw.setdefault("ncols", 2)
        # a fixed distance under the axes, clear of its tick labels and x label
        under = offset_copy(ax.transAxes, fig=ax.figure, y=-BELOW_PT, units="points")
        return ax.legend(
            loc="upper center",
            bbox_to_anchor=(0.5, 0.0),
            bbox_transform=under,
            borderaxespad=0,
            **kw,
        )
    raise ValueError(f"where: expected 'right' or 'below', got {where!r}")


def caption(fig: Figure, text: str, *, width: int | None = None) -> None:
    """``text`` in small type under the panels, wrapped to the figure's width.

    It is the figure's supxlabel, for which constrained layout makes room below every
    panel and axes legend (a figure legend ``outside lower center`` would collide with
    it, so slipmj's legends belong to axes).
    """
    if width is None:
        width = int(fig.get_figwidth() * 15)  # ~characters per line at 8 pt
    lines = [wrap_keeping_math(p, width) for p in text.split("\n")]
    fig.supxlabel("\n".join(lines), fontsize=8, ha="left", x=0.01, color="0.25")


#: Stands for a space inside ``$...$`` while a caption is wrapped (never in a caption).
_MATH_SPACE = "\x00"


def wrap_keeping_math(text: str, width: int) -> str:
    """``text`` wrapped to ``width`` characters, never inside a ``$...$`` formula:
    matplotlib lays out mathtext line by line, so a formula cut in two shows both halves
    as raw TeX with their dollar signs."""
    parts = text.split("$")
    for k in range(1, len(parts), 2):  # the odd parts lie between dollar signs
        if k < len(parts) - 1:  # a closed formula
            parts[k] = parts[k].replace(" ", _MATH_SPACE)
    return textwrap.fill("$".join(parts), width).replace(_MATH_SPACE, " ")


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
        raise InputError(
            f"{path}: cannot draw a .{suffix} file (expected "
            f"{', '.join('.' + f for f in sorted(formats))}, or no suffix for PNG)"
        )
    return suffix


def save_figure(fig: Figure, path, *, dpi: int = 120) -> Path:
    """Writes ``fig`` to ``path`` atomically (temporary file, then rename), in the format
    of its suffix (:func:`image_format`: PNG without one)."""
    fmt = image_format(path)
    # A PNG carries its title and caption as text chunks, so a report can caption it
    # with the figure's own words (slipmj.analysis.report) without a file beside it.
    metadata = describe(fig) if fmt == "png" else None
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, bbox_inches="tight", format=fmt, metadata=metadata)
    return Path(path)


def describe(fig: Figure) -> dict[str, str]:
    """``{"Title": ..., "Description": ...}``: the figure's title and caption as plain text
    (the PNG text chunks :func:`save_figure` writes); empty ones left out."""
    from slipmj.figures.captions import plain

    label = getattr(fig, "_supxlabel", None)  # the caption (:func:`caption`); no getter
    text = {
        "Title": fig.get_suptitle(),
        "Description": " ".join(label.get_text().split()) if label is not None else "",
    }
    return {k: plain(v) for k, v in text.items() if v}
