"""The realism ladder's figure: every rung's Pareto-optimal front in one figure, one panel
per controller (PI, MPI), drawn from the groups of an experiment with ``vary: {rung:
[...]}`` (``figures: [ladder]``, docs/ladder.md), and a last panel with the share of gain
pairs that hold the object on each rung: a dropped run (the object left the grasp) is an
outcome of its own, on no front (:meth:`slipmj.core.groups.Group.of`). The caption names
each rung's deciding settings (:data:`slipmj.ladder.rungs.RUNGS`) and where the gains
come from: the stated sub-grid, or (``sweep.method: search``) each rung's own search."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from slipmj.core.groups import Group, cases_in, controllers_in, dropped
from slipmj.figures import runs as plotting
from slipmj.figures.canvas import caption, legend_outside, new_figure, panel_title
from slipmj.figures.view import RunView

_STYLES = ["-", "--", ":", "-."]
_MARKERS = ["o", "s", "^", "D", "v", "P", "X", "*"]


def rung_caption(labels: Sequence[str]) -> str:
    """One sentence per rung shown: its name and deciding settings."""
    from slipmj.ladder.rungs import BY_NAME

    parts = [f"{name}: {BY_NAME[name].deciding}" for name in labels if name in BY_NAME]
    return "Rungs: " + "; ".join(parts) + "." if parts else ""


def build_ladder(run: RunView, groups: Sequence[Group], note: str = ""):
    """The figure; ``note``: the caption's closing text (what the model departs from)."""
    controllers = controllers_in(groups)
    n = len(controllers)
    fig, axes = new_figure(
        1,
        n + 1,
        figsize=(7.5 * n + 4.0, 6.2),
        squeeze=False,
        gridspec_kw={"width_ratios": [3.0] * n + [1.6]},
    )
    labels = [c.label for c in cases_in(groups)]
    for j, ctrl in enumerate(controllers):
        ax = axes[0, j]
        if j:
            ax.sharey(axes[0, 0])
        mine = [g for g in groups if g.controller == ctrl]
        k = len(mine)
        for i, g in enumerate(mine):
            drops = int(dropped(g.result).sum())
            held = f" ({drops} of {len(g.result.mnf)} dropped, not on it)" if drops else ""
            # thick and pale first, thin on top: rungs whose fronts coincide stay visible
            plotting.draw_front(
                ax,
                g.result,
                g.front,
                colour=f"C{i}",
                name=g.label,
                ls=_STYLES[i % len(_STYLES)],
                marker=_MARKERS[i % len(_MARKERS)],
                ms=3.0 + 3.0 * (k - 1 - i) / max(k - 1, 1),
                lw=1.0 + 2.5 * (k - 1 - i) / max(k - 1, 1),
                alpha=0.55 if i < k - 1 else 1.0,
            )
            if held:
                line = ax.lines[-1]
                line.set_label(line.get_label() + held)
        ax.set_xscale("log")
        ax.set_xlabel(plotting.TSD_LABEL)
        ax.set_ylabel(plotting.MNF_LABEL)
        ax.grid(alpha=0.3, which="both")
        panel_title(ax, None, f"{ctrl.label}: Pareto-optimal front of every rung")
        legend_outside(ax, where="below", ncols=1)
    _draw_holding(axes[0, n], groups, controllers, labels, searched=run.searched)
    fig.suptitle(f"{run.title}  [MuJoCo, realism ladder]")
    caption(
        fig,
        f"{rung_caption(labels)} {_gains_text(run)} "
        "The claims table (claims.md in the run folder) checks the paper's Figs. 3, 4, 7, 8 "
        "and 15 on each rung. " + note,
    )
    return fig


def _gains_text(run: RunView) -> str:
    """Where the fronts' gains come from: the stated sub-grid, or each rung's search."""
    if run.searched:
        return (
            f"Gains: found by a search on each rung and controller ({run.budget:,} "
            f"simulations each, seed {run.seed}) over the paper's box, K_P "
            f"{min(run.kp):g}-{max(run.kp):g} N s/m, K_I {min(run.ki):g}-{max(run.ki):g} "
            f"N/m; {run.duration:g} s runs. Each front is that of the pairs its search "
            "evaluated; the drops panel counts those pairs (a search crowds near the front, "
            "so its share is not a grid's)."
        )
    grid = f"{len(run.kp)} x {len(run.ki)} gain pairs"
    return (
        f"Gains: a sub-grid of the paper's ({grid}; K_P "
        f"{', '.join(f'{v:g}' for v in run.kp)} N s/m; K_I "
        f"{', '.join(f'{v:g}' for v in run.ki)} N/m), {run.duration:g} s runs."
    )


_HATCHES = ["", "//", "..", "xx"]


def _draw_holding(
    ax, groups: Sequence[Group], controllers, labels: Sequence[str], searched: bool = False
) -> None:
    """Grouped horizontal bars: per rung (top to bottom, in the ladder's order), each
    controller's share of gain pairs whose object stayed in the grasp (1 = none dropped),
    the count dropped written at the bar's end; ``searched``: of the pairs each search
    evaluated."""
    pairs = "searched gain pairs" if searched else "gain pairs"
    y = np.arange(len(labels))
    height = 0.8 / max(len(controllers), 1)
    for j, ctrl in enumerate(controllers):
        shares, drops = [], []
        for label in labels:
            g = next(g for g in groups if g.controller == ctrl and g.label == label)
            d = dropped(g.result)
            shares.append(1.0 - float(d.mean()) if d.size else float("nan"))
            drops.append(int(d.sum()))
        pos = y - 0.4 + height * (j + 0.5)
        ax.barh(
            pos,
            shares,
            height,
            color="0.75" if j % 2 else "0.45",
            hatch=_HATCHES[j % len(_HATCHES)],
            edgecolor="black",
            label=f"{ctrl.label}: share of its {pairs} that hold",
        )
        for py, share, count in zip(pos, shares, drops):
            ax.annotate(f" {count} dropped", (share, py), ha="left", va="center", fontsize=7)
    ax.set_yticks(y, labels, fontsize=8)
    ax.invert_yaxis()  # the ladder's order, top down
    ax.set_xlim(0.0, 1.45)
    ax.set_xticks([0.0, 0.25, 0.5, 0.75, 1.0])
    ax.set_ylabel("rung")
    ax.set_xlabel(f"{pairs} that hold the object (-)")
    panel_title(ax, None, f"drops: {pairs} that hold, per rung")
    legend_outside(ax, where="below", ncols=1)
