"""Time responses (paper Figs. 3, 4, 7) and the MNF/TSD cloud of a sweep with its front.

Plotting only reads :class:`~slipmj.core.results.RunResult` objects; nothing here
simulates.

A time response is shown until every run in it has *settled*: stopped, or, for a run
that slips on for ever (over-damped PI), once the slip is within
:data:`SETTLED_FRACTION` of its TSD; or to the run's end if it never gets there. Every
panel of one figure shares that time range, and each stop instant is marked.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.lines import Line2D

from slipmj.core.pareto import distinct_points, quantize
from slipmj.core.results import RunResult
from slipmj.figures.canvas import caption, legend_outside, new_figure, panel_title, save_figure
from slipmj.figures.canvas import colours as colour_cycle

#: A run that never stops counts as settled once its slip is within this fraction of TSD.
SETTLED_FRACTION = 0.005  # (-)
#: Shown past the last settling time, as a fraction of it, so the flat end is visible.
MARGIN = 0.1  # (-)

TSD_LABEL = "total slip distance TSD (m)"
MNF_LABEL = "maximum normal force MNF (N)"
TIME_LABEL = "time $t$ (s)"
KP_LABEL = "$K_P$ (N s/m)"
KI_LABEL = "$K_I$ (N/m)"
SERIES = (
    ("velocity", "slip velocity $v$ (m/s)", "slip velocity"),
    ("slip", r"slip distance $\delta$ (m)", "slip distance"),
    ("normal_force", "normal force $f_n$ (N)", "normal force"),
)


def gain_label(result: RunResult, i: int) -> str:
    return f"$K_P$ = {result.kp[i]:g} N s/m, $K_I$ = {result.ki[i]:g} N/m"


def settle_time(result: RunResult, i: int, fraction: float = SETTLED_FRACTION) -> float:
    """When run ``i`` has settled (see the module doc), s; NaN if not by its end."""
    if np.isfinite(result.stop_time[i]):
        return float(result.stop_time[i])
    assert result.slip is not None and result.t is not None, "settle_time needs a recorded run"
    slip, tsd = result.slip[i], result.tsd[i]
    if not np.isfinite(tsd) or tsd <= 0:
        return float("nan")
    # The slip of a run with v >= 0 only grows, so the first sample within the band is
    # where it stays; the last sample (the end) always is, hence the check below.
    k = int(np.argmax(tsd - slip <= fraction * tsd))
    return float(result.t[k]) if k < result.t.size - 1 else float("nan")


def shown_until(results) -> float:
    """The time range (s) that shows every run of ``results`` settled (module doc)."""
    end = max(r.duration for r in results)
    times = [settle_time(r, i) for r in results for i in range(r.n)]
    if any(math.isnan(t) for t in times):
        return end
    t = (1.0 + MARGIN) * max(times)
    step = 10 ** math.floor(math.log10(t)) / 2  # round up to a half decade step: 0.5, 1, ...
    return min(end, math.ceil(t / step) * step)


def describe_run(result: RunResult, i: int) -> str:
    """``stops at 0.914 s`` or ``never stops (slip within 0.5 % of TSD at 5.2 s)``."""
    stop = result.stop_time[i]
    if np.isfinite(stop):
        return f"stops at {stop:.3g} s"
    settled = settle_time(result, i)
    return (
        f"never stops (slip within {100 * SETTLED_FRACTION:g} % of TSD at {settled:.2g} s)"
        if np.isfinite(settled)
        else "still slipping at the end"
    )


def draw_time_response(panels, entries, t_show: float, *, letters=True, who: str = ""):
    """Draws v, slip distance, f_n over time and the (TSD, MNF) points into ``panels``.

    Args:
      panels: four axes: velocity, slip, normal force, MNF/TSD points.
      entries: ``(result, linestyle, marker, tag)`` per result; colour = gain pair (its
        index), so the same gains have the same colour in every panel and column.
      t_show: time range of the three time panels, s.
      letters: title the panels a)-d) (the paper's panels); False marks them extra.
      who: what these panels show (e.g. "MPI"), put in each title.
    Returns one ``(line, tag, gains, description)`` per curve, for a legend.
    """
    colours = colour_cycle()
    ax_v, ax_x, ax_f, ax_p = panels
    curves = []
    for result, ls, marker, tag in entries:
        if result.t is None:
            raise ValueError(f"{tag}: the result holds no time series (record=True)")
        for i in range(result.n):
            c = colours[i % len(colours)]
            for ax, (key, _, _) in zip((ax_v, ax_x, ax_f), SERIES):
                (line,) = ax.plot(result.t, getattr(result, key)[i], ls=ls, color=c, lw=1.4)
                if key == "velocity":
                    curves.append((line, tag, gain_label(result, i), describe_run(result, i)))
            stop = result.stop_time[i]
            if np.isfinite(stop):  # the stop instant: where v reaches 0 for good
                ax_v.plot([stop], [0.0], marker="v", color=c, ms=7, mec="k", mew=0.5)
                ax_x.plot([stop], [result.tsd[i]], marker="v", color=c, ms=7, mec="k", mew=0.5)
            ax_p.plot(
                result.tsd[i],
                result.mnf[i],
                marker=marker,
                color=c,
                ms=8,
                mfc=c if ls == "-" else "none",
                ls="none",
            )
    suffix = f" ({who})" if who else ""
    for k, (ax, (_, ylabel, name)) in enumerate(zip((ax_v, ax_x, ax_f), SERIES)):
        ax.set_xlabel(TIME_LABEL)
        ax.set_ylabel(ylabel)
        ax.set_xlim(0, t_show)
        ax.grid(alpha=0.3)
        panel_title(ax, "abc"[k] if letters else None, name + suffix)
    ax_p.set_xlabel(TSD_LABEL)
    ax_p.set_ylabel(MNF_LABEL)
    ax_p.grid(alpha=0.3)
    ax_p.margins(0.15)
    _readable_limits(ax_p)
    panel_title(ax_p, "d" if letters else None, "MNF and TSD" + suffix)
    return curves


#: Panel d spans at least this fraction of its values on each side: two models that
#: agree to 1e-7 otherwise get an axis in offset notation ("1e-7+1.1933e-1").
MIN_SPAN = 0.02  # (-)


def _readable_limits(ax) -> None:
    """Plain tick labels on the MNF/TSD panel: no offset, at least MIN_SPAN around."""
    for get, put in ((ax.get_xlim, ax.set_xlim), (ax.get_ylim, ax.set_ylim)):
        lo, hi = get()
        mid = 0.5 * (lo + hi)
        half = max(0.5 * (hi - lo), MIN_SPAN * abs(mid))
        if half > 0:
            put(mid - half, mid + half)
    ax.ticklabel_format(axis="both", style="plain", useOffset=False)


def point_handles(entries) -> tuple[list, list[str]]:
    """Legend handles for panel d's markers, one per ``(result, ls, marker, tag)``."""
    handles, texts = [], []
    for _, ls, marker, tag in entries:
        h = Line2D([], [], ls="none", marker=marker, color="0.4", ms=7)
        if ls != "-":
            h.set_markerfacecolor("none")
        handles.append(h)
        texts.append(f"{tag + ': ' if tag else ''}MNF and TSD (d), colour: its gains")
    return handles, texts


def legend_entries(curves, *, by_gains: bool):
    """Legend handles and texts: one per curve, or (``by_gains``) one per gain pair that
    says what each tag's run does, e.g. ``K_P = 10, K_I = 30: MPI stops at ...; PI ...``."""
    if not by_gains:
        return (
            [c[0] for c in curves],
            [f"{tag + ': ' if tag else ''}{gains}: {text}" for _, tag, gains, text in curves],
        )
    merged: dict[str, list] = {}
    for line, tag, gains, text in curves:
        merged.setdefault(gains, [line, []])[1].append(f"{tag} {text}" if tag else text)
    return (
        [m[0] for m in merged.values()],
        [f"{gains}:  " + ";  ".join(texts) for gains, (_, texts) in merged.items()],
    )


def stop_marker_handle(ax):
    """A legend handle explaining the stop-instant marker."""
    (line,) = ax.plot([], [], ls="none", marker="v", color="0.5", mec="k", mew=0.5, ms=7)
    return line, "stop instant (v = 0 for good)"


def same_limits(axes, *, x: bool = True, y: bool = True):
    """One x and/or y range for ``axes`` (the union of theirs), so they compare."""
    axes = list(axes)
    for use, get, put in ((x, "get_xlim", "set_xlim"), (y, "get_ylim", "set_ylim")):
        if not use or len(axes) < 2:
            continue
        lims = [getattr(a, get)() for a in axes]
        lo, hi = min(lo for lo, _ in lims), max(hi for _, hi in lims)
        for a in axes:
            getattr(a, put)(lo, hi)


def plot_time_response(runs, path, *, title: str = "", note: str = "") -> Path:
    """:func:`build_time_plot` written to ``path``."""
    return save_figure(build_time_plot(runs, title=title, note=note), path)


def build_time_plot(runs, *, title: str = "", note: str = ""):
    """Slip velocity, slip distance, normal force over time, and MNF vs TSD (one figure).

    Args:
      runs: list of ``(label, RunResult)``; every simulation of every result with
        recorded time series becomes one curve. The label (e.g. "1-D", "MuJoCo")
        picks the line style, the gains pick the colour.
      title: the figure's title; note: added to its caption (the run's settings).
    """
    fig, axes = new_figure(2, 2, figsize=(11, 8))
    styles, markers = ["-", "--", ":", "-."], ["o", "s", "^", "D"]
    entries = [(r, styles[k % 4], markers[k % 4], label) for k, (label, r) in enumerate(runs)]
    t_show = shown_until([r for _, r in runs])
    curves = draw_time_response(axes.ravel(), entries, t_show)
    handles, texts = legend_entries(curves, by_gains=False)
    marker, marker_text = stop_marker_handle(axes[0, 0])
    points, point_texts = point_handles(entries)
    legend_outside(
        axes[1, 1],
        where="below",
        handles=handles + [marker] + points,
        labels=texts + [marker_text] + point_texts,
        ncols=1,
    )
    if title:
        fig.suptitle(title)
    caption(
        fig,
        f"Shown until every run has stopped or its slip is within "
        f"{100 * SETTLED_FRACTION:g} % of its TSD." + (f" {note}" if note else ""),
    )
    return fig


def plot_sweep(
    ax,
    result: RunResult,
    front,
    *,
    colour="C3",
    name: str = "",
    cloud: bool = True,
    ls="-",
    marker="o",
) -> None:
    """All (TSD, MNF) points of a sweep (grey) and its Pareto front (a line through its
    distinct points), on log TSD axes."""
    points = np.column_stack([result.mnf, result.tsd])
    if cloud:
        ax.scatter(
            result.tsd,
            result.mnf,
            s=3,
            color="0.7",
            lw=0,
            rasterized=True,
            label=f"{name + ': ' if name else ''}all {result.n:,} gain pairs",
        )
    draw_front(ax, result, front, colour=colour, name=name, points=points, ls=ls, marker=marker)
    ax.set_xlabel(TSD_LABEL)
    ax.set_ylabel(MNF_LABEL)
    ax.set_xscale("log")
    ax.grid(alpha=0.3, which="both")


def front_curve(result: RunResult, front) -> tuple[np.ndarray, np.ndarray]:
    """The distinct (TSD, MNF) points of a front, by increasing MNF (m, N)."""
    points = np.column_stack([result.mnf, result.tsd])
    front = np.asarray(front, dtype=int)
    # one point per distinct run: a tied set drawn 5,000 times would look like one
    _, first = np.unique(quantize(points[front]), axis=0, return_index=True)
    idx = front[np.sort(first)]
    idx = idx[np.argsort(result.mnf[idx], kind="stable")]
    return result.tsd[idx], result.mnf[idx]


def draw_front(
    ax,
    result: RunResult,
    front,
    *,
    colour,
    name: str = "",
    ls="-",
    marker="o",
    points=None,
    lw: float = 1.2,
    ms: float = 2.5,
    alpha: float = 1.0,
):
    """The front through its distinct (TSD, MNF) points; the label counts both."""
    if points is None:
        points = np.column_stack([result.mnf, result.tsd])
    n_distinct = distinct_points(points, front)
    tsd, mnf = front_curve(result, front)
    head = name + ("" if not name or name.endswith("\n") else " ")  # "\n": two lines
    label = f"{head}Pareto-optimal front: {n_distinct:,} distinct points" + (
        f" ({len(front):,} gain pairs)" if len(front) != n_distinct else ""
    )
    ax.plot(tsd, mnf, ls=ls, marker=marker, ms=ms, lw=lw, color=colour, label=label, alpha=alpha)


def force_needed(curve, tsd) -> np.ndarray:
    """The least MNF of a front whose TSD is at most each of ``tsd`` (N; inf if none).

    ``curve`` is ``(tsd, mnf)`` from :func:`front_curve`. This is the front read as a
    step function, so two fronts compare at any TSD without interpolating between
    their (differently spaced) points.
    """
    ft, fm = curve
    order = np.argsort(ft)
    best = np.minimum.accumulate(fm[order])  # least MNF among points with TSD <= ft[k]
    k = np.searchsorted(ft[order], tsd, side="right") - 1
    return np.where(k >= 0, best[np.clip(k, 0, None)], np.inf)


def relative_to(curve, reference, n: int = 400) -> tuple[np.ndarray, np.ndarray]:
    """``curve``'s :func:`force_needed` relative to ``reference``'s, ``(TSD, ratio - 1)``,
    on ``n`` log-spaced TSD where both fronts reach."""
    lo = max(curve[0].min(), reference[0].min())
    hi = min(curve[0].max(), reference[0].max())
    if not lo < hi:
        return np.array([]), np.array([])
    tsd = np.geomspace(lo, hi, n)
    return tsd, force_needed(curve, tsd) / force_needed(reference, tsd) - 1.0
