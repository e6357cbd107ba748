"""Figures: time responses (paper Figs. 3, 4, 7) and MNF/TSD scatter with fronts.

Plotting only reads :class:`~slipmj.core.results.RunResult` objects; nothing here
simulates. Every function writes one PNG.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from slipmj.core.pareto import distinct_points, pareto_front
from slipmj.core.results import RunResult
from slipmj.figures.canvas import colours as colour_cycle
from slipmj.figures.canvas import new_figure, save_figure


def _gain_label(result: RunResult, i: int) -> str:
    return f"$K_P$={result.kp[i]:g}, $K_I$={result.ki[i]:g}"


def plot_time_response(runs, path, *, title: str = "") -> Path:
    """Slip velocity, slip distance, normal force over time, and MNF vs TSD.

    Args:
      runs: list of ``(label, RunResult)``; every simulation of every result with
        recorded time series becomes one curve. The label (e.g. "1-D", "MuJoCo")
        picks the line style, the gains pick the colour.
      path: PNG file to write.
    """
    fig, axes = new_figure(2, 2, figsize=(11, 7.5))
    ax_v, ax_x, ax_f, ax_pts = axes.ravel()
    styles = ["-", "--", ":", "-."]
    markers = ["o", "s", "^", "D"]
    colours = colour_cycle()
    for r_i, (label, result) in enumerate(runs):
        if result.t is None:
            raise ValueError(f"{label}: the result holds no time series (record=True)")
        for i in range(result.n):
            c = colours[i % len(colours)]
            ls = styles[r_i % len(styles)]
            name = f"{label}: {_gain_label(result, i)}" if label else _gain_label(result, i)
            ax_v.plot(result.t, result.velocity[i], ls, color=c, label=name)
            ax_x.plot(result.t, result.slip[i], ls, color=c)
            ax_f.plot(result.t, result.normal_force[i], ls, color=c)
            ax_pts.plot(result.tsd[i], result.mnf[i], markers[r_i % len(markers)], color=c,
                        mfc="none" if r_i else c, ms=8)
            if np.isfinite(result.stop_time[i]):
                ax_v.axvline(result.stop_time[i], color=c, lw=0.6, ls=ls, alpha=0.5)
    t_end = max(r.duration for _, r in runs)
    stops = [s for _, r in runs for s in r.stop_time if np.isfinite(s)]
    t_show = min(t_end, 3.0 * max(stops)) if stops else t_end
    for ax, ylabel, letter in (
        (ax_v, "slip velocity $v$ (m/s)", "a"),
        (ax_x, r"slip distance $\delta$ (m)", "b"),
        (ax_f, "normal force $f_n$ (N)", "c"),
    ):
        ax.set_xlabel("time $t$ (s)")
        ax.set_ylabel(ylabel)
        ax.set_xlim(0, t_show)
        ax.grid(alpha=0.3)
        ax.set_title(f"{letter})", loc="left")
    ax_pts.set_xlabel("total slip distance TSD (m)")
    ax_pts.set_ylabel("maximum normal force MNF (N)")
    ax_pts.grid(alpha=0.3)
    ax_pts.set_title("d)", loc="left")
    ax_v.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return save_figure(fig, path)


def plot_sweep(result: RunResult, path, *, title: str = "", ax=None) -> Path | None:
    """All (TSD, MNF) points of a sweep with its Pareto front highlighted."""
    own = ax is None
    if own:
        fig, ax = new_figure(figsize=(6.5, 5))
    points = np.column_stack([result.mnf, result.tsd])
    front = pareto_front(points)
    ax.scatter(result.tsd, result.mnf, s=3, color="0.65", label="all gain pairs", rasterized=True)
    ax.plot(result.tsd[front], result.mnf[front], "o-", color="C3", ms=3, lw=1,
            label=f"Pareto front ({front.size} gain pairs, "
                  f"{distinct_points(points, front)} distinct points)")
    ax.set_xlabel("total slip distance TSD (m)")
    ax.set_ylabel("maximum normal force MNF (N)")
    ax.set_xscale("log")
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    if title:
        ax.set_title(title)
    if own:
        return save_figure(fig, path)
    return None
