"""One front in two models: the exact 1-D front of the paper's grid with the MuJoCo
gripper's front on the same grid, or on a sample of it, drawn over it (the main job's
figure), and maps over the gains of how far MuJoCo's MNF and TSD lie from the exact
model's. When MuJoCo ran the whole grid the figure says so and shows the 1-D front
once; only a true sample gets a 1-D front of its own (the pairs MuJoCo ran).

The two models agree to a fraction of a per cent, so their fronts coincide on the
page: each is drawn as a line, and a few gain pairs on both fronts are marked, the
1-D model's as large open circles under MuJoCo's small crosses, so that each circle
visibly holds its cross. The maps show every gain pair (44,681 on the paper's grid),
which a scatter would pile into one block of colour.
"""

from __future__ import annotations

import numpy as np

from slipmj.core.pareto import distinct_points, pareto_front, quantize
from slipmj.figures.canvas import caption, legend_outside, new_mosaic, panel_title
from slipmj.figures.runs import KI_LABEL, KP_LABEL, MNF_LABEL, TSD_LABEL, draw_front

#: At most this many gain pairs are marked on the fronts (a marker per distinct point
#: of a 1,400-point front would draw a band, not markers).
MARKED_PAIRS = 30
#: Marker sizes (points): the 1-D model's open circle holds MuJoCo's cross.
CIRCLE_MS, CROSS_MS = 11.0, 5.0
#: The maps' colour map: diverging, white where MuJoCo equals the exact model.
DIFF_CMAP = "RdBu_r"
#: Colour of a map cell with no value (no gain pair there, or a run without one).
NO_VALUE = "0.8"
DIFF_LABEL = "MuJoCo / 1-D model - 1 (%)"


def _front(result):
    return pareto_front(np.column_stack([result.mnf, result.tsd]))


def _count(result, front) -> str:
    n = distinct_points(np.column_stack([result.mnf, result.tsd]), front)
    return f"{n:,} distinct points, {front.size:,} gain pairs"


def is_whole_grid(exact, sample) -> bool:
    """True when ``sample`` holds every gain pair of ``exact`` (MuJoCo ran the grid)."""
    if sample.n != exact.n:
        return False
    pairs = {(float(a), float(b)) for a, b in zip(exact.kp, exact.ki)}
    return pairs == {(float(a), float(b)) for a, b in zip(sample.kp, sample.ki)}


def marked_rows(result, rows, most: int = MARKED_PAIRS) -> np.ndarray:
    """Up to ``most`` of ``rows``, one per distinct (MNF, TSD) of ``result``, spread
    evenly in log TSD along the front (the rows to mark), by increasing TSD."""
    rows = np.asarray(rows, dtype=int)
    rows = rows[np.isfinite(result.tsd[rows]) & (result.tsd[rows] > 0)]
    if rows.size == 0:
        return rows
    points = quantize(np.column_stack([result.mnf[rows], result.tsd[rows]]))
    _, first = np.unique(points, axis=0, return_index=True)
    rows = rows[first]
    rows = rows[np.argsort(result.tsd[rows], kind="stable")]
    if rows.size <= most:
        return rows
    log_tsd = np.log(result.tsd[rows])
    targets = np.linspace(log_tsd[0], log_tsd[-1], most)
    nearest = np.abs(log_tsd[None, :] - targets[:, None]).argmin(axis=1)
    return rows[np.unique(nearest)]


def difference_map(exact_sample, mujoco_sample, key: str):
    """``(kp, ki, pct)``: the sample's K_P and K_I values (increasing) and, on that grid,
    ``pct[j, i] = 100 (MuJoCo / 1-D - 1)`` of metric ``key`` at ``(kp[i], ki[j])`` (rows
    by K_I, as the map draws them; NaN where no gain pair of the sample lies, or where
    either model has no finite value)."""
    kp_values, kp_at = np.unique(exact_sample.kp, return_inverse=True)
    ki_values, ki_at = np.unique(exact_sample.ki, return_inverse=True)
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = 100 * (getattr(mujoco_sample, key) / getattr(exact_sample, key) - 1)
    pct = np.full((ki_values.size, kp_values.size), np.nan)
    pct[ki_at, kp_at] = np.where(np.isfinite(rel), rel, np.nan)
    return kp_values, ki_values, pct


def _edges(values) -> tuple[float, float]:
    """The outer edges of cells centred on the (increasing, evenly spaced) ``values``."""
    if values.size == 1:
        return float(values[0]) - 0.5, float(values[0]) + 0.5
    return (
        float(values[0] - (values[1] - values[0]) / 2),
        float(values[-1] + (values[-1] - values[-2]) / 2),
    )


