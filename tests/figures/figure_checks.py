"""What a reader needs of every figure, measured on the drawn figure (Agg canvas).

* :func:`panels`: the titled panels, by their letter (``a)``) or ``extra:``;
* :func:`unlabelled_axes`: data axes without an x or y label, or without a unit;
* :func:`missing_from_legends`: labelled artists that no legend explains;
* :func:`duplicated_panels`: a panel tag (``a)``, ``b2)``) that titles two panels;
* :func:`solid_blocks`: panels where one colour fills a square that hides the data;
* :func:`legend_overlaps`: data a legend covers, found from display coordinates: each
  legend's ``get_window_extent()`` against every plotted vertex (lines densified, so a
  segment crossing a legend counts), marker and bar, after ``fig.canvas.draw()``.

The checks measure the figure as drawn: one that is drawn and unchanged since
(``fig.stale`` is false) is not drawn again. A draw with constrained layout costs 1-3 s
here, and a second one only moves the layout's converging iteration (up to 1.5 px, then
< 0.001 px): the first draw is the one ``savefig`` makes, the figure a reader gets.
"""

from __future__ import annotations

import re

import numpy as np
from matplotlib.collections import Collection
from matplotlib.lines import Line2D

UNIT = re.compile(r"\(([^()]*|\$[^$]*\$)\)\s*$")  # "... (N)", "... (N s/m)", "... (%)"


def data_axes(fig):
    """Axes that plot data (not colour bars)."""
    return [
        ax
        for ax in fig.axes
        if not hasattr(ax, "_colorbar")
        and ax.get_label() != "<colorbar>"
        and (ax.lines or ax.collections)
    ]


def panels(fig) -> dict[str, list[str]]:
    """``{"a": [titles...], ..., "extra": [titles...]}`` from the left titles of the axes
    (``a1)`` and ``a2)``, two panels of the paper's a), count as ``a``)."""
    out: dict[str, list[str]] = {}
    for ax in fig.axes:
        title = ax.get_title(loc="left")
        m = re.match(r"^([a-z])\d*\) ", title)
        if m:
            out.setdefault(m.group(1), []).append(title)
        elif title.startswith("extra:"):
            out.setdefault("extra", []).append(title)
        elif title:
            out.setdefault("", []).append(title)
    return out


def unlabelled_axes(fig) -> list[str]:
    """A line per data axes that lacks an x or y label, or a unit in it."""
    bad = []
    for ax in data_axes(fig):
        for which, label in (("x", ax.get_xlabel()), ("y", ax.get_ylabel())):
            if not label.strip():
                bad.append(f"{ax.get_title(loc='left')!r}: no {which} label")
            elif not UNIT.search(label):
                bad.append(f"{ax.get_title(loc='left')!r}: {which} label {label!r} has no unit")
    return bad


def _legends(fig):
    return [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None] + fig.legends


def missing_from_legends(fig) -> list[str]:
    """Labels of plotted artists that appear in no legend of the figure."""
    shown = {t.get_text() for leg in _legends(fig) for t in leg.get_texts()}
    missing = []
    for ax in fig.axes:
        for artist in [*ax.lines, *ax.collections, *ax.patches]:
            label = artist.get_label()
            if label and not label.startswith("_") and label not in shown:
                missing.append(label)
    return missing


def _densify(xy: np.ndarray, step_px: float = 2.0) -> np.ndarray:
    """Points along a polyline (display coordinates) at most ``step_px`` apart."""
    xy = xy[np.all(np.isfinite(xy), axis=1)]
    if len(xy) < 2:
        return xy
    seg = np.diff(xy, axis=0)
    n = np.maximum(1, np.ceil(np.hypot(*seg.T) / step_px).astype(int))
    n = np.minimum(n, 2000)  # a line across the whole figure: 2000 samples suffice
    # segment i contributes xy[i] + seg[i] * j / n[i] for j = 0 .. n[i] - 1 (one array
    # operation for all segments: a time series has tens of thousands of them)
    which = np.repeat(np.arange(len(n)), n)
    j = np.arange(which.size) - np.repeat(np.cumsum(n) - n, n)
    points = xy[:-1][which] + seg[which] * (j / n[which])[:, None]
    return np.vstack([points, xy[-1:]])


