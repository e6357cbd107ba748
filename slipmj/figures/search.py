"""The search's figure (``search.png``): per case and controller, the reference front, the
pairs the search evaluated and the fronts found by it and by the random sample of the
same budget; beside it, hypervolume ratio and epsilon indicator against simulations.

Drawn from what :mod:`slipmj.experiments.search_run` computed; nothing is simulated here.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from slipmj.core.choices import KEPT_SAMPLER as KEPT
from slipmj.core.pareto import pareto_front
from slipmj.figures.canvas import caption, legend_outside, new_figure, panel_title, save_figure
from slipmj.figures.runs import MNF_LABEL, TSD_LABEL
from slipmj.figures.view import RunView

_NAMES = {KEPT: "search (TPE + gaps)", "random": "random sample"}


def _front_line(ax, points, **kw):
    """The Pareto front of ``points`` (MNF, TSD) as every other figure draws one: TSD
    along x, MNF up; a staircase, the least MNF of any point within each TSD (by
    increasing MNF the TSD falls, so each MNF holds from its TSD up to the previous
    point's: ``where="pre"``)."""
    idx = pareto_front(points)
    idx = idx[np.argsort(points[idx, 0], kind="stable")]
    ax.step(points[idx, 1], points[idx, 0], where="pre", **kw)


def build(run: RunView, groups, baseline, infos, references):
    """The figure: one row per (case, controller) of ``groups`` (the search's) with the
    matching ``baseline`` group, run.json's ``infos`` and the reference points."""
    rows = len(groups)
    fig, axes = new_figure(rows, 2, figsize=(13, 4.8 * rows), squeeze=False)
    random_of = {(g.case.index, g.controller.name): g for g in baseline}
    for (ax, ax_hv), g, info in zip(axes, groups, infos):
        key = (g.case.index, g.controller.name)
        ref = references.get(key)
        r = g.result
        found = np.column_stack([r.mnf, r.tsd])
        ax.scatter(r.tsd, r.mnf, s=5, color="0.6", label=f"pairs evaluated ({r.n})", zorder=1)
        if ref is not None:
            _front_line(ax, ref, color="k", lw=1.2, label="grid front (reference)", zorder=3)
        _front_line(ax, found, color="C0", lw=1.5, label=_NAMES[KEPT], zorder=4)
        if key in random_of:
            rr = random_of[key].result
            _front_line(
                ax,
                np.column_stack([rr.mnf, rr.tsd]),
                color="C1",
                lw=1.0,
                ls="--",
                label=_NAMES["random"],
                zorder=2,
            )
        ax.set_xscale("log")  # as the fronts of every other figure
        ax.set_xlabel(TSD_LABEL)
        ax.set_ylabel(MNF_LABEL)
        ax.grid(alpha=0.3, which="both")
        who = g.controller.label + (f", {g.case.label}" if g.case.label else "")
        eps = ", ".join(
            f"{_NAMES.get(k, k)} epsilon {info[k]['epsilon']:.4f}"
            for k in (KEPT, "random")
            if k in info and "epsilon" in info[k]
        )
        panel_title(ax, None, f"{who}: fronts found ({eps})", fontsize=9)
        legend_outside(ax, where="below", ncols=2, markerscale=3)
        for k, colour in ((KEPT, "C0"), ("random", "C1")):
            curve = np.asarray(info.get(k, {}).get("curve", []), dtype=float)
            if curve.size:
                ax_hv.plot(
                    curve[:, 0],
                    curve[:, 1],
                    color=colour,
                    marker=".",
                    label=f"{_NAMES[k]}: hypervolume ratio",
                )
                ax_hv.plot(
                    curve[:, 0],
                    curve[:, 2],
                    color=colour,
                    ls=":",
                    label=f"{_NAMES[k]}: epsilon indicator",
                )
        ax_hv.axhline(1.0, color="k", lw=0.8)
        ax_hv.set_xlabel("simulations spent (per controller)")
        ax_hv.set_ylabel("hypervolume ratio, epsilon (1)")
        panel_title(
            ax_hv,
            None,
            f"{who}: quality against simulations (reference: {info['reference']})",
            fontsize=9,
        )
        legend_outside(ax_hv, where="below", ncols=2)
    fig.suptitle(
        f"{run.title}: multi-objective search, budget {run.budget} per controller, seed {run.seed}"
    )
    caption(
        fig,
        "Hypervolume in (MNF, ln TSD) with the reference grid's worst MNF and TSD as "
        "reference point, as a ratio to the reference front's; epsilon: the smallest "
        "e such that every reference-front point has a found point at most e times "
        "it in both objectives (docs/search.md).",
    )
    return fig


def draw(run: RunView, groups, baseline, infos, references, path) -> Path:
    """Builds the figure and writes it to ``path`` atomically."""
    return save_figure(build(run, groups, baseline, infos, references), path)