def _draw_map(fig, ax, exact_sample, mujoco_sample, key: str, whole: bool) -> None:
    """One metric's :func:`difference_map`, white where the models agree, with a colour
    bar symmetric about 0 reaching the worst pair."""
    from matplotlib import colormaps

    kp, ki, pct = difference_map(exact_sample, mujoco_sample, key)
    ok = np.isfinite(pct)
    if ok.any():
        worst = np.unravel_index(np.argmax(np.where(ok, np.abs(pct), -1.0)), pct.shape)
        span = float(abs(pct[worst]))
        stats = (
            f"median |diff| {np.median(np.abs(pct[ok])):.2f} %, worst {pct[worst]:+.2f} % "
            f"at K_P {kp[worst[1]]:g}, K_I {ki[worst[0]]:g}"
        )
    else:
        span, stats = 0.0, "no gain pair with a value"
    no_value = int(ok.size - ok.sum())
    if no_value:
        stats += f"; {no_value:,} cells without a value (grey)"
    image = ax.imshow(
        np.ma.masked_invalid(pct),
        origin="lower",
        aspect="auto",
        interpolation="nearest",
        extent=(*_edges(kp), *_edges(ki)),
        cmap=colormaps[DIFF_CMAP].with_extremes(bad=NO_VALUE),
        vmin=-(span or 1e-9),  # all equal: white, on a scale that still reads
        vmax=span or 1e-9,
    )
    fig.colorbar(image, ax=ax, label=DIFF_LABEL)
    ax.set_xlabel(KP_LABEL)
    ax.set_ylabel(KI_LABEL)
    panel_title(
        ax,
        None,
        f"{key.upper()}, each {'' if whole else 'sampled '}gain pair: MuJoCo against "
        f"the exact model\n{stats}",
    )


def build_models_front(exact, exact_sample, mujoco_sample, *, title: str = "", note: str = ""):
    """a) the fronts; extra) maps over the gains of MuJoCo against the 1-D model's MNF
    and TSD, pair by pair, on the sample.

    Args:
      exact: the 1-D RunResult on the whole grid.
      exact_sample, mujoco_sample: RunResults of the same gain pairs (the sample), in
        the same order, from the 1-D model and from MuJoCo.
      title, note: the figure's title and caption.
    """
    if not (
        np.array_equal(exact_sample.kp, mujoco_sample.kp)
        and np.array_equal(exact_sample.ki, mujoco_sample.ki)
    ):
        raise ValueError("the sample's 1-D and MuJoCo results must hold the same gain pairs")
    fig, ax = new_mosaic([["a", "mnf"], ["a", "tsd"]], figsize=(14, 7.2), width_ratios=[1.15, 1])
    ax_a = ax["a"]
    who = exact.controller.label
    whole = is_whole_grid(exact, exact_sample)
    ran = "the same grid" if whole else "sample"
    ax_a.scatter(
        mujoco_sample.tsd,
        mujoco_sample.mnf,
        s=10,
        color="0.75",
        lw=0,
        zorder=1,
        label=f"MuJoCo: all {mujoco_sample.n:,} {'' if whole else 'sampled '}gain pairs",
    )
    fe, fm = _front(exact_sample), _front(mujoco_sample)
    grid_name = f"1-D model, paper grid ({exact.n:,} gain pairs):\n"
    if whole:  # one 1-D front: the sample's would be the same front listed twice
        draw_front(ax_a, exact, _front(exact), colour="C0", marker="", lw=3.5, name=grid_name)
    else:
        draw_front(
            ax_a,
            exact,
            _front(exact),
            colour="C0",
            marker="",
            lw=3.5,
            alpha=0.35,
            name=grid_name,
        )
        draw_front(
            ax_a, exact_sample, fe, colour="C0", marker="", lw=1.5, name="1-D model, sample:"
        )
    same = set(fe.tolist()) == set(fm.tolist())
    draw_front(
        ax_a,
        mujoco_sample,
        fm,
        colour="C3",
        marker="",
        ls="--",
        lw=1.2,
        name=f"MuJoCo gripper, {ran} ({'the same' if same else 'not the same'} gain "
        "pairs as the 1-D model's):\n",
    )
    both = np.intersect1d(fe, fm)
    marks = marked_rows(exact_sample, both if both.size else fe)
    on = "on both fronts" if both.size else "on the 1-D model's front"
    ax_a.plot(
        exact_sample.tsd[marks],
        exact_sample.mnf[marks],
        "o",
        ms=CIRCLE_MS,
        mew=1.5,
        mfc="none",
        color="C0",
        zorder=3,
        label=f"1-D model at {marks.size} gain pairs {on} (evenly spaced in TSD)",
    )
    ax_a.plot(
        mujoco_sample.tsd[marks],
        mujoco_sample.mnf[marks],
        "x",
        ms=CROSS_MS,
        mew=1.5,
        color="C3",
        zorder=4,
        label="MuJoCo at the same gain pairs",
    )
    ax_a.set_xscale("log")
    ax_a.set_xlabel(TSD_LABEL)
    ax_a.set_ylabel(MNF_LABEL)
    ax_a.grid(alpha=0.3, which="both")
    panel_title(ax_a, "a", f"{who}: MNF and TSD, the two models")
    legend_outside(ax_a, where="below", ncols=1)

    for key in ("mnf", "tsd"):
        _draw_map(fig, ax[key], exact_sample, mujoco_sample, key, whole)
    if title:
        fig.suptitle(title)
    if note:
        caption(fig, note)
    return fig
