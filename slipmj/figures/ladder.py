"""The realism ladder's figure: every rung's Pareto-optimal front in one figure, one panel
per controller (PI, MPI), drawn from the groups of an experiment with ``vary: {rung:
[...]}`` (``figures: [ladder]``, docs/ladder.md). The caption names each rung's deciding
settings (:data:`slipmj.ladder.rungs.RUNGS`)."""

from __future__ import annotations

from collections.abc import Sequence

from slipmj.core.groups import Group, cases_in, controllers_in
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
    fig, axes = new_figure(
        1, len(controllers), figsize=(7.5 * len(controllers), 6.2), squeeze=False, sharey=True
    )
    labels = [c.label for c in cases_in(groups)]
    for j, ctrl in enumerate(controllers):
        ax = axes[0, j]
        mine = [g for g in groups if g.controller == ctrl]
        k = len(mine)
        for i, g in enumerate(mine):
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
        ax.set_xscale("log")
        ax.set_xlabel(plotting.TSD_LABEL)
        ax.set_ylabel(plotting.MNF_LABEL)
        ax.grid(alpha=0.3, which="both")
        panel_title(ax, None, f"{ctrl.label}: Pareto-optimal front of every rung")
        legend_outside(ax, where="below", ncols=1)
    fig.suptitle(f"{run.title}  [MuJoCo, realism ladder]")
    grid = f"{len(run.kp)} x {len(run.ki)} gain pairs"
    caption(
        fig,
        f"{rung_caption(labels)} Gains: a sub-grid of the paper's ({grid}; K_P "
        f"{', '.join(f'{v:g}' for v in run.kp)} N s/m; K_I "
        f"{', '.join(f'{v:g}' for v in run.ki)} N/m), {run.duration:g} s runs. "
        "The claims table (claims.md in the run folder) checks the paper's Figs. 3, 4, 7, 8 "
        "and 15 on each rung. " + note,
    )
    return fig
