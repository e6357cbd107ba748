"""Pareto-optimal gains drawn as what they are: sets of K_I that give the same run.

Most MPI gain pairs on a front tie: when the PI output peaks at t = 0, MPI holds
K_P v0 whatever K_I is, so a whole range of K_I gives one and the same (MNF, TSD). A
scatter of such pairs is a solid block in which whichever set is drawn last hides the
others. Here a front is cut into *tied sets* (the pairs with the same MNF and TSD)
and each set into intervals of K_I that are contiguous on the sweep's K_I grid; an
interval is drawn as one bar. A pair that ties with no other is a bar one grid step
long.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.collections import PolyCollection

from slipmj.core.pareto import quantize

#: Width of an interval bar as a fraction of the K_P step.
BAR_FILL = 0.75  # (-)


@dataclass(frozen=True)
class Intervals:
    """Bars of one front: ``kp[j]`` with K_I from ``ki_lo[j]`` to ``ki_hi[j]`` (inclusive,
    grid values), ``count[j]`` gain pairs, all giving ``mnf[j]`` (N) and ``tsd[j]`` (m).
    ``ki_step`` is the K_I grid's step (N/m), NaN for a single K_I."""

    kp: np.ndarray
    ki_lo: np.ndarray
    ki_hi: np.ndarray
    count: np.ndarray
    mnf: np.ndarray
    tsd: np.ndarray
    ki_step: float

    @property
    def n(self) -> int:
        return self.kp.size


def intervals(result, front) -> Intervals:
    """The K_I intervals of the Pareto-optimal pairs ``front`` of ``result`` (see module doc)."""
    front = np.asarray(front, dtype=int)
    grid = np.unique(result.ki)  # the sweep's K_I values: contiguity is judged on them
    step = float(np.min(np.diff(grid))) if grid.size > 1 else float("nan")
    kp, ki = result.kp[front], result.ki[front]
    pos = np.searchsorted(grid, ki)  # index of each K_I on the grid
    run = quantize(np.column_stack([result.mnf[front], result.tsd[front]]))
    # sort by (MNF, TSD, K_P, K_I position): a tied set's pairs of one K_P become adjacent
    order = np.lexsort((pos, kp, run[:, 1], run[:, 0]))
    kp, pos, run = kp[order], pos[order], run[order]
    same = np.zeros(order.size, dtype=bool)
    same[1:] = (run[1:] == run[:-1]).all(axis=1) & (kp[1:] == kp[:-1]) & (pos[1:] == pos[:-1] + 1)
    start = np.flatnonzero(~same)
    stop = np.append(start[1:], order.size) - 1
    rows = front[order]
    return Intervals(
        kp=kp[start],
        ki_lo=grid[pos[start]],
        ki_hi=grid[pos[stop]],
        count=stop - start + 1,
        mnf=result.mnf[rows[start]],
        tsd=result.tsd[rows[start]],
        ki_step=step,
    )


def _rectangles(iv: Intervals, kp_step: float) -> np.ndarray:
    # Each bar covers BAR_FILL of its grid cells in both directions: BAR_FILL of a K_P
    # step across, so neighbouring K_P stay apart, and from BAR_FILL of half a K_I step
    # below its first K_I to as far above its last, so that two bars of one K_P (two
    # tied sets, or two pairs that tie with none) stay apart too instead of merging
    # into one block that reads as one set.
    half_i = 0.5 * BAR_FILL * (iv.ki_step if np.isfinite(iv.ki_step) else 1.0)
    half_p = 0.5 * BAR_FILL * kp_step
    x0, x1 = iv.kp - half_p, iv.kp + half_p
    y0, y1 = iv.ki_lo - half_i, iv.ki_hi + half_i
    return np.stack([np.column_stack(c) for c in ((x0, y0), (x1, y0), (x1, y1), (x0, y1))], axis=1)


def draw_bars(
    ax, iv: Intervals, kp_step: float, *, colour=None, cmap="viridis", norm=None, label=None
) -> PolyCollection:
    """The intervals of ``iv`` as bars in the K_P-K_I plane (``kp_step``: the sweep's K_P
    step, N s/m). Coloured by MNF (``cmap``, ``norm``) unless ``colour`` is given."""
    # The stubs ask for a Sequence of polygons; an (n, 4, 2) array is what matplotlib documents.
    verts = _rectangles(iv, kp_step)
    bars = PolyCollection(verts, linewidths=0, antialiased=False, label=label)  # type: ignore[arg-type]
    single = iv.count == 1  # a bar one grid step tall is too thin to see: mark it too
    if colour is None:
        bars.set_array(iv.mnf)
        bars.set_cmap(cmap)
        if norm is not None:
            bars.set_norm(norm)
        ax.scatter(
            iv.kp[single],
            iv.ki_lo[single],
            c=iv.mnf[single],
            cmap=cmap,
            norm=norm,
            marker="s",
            s=5,
            lw=0,
        )
    else:
        bars.set_facecolor(colour)
        ax.scatter(iv.kp[single], iv.ki_lo[single], color=colour, marker="s", s=5, lw=0)
    ax.add_collection(bars)
    return bars


def grid_step(values) -> float:
    """The smallest spacing of a sweep axis' values (1.0 for a single value)."""
    values = np.unique(values)
    return float(np.min(np.diff(values))) if values.size > 1 else 1.0


def envelope(iv: Intervals) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per K_P of the front: the smallest and largest Pareto-optimal K_I."""
    kps = np.unique(iv.kp)
    lo = np.array([iv.ki_lo[iv.kp == k].min() for k in kps])
    hi = np.array([iv.ki_hi[iv.kp == k].max() for k in kps])
    return kps, lo, hi


def shared_fraction(a, b) -> float:
    """|A n B| / |A u B| of two sets of gain pairs (``(n, 2)`` arrays), 1 = identical."""
    sa = {tuple(p) for p in np.asarray(a).tolist()}
    sb = {tuple(p) for p in np.asarray(b).tolist()}
    union = sa | sb
    return len(sa & sb) / len(union) if union else 1.0


def pairs(result, front) -> np.ndarray:
    """The (K_P, K_I) pairs ``front`` of ``result``, ``(n, 2)``."""
    return np.column_stack([result.kp[front], result.ki[front]])