def _drawn_points(ax, artist) -> np.ndarray:
    """Display coordinates of what ``artist`` paints, clipped to the axes."""
    if not artist.get_visible():
        return np.empty((0, 2))
    if isinstance(artist, Line2D):
        xy = artist.get_xydata()
        if len(xy) == 0:
            return np.empty((0, 2))
        disp = artist.get_transform().transform(xy)
        pts = _densify(disp) if artist.get_linestyle() not in ("None", "none", "") else disp
    elif isinstance(artist, Collection):
        pieces = []
        offsets = artist.get_offsets()
        paths = artist.get_paths()
        if len(offsets) and not (len(offsets) == 1 and np.allclose(offsets, 0)):
            pieces.append(artist.get_offset_transform().transform(offsets))
        if paths and (len(offsets) <= 1 or len(paths) > 1):  # bars, lines, fills
            tr = artist.get_transform()
            for p in paths:
                v = tr.transform(p.vertices)
                if len(v):
                    lo, hi = v.min(axis=0), v.max(axis=0)  # a bar: its whole area
                    gx = np.linspace(lo[0], hi[0], max(2, int((hi[0] - lo[0]) / 3) + 1))
                    gy = np.linspace(lo[1], hi[1], max(2, int((hi[1] - lo[1]) / 3) + 1))
                    if len(gx) * len(gy) <= 40000:
                        pieces.append(np.array(np.meshgrid(gx, gy)).reshape(2, -1).T)
                    else:
                        pieces.append(_densify(v))
        pts = np.vstack(pieces) if pieces else np.empty((0, 2))
    else:
        return np.empty((0, 2))
    box = ax.get_window_extent()
    inside = (
        (pts[:, 0] >= box.x0)
        & (pts[:, 0] <= box.x1)
        & (pts[:, 1] >= box.y0)
        & (pts[:, 1] <= box.y1)
    )
    return pts[inside]


def _drawn(fig) -> None:
    """Draw ``fig`` on its canvas unless it is drawn and unchanged since (module doc)."""
    if fig.stale:
        fig.canvas.draw()


def legend_overlaps(fig) -> list[str]:
    """A line per (legend, artist) where the legend covers plotted data."""
    _drawn(fig)
    found = []
    for leg in _legends(fig):
        box = leg.get_window_extent()
        for ax in data_axes(fig):
            for artist in [*ax.lines, *ax.collections]:
                pts = _drawn_points(ax, artist)
                hit = (
                    (pts[:, 0] > box.x0)
                    & (pts[:, 0] < box.x1)
                    & (pts[:, 1] > box.y0)
                    & (pts[:, 1] < box.y1)
                )
                if hit.any():
                    title = ax.get_title(loc="left")
                    texts = [t.get_text() for t in leg.get_texts()][:2]
                    found.append(
                        f"legend {texts} covers {int(hit.sum())} point(s) of "
                        f"{artist.get_label() or type(artist).__name__!r} in {title!r}"
                    )
    return found


def duplicated_panels(fig) -> list[str]:
    """Panel tags (``a``, ``b2``) that title more than one axes of ``fig``."""
    tags = [
        m.group(1)
        for ax in fig.axes
        if (m := re.match(r"^([a-z]\d*)\) ", ax.get_title(loc="left")))
    ]
    return sorted({t for t in tags if tags.count(t) > 1})


#: A panel is "filled" when ink (pixels clearly off the background, whatever their
#: colour: antialiased lines crowded side by side blend into many shades) covers a
#: square whose side is more than this fraction of the panel's shorter side: a block
#: that big hides whatever structure the data have. Fig. 9 b) once drew ~300 tied K_I
#: bars side by side on the paper's grid, a block measured at 22 % of the panel's side
#: (4 % with the tied sets drawn as their ends);
#: a gain bar of one K_P step on the tests' 10-value grids is at most 8 %.
SOLID_LIMIT = 0.15  # (-)
#: A pixel is ink when it differs from the axes' background by more than this RGB
#: distance (0-441): pale tints (Fig. 15's feasible rectangle, 40 from white) are not.
INK = 60.0


def _largest_square(mask: np.ndarray) -> int:
    """Side (px) of the largest square of True in ``mask`` (summed-area table, bisection)."""
    area = np.zeros((mask.shape[0] + 1, mask.shape[1] + 1), dtype=np.int64)
    area[1:, 1:] = mask.cumsum(0).cumsum(1)

    def fits(s: int) -> bool:
        block = area[s:, s:] - area[:-s, s:] - area[s:, :-s] + area[:-s, :-s]
        return bool((block == s * s).any())

    lo, hi = 0, min(mask.shape)
    while lo < hi:
        mid = (lo + hi + 1) // 2
        lo, hi = (mid, hi) if fits(mid) else (lo, mid - 1)
    return lo


def solid_blocks(fig, limit: float = SOLID_LIMIT) -> list[str]:
    """A line per data axes in which ink fills a square larger than ``limit`` of the
    panel's shorter side (module doc)."""
    _drawn(fig)
    image = np.asarray(fig.canvas.buffer_rgba())[:, :, :3].astype(float)
    height = image.shape[0]
    found = []
    for ax in data_axes(fig):
        box = ax.get_window_extent()
        y0, y1 = int(height - box.y1) + 3, int(height - box.y0) - 3  # inside the spines
        x0, x1 = int(box.x0) + 3, int(box.x1) - 3
        crop = image[max(y0, 0) : y1, max(x0, 0) : x1]
        if crop.size == 0:
            continue
        background = np.asarray(ax.get_facecolor()[:3]) * 255
        ink = np.linalg.norm(crop - background, axis=2) > INK
        share = _largest_square(ink) / min(crop.shape[:2])
        if share > limit:
            found.append(
                f"{ax.get_title(loc='left')!r}: ink fills a square {100 * share:.0f} % of "
                f"the panel's side (limit {100 * limit:g} %)"
            )
    return found
