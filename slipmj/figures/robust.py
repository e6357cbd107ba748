"""The price of robustness: nominal front, robust front, one gain pair's cloud of members.

Reads :class:`~slipmj.analysis.robust_study.RobustStudy` objects (one per controller);
nothing here simulates. One row per controller:

* left: MNF against TSD (log), the nominal plant's front, the robust front (worst case
  over the set), every member's (MNF, TSD) at one chosen gain pair with its nominal and
  worst-case points, and, where given, a controller needing no mu (its worst case at a
  few gain pairs and its own cloud at the chosen pair);
* right: the least force that keeps TSD within each slip bound, with the plant known
  and with only the set known; their gap is the price of robustness.

The paper has no such figure: panels are titled ``extra:``.
"""

from __future__ import annotations

import numpy as np

from slipmj.figures.canvas import caption, legend_outside, new_figure, panel_title, save_figure
from slipmj.figures.runs import MNF_LABEL, TSD_LABEL

__all__ = ["build_robust", "save_figure"]


def _front_line(ax, mnf, tsd, idx, **kw):
    order = idx[np.argsort(tsd[idx], kind="stable")]
    ax.plot(tsd[order], mnf[order], **kw)


def build_robust(studies, *, title: str = "", note: str = ""):
    """The figure for ``studies`` (one :class:`RobustStudy` per controller)."""
    from slipmj.core.pareto import pareto_front

    fig, axes = new_figure(len(studies), 2, figsize=(13.0, 5.2 * len(studies)), squeeze=False)
    for row, s in enumerate(studies):
        ax, bx = axes[row]
        w, nom, i = s.worst, s.nominal, s.chosen
        name = s.controller.upper()
        nominal_front = pareto_front(np.column_stack([nom.mnf, nom.tsd]))
        _front_line(
            ax,
            nom.mnf,
            nom.tsd,
            nominal_front,
            color="C0",
            lw=1.6,
            label=f"{name} nominal plant: Pareto front",
        )
        _front_line(
            ax,
            w.mnf_worst,
            w.tsd_worst,
            w.front,
            color="C3",
            lw=1.6,
            label=f"{name} robust front: worst case over {len(w.members)} plants",
        )
        c = s.cloud
        ax.plot(
            c.tsd,
            c.mnf,
            ".",
            color="0.55",
            ms=4,
            zorder=2,
            label=f"every plant of the set at $K_P$ = {w.kp[i]:g}, $K_I$ = {w.ki[i]:g}",
        )
        ax.plot(
            nom.tsd[i],
            nom.mnf[i],
            "o",
            color="C0",
            ms=8,
            mfc="none",
            mew=1.6,
            zorder=4,
            label="that pair on the nominal plant",
        )
        ax.plot(
            w.tsd_worst[i],
            w.mnf_worst[i],
            "*",
            color="C3",
            ms=13,
            zorder=4,
            label="that pair's worst case (max MNF, max TSD)",
        )
        if s.adaptive is not None:
            a = s.adaptive
            if a.members != len(w.members):
                _front_line(
                    ax,
                    a.fixed.mnf_worst,
                    a.fixed.tsd_worst,
                    a.fixed.front,
                    color="C1",
                    lw=1.0,
                    ls="--",
                    label=f"{name} robust front over the same {a.members} plants as {a.name}",
                )
            ok = np.isfinite(a.worst.mnf_worst) & a.worst.stops_all
            ax.plot(
                a.worst.tsd_worst[ok],
                a.worst.mnf_worst[ok],
                "D",
                color="C2",
                ms=6,
                mfc="none",
                mew=1.5,
                zorder=5,
                label=f"{a.name} (needs no mu): worst case over {a.members} plants, "
                "at gains of the robust front",
            )
            ax.plot(
                a.cloud.tsd,
                a.cloud.mnf,
                "x",
                color="C2",
                ms=5,
                zorder=3,
                label=f"{a.name} at the chosen pair, each of those plants",
            )
        ax.set_xscale("log")
        ax.set_xlabel(TSD_LABEL)
        ax.set_ylabel(MNF_LABEL)
        ax.grid(alpha=0.3, which="both")
        legend_outside(ax, where="below", ncols=1)
        panel_title(ax, None, f"{name}: nominal and robust fronts")

        p = s.price
        bx.plot(p.slip, p.nominal, color="C0", lw=1.6, label="plant known (nominal front)")
        bx.plot(p.slip, p.robust, color="C3", lw=1.6, label="only the set known (robust front)")
        ok = np.isfinite(p.extra)
        bx.fill_between(
            p.slip[ok],
            p.nominal[ok],
            p.robust[ok],
            color="C3",
            alpha=0.15,
            lw=0,
            label="price of robustness",
        )
        if ok.any():
            med = float(np.median(p.ratio[ok]))
            bx.text(
                0.98,
                0.95,
                f"median x{med:.2f} the nominal force",
                ha="right",
                va="top",
                transform=bx.transAxes,
                fontsize=9,
            )
        bx.set_xscale("log")
        bx.set_xlabel("slip bound: largest allowed TSD (m)")
        bx.set_ylabel("least MNF keeping TSD within the bound (N)")
        bx.grid(alpha=0.3, which="both")
        legend_outside(bx, where="below", ncols=1)
        panel_title(bx, None, f"{name}: the price of robustness")
    if title:
        fig.suptitle(title)
    caption(
        fig,
        "1-D exact model. The robust front is the Pareto front of each gain pair's "
        "worst MNF and worst TSD over the set (both maxima, possibly from different "
        "plants). Where the robust curve stops, no gain pair of the grid keeps the "
        "worst case within that slip bound." + (f" {note}" if note else ""),
    )
    return fig
