"""One front in two models: the exact 1-D front of the paper's grid with the MuJoCo
gripper's front on the same grid, or on a sample of it, drawn over it (the main job's
figure). When MuJoCo ran the whole grid the figure says so and shows the 1-D front
once; only a true sample gets a 1-D front of its own (the pairs MuJoCo ran)."""

from __future__ import annotations

import numpy as np

from slipmj.core.pareto import distinct_points, pareto_front
from slipmj.figures.canvas import caption, legend_outside, new_figure, panel_title
from slipmj.figures.runs import MNF_LABEL, TSD_LABEL, draw_front


def _front(result):
    return pareto_front(np.column_stack([result.mnf, result.tsd]))


def _count(result, front) -> str:
    n = distinct_points(np.column_stack([result.mnf, result.tsd]), front)
    return f"{n} distinct points, {front.size} gain pairs"


def is_whole_grid(exact, sample) -> bool:
    """True when ``sample`` holds every gain pair of ``exact`` (MuJoCo ran the grid)."""
    if sample.n != exact.n:
        return False
    pairs = {(float(a), float(b)) for a, b in zip(exact.kp, exact.ki)}
    return pairs == {(float(a), float(b)) for a, b in zip(sample.kp, sample.ki)}


def build_models_front(exact, exact_sample, mujoco_sample, *, title: str = "", note: str = ""):
    """a) the fronts, extra) MuJoCo against the 1-D model pair by pair on the sample.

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
    fig, (ax_a, ax_d) = new_figure(1, 2, figsize=(13, 5.6))
    who = exact.controller.label
    whole = is_whole_grid(exact, exact_sample)
    ran = "the same grid" if whole else "sample"
    ax_a.scatter(
        mujoco_sample.tsd,
        mujoco_sample.mnf,
        s=10,
        color="0.75",
        lw=0,
        label=f"MuJoCo: all {mujoco_sample.n:,} {'' if whole else 'sampled '}gain pairs",
    )
    fe, fm = _front(exact_sample), _front(mujoco_sample)
    if whole:  # one 1-D front: the sample's would be the same front listed twice
        draw_front(
            ax_a,
            exact,
            _front(exact),
            colour="C0",
            marker="o",
            ms=6,
            lw=1.5,
            name=f"1-D model, paper grid ({exact.n:,} pairs):",
        )
        ax_a.lines[-1].set_markerfacecolor("none")
    else:
        draw_front(
            ax_a,
            exact,
            _front(exact),
            colour="C0",
            marker="",
            lw=2.5,
            name=f"1-D model, paper grid ({exact.n:,} pairs):",
        )
        ax_a.plot(
            exact_sample.tsd[fe],
            exact_sample.mnf[fe],
            "o",
            ms=6,
            mfc="none",
            color="C0",
            label=f"1-D model, sample: Pareto-optimal front ({_count(exact_sample, fe)})",
        )
    same = set(fe.tolist()) == set(fm.tolist())
    ax_a.plot(
        mujoco_sample.tsd[fm],
        mujoco_sample.mnf[fm],
        "x",
        ms=6,
        mew=1.5,
        color="C3",
        label=f"MuJoCo gripper, {ran}: Pareto-optimal front ({_count(mujoco_sample, fm)}"
        f"; {'the same' if same else 'not the same'} gain pairs as the 1-D model's)",
    )
    ax_a.set_xscale("log")
    ax_a.set_xlabel(TSD_LABEL)
    ax_a.set_ylabel(MNF_LABEL)
    ax_a.grid(alpha=0.3, which="both")
    panel_title(ax_a, "a", f"{who}: MNF and TSD, the two models")
    legend_outside(ax_a, where="below", ncols=1)

    for key, marker, colour in (("mnf", "o", "C0"), ("tsd", "s", "C1")):
        rel = 100 * (getattr(mujoco_sample, key) / getattr(exact_sample, key) - 1)
        ok = np.isfinite(rel)
        ax_d.plot(
            exact_sample.tsd[ok],
            rel[ok],
            marker,
            ms=4,
            ls="none",
            color=colour,
            label=f"{key.upper()}: median |diff| {np.median(np.abs(rel[ok])):.2f} %, "
            f"worst {np.max(np.abs(rel[ok])):.2f} %",
        )
    ax_d.axhline(0, color="0.3", lw=0.8)
    ax_d.set_xscale("log")
    ax_d.set_xlabel(f"1-D model's {TSD_LABEL}")
    ax_d.set_ylabel("MuJoCo / 1-D model - 1 (%)")
    ax_d.grid(alpha=0.3, which="both")
    panel_title(
        ax_d,
        None,
        f"each {'' if whole else 'sampled '}gain pair: MuJoCo against the exact model",
    )
    legend_outside(ax_d, where="below", ncols=1)
    if title:
        fig.suptitle(title)
    if note:
        caption(fig, note)
    return fig
