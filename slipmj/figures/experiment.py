"""Figures of an experiment run (paper Figs. 3-15), drawn from finished results.

Nothing here simulates: every function reads the :class:`~slipmj.core.groups.Group`
list of a run (results per variation and controller, with their Pareto fronts) and what
the figures know of its experiment (:class:`~slipmj.figures.view.RunView`). Each
``build_*`` returns one Figure holding all panels of the paper's figure, lettered as the
paper letters them; the run draws those its file names
(:mod:`slipmj.experiments.catalog`, the table of every figure) through
:func:`slipmj.figures.canvas.save_figure` (atomic). The first controller of an
experiment is the paper's; panels for the others are titled ``extra:``. TSD axes are
logarithmic, as in the paper.

Figures (``figures:`` in an experiment file):
  time_response        a) v, b) slip distance, c) f_n over time, d) MNF and TSD, one
                       column per controller (Figs. 3, 4, 7)
  pareto               a) all MNF/TSD points, the front highlighted, with the fronts of
                       the other controllers; b) the Pareto-optimal gains in the
                       K_P-K_I plane (Figs. 5, 8)
  gains_vs_objectives  Pareto-optimal K_P and K_I against a) MNF and b) TSD (Figs. 6, 9)
  fronts               a) one front per variation; b) the Pareto-optimal gains of each
                       variation in the K_P-K_I plane, and their K_I range per K_P
                       side by side (Figs. 10-14)
  feasible             the front and the feasible rectangle (Fig. 15)
  ladder               every rung's front, one panel per controller (the realism
                       ladder, vary: {rung: [...]}; slipmj.figures.ladder)

Tied gain pairs (the same MNF and TSD) are drawn as intervals of K_I
(:mod:`slipmj.figures.gains`), never as overlapping points.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.colors import Normalize
from matplotlib.lines import Line2D

from slipmj.core.feasible import analyse
from slipmj.core.groups import Case, Group, cases_in, controllers_in
from slipmj.core.pareto import distinct_points, quantize
from slipmj.figures import captions
from slipmj.figures import gains as tied
from slipmj.figures import runs as plotting
from slipmj.figures.canvas import (
    caption,
    legend_outside,
    new_figure,
    new_mosaic,
    panel_title,
)
from slipmj.figures.view import RunView

_TSD = plotting.TSD_LABEL
_MNF = plotting.MNF_LABEL
_KP = plotting.KP_LABEL
_KI = plotting.KI_LABEL
_BACKEND = {"1d": "1-D model", "mujoco": "MuJoCo gripper"}
_STYLES = ["-", "--", ":", "-."]
_MARKERS = ["o", "s", "^", "D"]


def _style(j: int) -> dict:
    """The colour, line style and marker of the j-th controller, the same in every panel."""
    return {"colour": f"C{j}", "ls": _STYLES[j % 4], "marker": _MARKERS[j % 4]}


# -- what every figure says ------------------------------------------------------------


def _title(run: RunView, groups: Sequence[Group], *, worst: bool = False) -> str:
    head = f"{run.title}  [{_BACKEND.get(run.backend, run.backend)}"
    # where the lag starts changes Fig. 11 threefold: the title says it, not only the caption
    if any(c.plant.tau > 0 for c in cases_in(groups)):
        start = "zero force" if run.plant.lag_start == "zero" else "the first command"
        head += f", lag from {start}"
    if worst:
        head += f", worst case over {run.members} plants"
    if run.searched:
        head += f", {run.budget} pairs per controller found by a search"
    return head + "]"


def _worst_case(groups: Sequence[Group]) -> list[Group] | None:
    """A robust run's groups with each gain pair's worst MNF and worst TSD over the set
    as its metrics and the robust front as its front (the extras
    :mod:`slipmj.experiments.robust_run` adds); None for any other run."""
    import dataclasses

    out = []
    for g in groups:
        x = g.result.extras
        if not {"mnf_worst", "tsd_worst", "robust_pareto"} <= set(x):
            return None
        mnf, tsd = np.asarray(x["mnf_worst"], float), np.asarray(x["tsd_worst"], float)
        on = np.flatnonzero(np.asarray(x["robust_pareto"], bool))
        front = on[np.lexsort((tsd[on], mnf[on]))]
        result = dataclasses.replace(g.result, mnf=mnf, tsd=tsd)
        out.append(dataclasses.replace(g, result=result, front=front))
    return out


def _grid_steps(run: RunView) -> str:
    steps = []
    for name, axis, unit in (("K_P", run.kp, "N s/m"), ("K_I", run.ki, "N/m")):
        d = np.unique(np.round(np.diff(axis), 9))
        steps.append(
            f"${name}$ step {d[0]:g} {unit}" if d.size == 1 else f"{len(axis)} values of ${name}$"
        )
    return ", ".join(steps)


def deviations(
    run: RunView, cases: Sequence[Case], *, sweep: bool, groups: Sequence[Group] = ()
) -> str:
    """The caption: where this figure's model departs from, or adds to, the paper, and
    every setting of this run that changes its numbers (:mod:`slipmj.figures.captions`);
    ``cases``: the run's, ``groups``: the results the solver's line reads."""
    plants = [c.plant for c in cases]
    parts = []
    if run.backend == "1d":
        parts.append(
            r"1-D model. Stick test $\mu_{st}f_n\geq|mg+f_d|$, a correction: the "
            r"paper's eq. 5 tests $|f_d|$ alone, which with $f_d=0$ would let a held "
            "body fall."
        )
    else:
        parts.append(
            r"MuJoCo gripper: $f_n$ is the total normal force of its pads, $\mu f_n$ the "
            "friction."
        )
    parts.append(r"$g=9.81$ m/s$^2$ is slipmj's choice (the paper gives none).")
    if sweep and run.searched:
        parts.append(
            f"Gains: {run.budget} pairs per controller found by a search "
            "(sweep.method: search, docs/search.md) in the grid's ranges, not a grid."
        )
    elif sweep:
        parts.append(
            f"Gain grid: {_grid_steps(run)} (the step is slipmj's choice; the paper "
            "gives only the ranges)."
        )
    if any(p.tau > 0 for p in plants):
        parts.append(
            r"$T_{act}$: the unity-gain lag $Tf_n'=u-f_n$ (the paper's eq. 14 prints "
            "a lag of steady-state gain $T$)."
        )
    parts.append(captions.settings(run, plants, groups, cases))
    return " ".join(parts)


def _by_controller(groups: Sequence[Group]):
    return [(c, [g for g in groups if g.controller == c]) for c in controllers_in(groups)]


def _case_name(g: Group) -> str:
    return g.label or "nominal"


def _who(ctrl, g: Group | None = None) -> str:
    return ctrl.label + (f", {g.label}" if g is not None and g.label else "")


def _nominal(run: RunView, gs: Sequence[Group]) -> Group:
    """The group of the unvaried plant (the experiment's own), else the first."""
    return next((g for g in gs if g.case.plant == run.plant), gs[0])


# -- time responses (Figs. 3, 4, 7) ---------------------------------------------------------


def build_time_response(run: RunView, groups: Sequence[Group]):
    cols = _by_controller(groups)
    ncol = len(cols)
    if ncol == 1:  # a) b) / c) d), as a page would print them
        fig, grid = new_figure(2, 2, figsize=(11, 8.5))
        axes = grid.reshape(4, 1)
    else:  # one column per controller, so each row compares them
        fig, axes = new_figure(4, ncol, figsize=(5.6 * ncol, 13), squeeze=False)
    t_show = plotting.shown_until([g.result for g in groups])  # one range for all panels
    curves = []
    points: dict[str, object] = {}  # panel d's markers, for the legend
    for j, (ctrl, gs) in enumerate(cols):
        entries = [
            (g.result, _STYLES[g.case.index % 4], _MARKERS[g.case.index % 4], _who(ctrl, g))
            for g in gs
        ]
        curves += plotting.draw_time_response(
            axes[:, j], entries, t_show, letters=j == 0, who=ctrl.label
        )
        # the marker is the case's (each column says its controller): one entry per case
        by_case = [(r, ls, m, g.label) for (r, ls, m, _), g in zip(entries, gs)]
        for h, text in zip(*plotting.point_handles(by_case)):
            points.setdefault(text, h)
    if ncol > 1:  # same scales, so the controllers compare at a glance
        for row in axes[:3]:
            plotting.same_limits(row, x=False)
        plotting.same_limits(axes[3])
    handles, texts = plotting.legend_entries(curves, by_gains=True)
    marker, marker_text = plotting.stop_marker_handle(axes[0, 0])
    legend_outside(
        axes[3, 0],
        where="below",
        handles=handles + [marker] + list(points.values()),
        labels=texts + [marker_text] + list(points),
        ncols=1,
    )
    fig.suptitle(_title(run, groups))
    caption(
        fig,
        f"Each run is shown until it has stopped (FTC, marked) or its slip is within "
        f"{100 * plotting.SETTLED_FRACTION:g} % of its TSD. "
        + _fsd_note(run, groups)
        + " "
        + deviations(run, cases_in(groups), sweep=False, groups=groups),
    )
    return fig


def _fsd_note(run: RunView, groups: Sequence[Group]) -> str:
    plants = [c.plant for c in cases_in(groups)]
    if run.backend == "1d" and all(p.tau == 0 and p.noise_psd == 0 for p in plants):
        return (
            "Finite slip is proven here: with K_I > 0 the sliding phase is eq. 13, "
            "whose positive coefficients make v decay exponentially."
        )
    return "Finite slip is inferred (stopped, or K_I > 0), not proven, for this model."


# -- a sweep's cloud and its gains (Figs. 5, 8) -------------------------------------------


def _gain_panel(ax, g: Group, *, norm, letter, ctrl, run, robust: bool = False):
    if run.searched:  # scattered pairs, no grid: a dot each
        return _found_gains_panel(ax, g, norm=norm, letter=letter, ctrl=ctrl, run=run)
    iv = tied.intervals(g.result, g.front)
    bars = tied.draw_bars(ax, iv, tied.grid_step(run.kp), norm=norm)
    ax.set_xlabel(_KP)
    ax.set_ylabel(_KI)
    _gain_limits(ax, run)
    ax.grid(alpha=0.3)
    n_runs = distinct_points(_points(g.result), g.front)
    panel_title(
        ax,
        letter,
        f"{'Robust ' if robust else ''}Pareto-optimal gains ({_who(ctrl, g)}): "
        f"{g.front.size:,} pairs, {n_runs:,} distinct {'worst cases' if robust else 'runs'}",
    )
    proxy = Line2D([], [], color="0.4", lw=4)
    # what a bar is depends on this front: with no ties every bar is one pair
    what = (
        "one bar per set of $K_I$ giving the same run (MNF and TSD) at that $K_P$"
        if n_runs < g.front.size
        else "one cell per gain pair (no two give the same run)"
    )
    legend_outside(ax, where="below", handles=[proxy], ncols=1, labels=[f"{what}; colour: its MNF"])
    return bars


def _found_gains_panel(ax, g: Group, *, norm, letter, ctrl, run):
    """A search's Pareto-optimal gains: one dot per pair it found, coloured by MNF (the
    pairs lie anywhere in the box, so there are no K_I intervals to draw)."""
    r, f = g.result, g.front
    dots = ax.scatter(r.kp[f], r.ki[f], c=r.mnf[f], cmap="viridis", norm=norm, s=16, lw=0)
    ax.set_xlabel(_KP)
    ax.set_ylabel(_KI)
    _gain_limits(ax, run)
    ax.grid(alpha=0.3)
    n_runs = distinct_points(_points(r), f)
    panel_title(
        ax,
        letter,
        f"Pareto-optimal gains ({_who(ctrl, g)}): {f.size:,} of the {r.n:,} pairs the "
        f"search evaluated, {n_runs:,} distinct runs",
    )
    proxy = Line2D([], [], ls="none", marker="o", ms=5, color="0.4")
    legend_outside(
        ax,
        where="below",
        handles=[proxy],
        ncols=1,
        labels=["one dot per Pareto-optimal gain pair the search found; colour: its MNF"],
    )
    return dots


def _gain_limits(ax, run: RunView):
    kp, ki = run.kp, run.ki
    dkp = (max(kp) - min(kp)) / 50 or 1.0
    dki = (max(ki) - min(ki)) / 50 or 1.0
    ax.set_xlim(min(kp) - dkp, max(kp) + dkp)
    ax.set_ylim(min(ki) - dki, max(ki) + dki)


def _points(r):
    return np.column_stack([r.mnf, r.tsd])


def _mnf_norm(groups: Sequence[Group]):
    mnf = np.concatenate([g.result.mnf[g.front] for g in groups])
    mnf = mnf[np.isfinite(mnf)]
    return Normalize(float(mnf.min()), float(mnf.max())) if mnf.size else None


def _letter(letter: str, case: int, n_cases: int) -> str:
    """The paper's letter, numbered per case when one figure repeats it (a1, a2, ...)."""
    return f"{letter}{case + 1}" if n_cases > 1 else letter


def _draw_floors(ax, floors, *, horizontal: bool = False) -> None:
    """The PI front's TSD floor (:func:`slipmj.figures.captions.pi_floors`) as a line."""
    for f in floors:
        (ax.axhline if horizontal else ax.axvline)(
            f.floor,
            color="0.3",
            lw=1.0,
            ls=(0, (4, 2, 1, 2)),
            label=f"{f.controller} floor $m g/(\\mu K_{{I,max}})$ = {1000 * f.floor:.2f} mm",
        )


def build_pareto(run: RunView, groups: Sequence[Group]):
    """Figs. 5 and 8; for a robust run every point is a gain pair's worst case over the
    set and the front its robust front, the nominal plant's front drawn for comparison
    (the title says so)."""
    nominal = list(groups)
    worst = _worst_case(groups) if run.members else None
    groups = worst or nominal
    cols = _by_controller(groups)
    cases = cases_in(groups)
    rows_per_case = len(cols)
    fig, axes = new_figure(
        rows_per_case * len(cases), 2, figsize=(13, 5.2 * rows_per_case * len(cases)), squeeze=False
    )
    norm = _mnf_norm(groups)
    clouds = []
    for c, case in enumerate(cases):
        here = [(ctrl, next(g for g in gs if g.case.index == case.index)) for ctrl, gs in cols]
        floors = captions.pi_floors([g for _, g in here])
        for j, (ctrl, g) in enumerate(here):
            ax_cloud, ax_gain = axes[c * rows_per_case + j]
            paper = j == 0
            # one controller, one colour, line style and marker in every panel
            # a robust run's points are worst cases and its front the robust one: said
            name = _who(ctrl) + (" robust (worst case)" if worst is not None else "")
            plotting.plot_sweep(ax_cloud, g.result, g.front, name=name, **_style(j))
            if paper:  # the paper highlights every controller's front together (Fig. 8a)
                for k, (other, og) in enumerate(here[1:], start=1):
                    plotting.draw_front(
                        ax_cloud,
                        og.result,
                        og.front,
                        name=_who(other) + (" robust" if worst is not None else ""),
                        **_style(k),
                    )
            if worst is not None:  # the same gains on the nominal plant, for comparison
                ng = next(n for n in nominal if n.controller == ctrl and n.case.index == case.index)
                tsd, mnf = plotting.front_curve(ng.result, ng.front)
                ax_cloud.step(
                    tsd, mnf, where="post", color=_style(j)["colour"], ls=":", lw=1.2,
                    alpha=0.8, label=f"{_who(ctrl)}: the nominal plant's front (not robust)",
                )  # fmt: skip
            elif paper or ctrl.name == "pi":
                _draw_floors(ax_cloud, floors)
            suffix = f" ({case.label})" if case.label else ""
            what = "worst-case MNF and TSD" if worst is not None else "MNF and TSD"
            panel_title(
                ax_cloud,
                _letter("a", c, len(cases)) if paper else None,
                (
                    f"{what} of every gain pair, "
                    f"{'fronts' if len(here) > 1 else 'front'} highlighted"
                    if paper
                    else f"{_who(ctrl)}: {what} of every gain pair"
                )
                + suffix,
            )
            legend_outside(ax_cloud, where="below", ncols=1, markerscale=3)
            clouds.append(ax_cloud)
            bars = _gain_panel(
                ax_gain,
                g,
                norm=norm,
                letter=_letter("b", c, len(cases)) if paper else None,
                ctrl=ctrl,
                run=run,
                robust=worst is not None,
            )
            fig.colorbar(
                bars, ax=ax_gain, label=("worst-case " if worst is not None else "") + _MNF
            )
    plotting.same_limits(clouds)
    fig.suptitle(_title(run, groups, worst=worst is not None))
    if worst is not None:
        n = run.members
        note = (
            f"Robust run: every point is a gain pair's worst MNF and worst TSD over the {n} "
            "plants of the uncertainty set (both maxima, possibly from different plants), "
            "the front highlighted is the robust front (robust_pareto.csv, what slipmj "
            "feasible judges), b) its gains; dotted: the same controller's front on the "
            "nominal plant alone. The robust figure (robust.png) shows the price of "
            "robustness."
        )
    else:
        note = captions.pi_floor_text(captions.pi_floors(groups))
    caption(
        fig,
        (note + " " if note else "")
        + deviations(run, cases_in(nominal), sweep=True, groups=nominal),
    )
    return fig


# -- gains against the objectives (Figs. 6, 9) ------------------------------------------

#: Edge colour of a tied set's highest K_I (open markers), unlike any controller's.
_HIGHEST_KI = "k"


def _tie_note(groups: Sequence[Group]) -> str:
    """Why MPI ties whole ranges of K_I, where a front has ties and the plant is the
    exact one (Coulomb, no lag, no noise): its force holds K_P v0 from t = 0."""
    tied_mpi = any(
        g.controller.name == "mpi" and (tied.intervals(g.result, g.front).count > 1).any()
        for g in groups
    )
    plants = [c.plant for c in cases_in(groups)]
    if not tied_mpi or not all(p.is_coulomb and p.tau == 0 and p.noise_psd == 0 for p in plants):
        return ""
    return (
        "Why MPI ties: its force is the running maximum of the PI output, which falls from "
        r"t = 0 when $K_I v_0 < K_P(\mu K_P v_0 - m g - f_d)/m$; MPI then holds "
        r"$f_n = K_P v_0$ for the whole run whatever $K_I$ is, so all those $K_I$ give one "
        r"and the same run, with MNF = $K_P v_0$: a2) and b2) draw each tied set's lowest "
        r"$K_I$ (filled) and highest (open, black)."
    )


def build_gains_vs_objectives(run: RunView, groups: Sequence[Group]):
    cols = _by_controller(groups)
    fig, axes = new_figure(2, 2 * len(cols), figsize=(6.2 * len(cols) * 2 / 1.6, 9), squeeze=False)
    tsd_axes: list = []
    mnf_axes: list = []
    for j, (ctrl, gs) in enumerate(cols):
        paper = j == 0
        floors = captions.pi_floors(gs)
        for k, g in enumerate(gs):
            iv = tied.intervals(g.result, g.front)
            colour, name = f"C{j + k}", _who(ctrl, g)
            ties = bool((iv.count > 1).any())
            for col, x in ((2 * j, iv.mnf), (2 * j + 1, iv.tsd)):
                ax_kp, ax_ki = axes[0, col], axes[1, col]
                # one glyph, one legend entry: a run's dot in the K_P row and, where one
                # K_I alone gives that run, in the K_I row (Fig. 6 once listed it twice)
                ax_kp.plot(
                    x, iv.kp, ls="none", marker=".", ms=3, color=colour,
                    label=f"{name}: a Pareto-optimal run's $K_P$ (top)"
                    + ("" if ties else " and $K_I$ (bottom)"),
                )  # fmt: skip
                if not ties:
                    ax_ki.plot(x, iv.ki_lo, ls="none", marker=".", ms=3, color=colour)
                    continue
                # A tied set is one x with an interval of K_I (contiguous on the grid).
                # Bars side by side filled the panel solid (Fig. 9 b); its two ends, as
                # marker series, say the same and keep the shape visible. The ends differ
                # in colour as well as fill: filled and open of one colour merged into one
                # band where the sets crowd.
                ax_ki.plot(
                    x, iv.ki_lo, ls="none", marker="v", ms=3.5, color=colour,
                    label=f"{name}: lowest (or only) $K_I$ of a run (filled)",
                )  # fmt: skip
                wide = iv.count > 1
                ax_ki.plot(
                    x[wide], iv.ki_hi[wide], ls="none", marker="^", ms=4, mfc="none",
                    mec=_HIGHEST_KI, mew=0.7,
                    label=f"{name}: highest $K_I$ of a tied set (open, black)",
                )  # fmt: skip
        for col, what in ((2 * j, "MNF"), (2 * j + 1, "TSD")):
            letter = ("a" if what == "MNF" else "b") if paper else None
            for row, gain in enumerate(("$K_P$", "$K_I$")):
                ax = axes[row, col]
                ax.set_xlabel(_MNF if what == "MNF" else _TSD)
                ax.set_ylabel(f"Pareto-optimal {(_KP, _KI)[row]}")
                ax.grid(alpha=0.3, which="both")
                # the paper's a) is a column of two panels: a1) K_P, a2) K_I
                panel_title(
                    ax,
                    f"{letter}{row + 1}" if letter else None,
                    f"{ctrl.label}: {gain} against {what}",
                )
                if what == "TSD":
                    _draw_floors(ax, floors)
                (mnf_axes if what == "MNF" else tsd_axes).append(ax)
            for ax in axes[:, col]:
                if what == "TSD":
                    ax.set_xscale("log")
        handles = [
            h
            for ax in (*axes[:, 2 * j], axes[1, 2 * j + 1])
            for h in ax.get_legend_handles_labels()[0]
        ]
        handles = list({h.get_label(): h for h in handles}.values())
        legend_outside(axes[1, 2 * j], where="below", ncols=1, handles=handles)
    for ax_list in (mnf_axes, tsd_axes):  # every controller on the same scales
        plotting.same_limits(ax_list[0::2])
        plotting.same_limits(ax_list[1::2])
    fig.suptitle(_title(run, groups))
    note = captions.pi_floor_text(captions.pi_floors(groups))
    tie_note = _tie_note(groups)
    caption(
        fig,
        "Panels follow the paper's captions of Figs. 6 and 9 (a: against MNF, b: "
        "against TSD; 1: $K_P$, 2: $K_I$); its text (Sec. III-B) names them the other way "
        "round. A tied set: the gain pairs of one $K_P$ with the same MNF and TSD. "
        + (tie_note + " " if tie_note else "")
        + (note + " " if note else "")
        + deviations(run, cases_in(groups), sweep=True, groups=groups),
    )
    return fig


# -- one front per variation (Figs. 10-14) -----------------------------------------------


#: Line styles of the fronts of Figs. 10-14, by place (the reference case first): no
#: dotted line, which at the thin end of the widths fades away.
_FRONT_STYLES = ["-", "--", "-.", (0, (6, 1.5, 1, 1.5, 1, 1.5)), (0, (8, 2))]
#: Line widths of those fronts (pt): thick and pale under, thin and opaque on top.
_FRONT_WIDTH = (3.6, 1.8)
#: At most this many gain panels side by side (noise_seed's five seeds made it 3,325 px).
_MAX_COLUMNS = 4


def _front_style(place: int, count: int) -> dict:
    """Colour, style and width of the front in ``place`` (0: the reference case)."""
    thick, thin = _FRONT_WIDTH
    return {
        "color": f"C{place}",
        "ls": _FRONT_STYLES[place % len(_FRONT_STYLES)],
        "lw": thick - (thick - thin) * place / max(count - 1, 1),
        "alpha": 0.6 if place < count - 1 else 1.0,
    }


def _fronts_mosaic(n_ctrl: int, k: int) -> tuple[list[list[str]], int, int]:
    """The layout of :func:`build_fronts`: per controller a row of a) and d), then the
    ``k`` gain panels and the overlay wrapped into rows of at most _MAX_COLUMNS."""
    panels = k + 1
    ncol = panels if panels <= _MAX_COLUMNS else min(_MAX_COLUMNS, (panels + 1) // 2)
    rows = -(-panels // ncol)
    wide = (ncol + 1) // 2
    mosaic = []
    for j in range(n_ctrl):
        mosaic.append([f"a{j}"] * wide + [f"d{j}"] * (ncol - wide))
        cells = [f"b{j}_{i}" for i in range(k)] + [f"e{j}"]
        cells += ["."] * (rows * ncol - panels)
        mosaic += [cells[r * ncol : (r + 1) * ncol] for r in range(rows)]
    return mosaic, ncol, rows


def build_fronts(run: RunView, groups: Sequence[Group]):
    cols = _by_controller(groups)
    k = len(cases_in(groups))
    mosaic, ncol, rows = _fronts_mosaic(len(cols), k)
    fig, ax = new_mosaic(mosaic, figsize=(4.6 * ncol, 5 * (1 + rows) * len(cols)))
    for j, (ctrl, gs) in enumerate(cols):
        paper = j == 0
        who = ctrl.label
        ref = _nominal(run, gs)
        # the reference case looks the same in every figure: first colour, solid, under
        order = [ref] + [g for g in gs if g is not ref]
        ref_curve = plotting.front_curve(ref.result, ref.front)
        ax_a, ax_d, ax_e = ax[f"a{j}"], ax[f"d{j}"], ax[f"e{j}"]
        for i, g in enumerate(gs):
            place = order.index(g)
            style = _front_style(place, k)
            plotting.draw_front(
                ax_a,
                g.result,
                g.front,
                colour=style["color"],
                name=_case_name(g),
                ls=style["ls"],
                marker="",
                lw=style["lw"],
                alpha=style["alpha"],
            )
            ax_a.lines[-1].set_zorder(2 + place)  # thick ones under, thin on top
            curve = plotting.front_curve(g.result, g.front)
            rel_tsd, rel = plotting.relative_to(curve, ref_curve)
            if g is ref:  # 0 % by definition: a plain line, under the others
                ax_d.axhline(
                    0.0, color=style["color"], lw=1.4, label=f"{_case_name(g)} (the reference: 0 %)"
                )
            else:  # solid and thin: a dashed line over a sawtooth of steps reads as hatching
                ax_d.step(
                    rel_tsd, 100 * rel, where="post", color=style["color"], lw=1.0,
                    label=_case_name(g),
                )  # fmt: skip
            ax_d.lines[-1].set_zorder(2 + place)
            iv = tied.intervals(g.result, g.front)
            ax_b = ax[f"b{j}_{i}"]
            tied.draw_bars(ax_b, iv, tied.grid_step(run.kp), colour=style["color"])
            ax_b.set_xlabel(_KP)
            ax_b.set_ylabel(_KI)
            _gain_limits(ax_b, run)
            ax_b.grid(alpha=0.3)
            panel_title(
                ax_b,
                f"b{i + 1}" if paper else None,
                f"{who}, {_case_name(g)}: {g.front.size:,} Pareto-optimal pairs",
                fontsize=9,
            )
            kps, lo, hi = tied.envelope(iv)
            shared = tied.shared_fraction(
                tied.pairs(g.result, g.front), tied.pairs(ref.result, ref.front)
            )
            name = _case_name(g) + ("" if g is ref else f": {100 * shared:.1f} % shared")
            for edge in (lo, hi):
                ax_e.step(
                    kps,
                    edge,
                    where="mid",
                    color=style["color"],
                    ls=style["ls"],
                    lw=1.3,
                    label=name if edge is lo else None,
                )
        ax_a.set_xscale("log")
        ax_a.set_xlabel(_TSD)
        ax_a.set_ylabel(_MNF)
        ax_a.grid(alpha=0.3, which="both")
        panel_title(ax_a, "a" if paper else None, f"{who}: Pareto-optimal fronts")
        legend_outside(ax_a, where="below", ncols=1)
        ax_d.set_xscale("log")
        ax_d.set_xlabel(_TSD)
        ax_d.set_ylabel(f"excess of least MNF over {_case_name(ref)} (%)")
        ax_d.grid(alpha=0.3, which="both")
        panel_title(
            ax_d,
            None,
            f"{who}: extra force needed to keep TSD within a bound, over {_case_name(ref)}",
        )
        legend_outside(ax_d, where="below", ncols=1)
        ax_e.set_xlabel(_KP)
        ax_e.set_ylabel(_KI)
        _gain_limits(ax_e, run)
        ax_e.grid(alpha=0.3)
        panel_title(
            ax_e,
            f"b{k + 1}" if paper else None,
            f"{who}: all, lowest and highest $K_I$",
            fontsize=9,
        )
        legend_outside(
            ax_e,
            where="below",
            ncols=1,
            title=f"shared with {_case_name(ref)}:\n"
            r"$|A \cap B|\,/\,|A \cup B|$ of the gain pairs",
        )
    fig.suptitle(_title(run, groups))
    ref_name = _case_name(_nominal(run, cols[0][1]))
    caption(
        fig,
        "Top right (extra): for each slip bound on the x axis, the least MNF of a "
        "variation's front whose TSD stays within it, as an excess in % over the least "
        f"MNF of {ref_name}'s front (positive: that variation needs more force for the same "
        "slip), where both fronts reach. Its steps of a few % are the grid's: "
        "each front's least MNF is a staircase over its discrete gain pairs. "
        f"b1)-b{k}): the Pareto-optimal $K_I$ at each $K_P$, one bar per set of $K_I$ that "
        "gives one and the same run (MPI ties most gain pairs), one panel per "
        f"variation; b{k + 1}) overlays every variation's lowest and highest "
        "Pareto-optimal $K_I$ per $K_P$. "
        + deviations(run, cases_in(groups), sweep=True, groups=groups),
    )
    return fig


# -- the feasible rectangle (Fig. 15) -----------------------------------------------------


#: The height one more variation's title line and legend entry each take (in).
FEASIBLE_LINE_IN = 0.36


def build_feasible(run: RunView, groups: Sequence[Group]):
    assert run.bounds is not None  # the schema: the feasible figure needs bounds
    F, L = run.bounds
    cols = _by_controller(groups)
    # each variation adds a line to the panel's title and an entry to its legend
    extra = max(len(gs) for _, gs in cols) - 1
    height = 5.4 + 2 * FEASIBLE_LINE_IN * extra
    fig, axes = new_figure(
        1, len(cols), figsize=(9.5 * len(cols), height), squeeze=False, sharey=True
    )
    for j, (ctrl, gs) in enumerate(cols):
        ax = axes[0, j]
        verdicts = []
        for k, g in enumerate(gs):
            r, f = g.result, g.front
            plotting.draw_front(
                ax, r, f, colour=f"C{k}", name=_who(ctrl, g), ls=_STYLES[k % 4], marker=""
            )
            res = analyse(r.kp[f], r.ki[f], r.mnf[f], r.tsd[f], max_force=F, max_slip=L)
            inside = f[(r.mnf[f] <= F) & (r.tsd[f] <= L)]
            n_in = distinct_points(_points(r), inside)
            if n_in:
                pts = np.unique(quantize(_points(r)[inside]), axis=0)
                ax.plot(
                    pts[:, 1],
                    pts[:, 0],
                    "o",
                    ms=4,
                    color="C2",
                    zorder=3,
                    label=f"feasible POF{', ' + g.label if g.label else ''}: "
                    f"{n_in:,} distinct points ({inside.size:,} gain pairs)",
                )
            head = f"{g.label}: " if g.label else ""
            verdicts.append(
                f"{head}{n_in:,} feasible distinct points ({inside.size:,} gain pairs)"
                if res.feasible
                else f"{head}infeasible (both bounds x{res.scale:.2f} needed)"
            )
        ax.set_xscale("log")
        x_lo, x_hi = ax.get_xlim()
        # The rectangle is TSD <= L and MNF <= F: it has no lower TSD edge, so it is drawn
        # to the axis' left edge (the log axis cannot show TSD = 0).
        ax.fill_between(
            [x_lo, L],
            0,
            F,
            color="C2",
            alpha=0.12,
            lw=0,
            zorder=0,
            label=f"feasible rectangle: MNF <= {F:g} N, TSD <= {L:g} m (continues to TSD = 0)",
        )
        ax.axhline(F, color="C2", lw=0.8, ls="--")
        ax.axvline(L, color="C2", lw=0.8, ls="--")
        ax.set_xlim(x_lo, x_hi)
        ax.set_ylim(bottom=0)
        ax.set_xlabel(_TSD)
        ax.set_ylabel(_MNF)
        ax.grid(alpha=0.3, which="both")
        legend_outside(ax, where="below", ncols=1)
        # one verdict per line: on one line the ladder's eight rungs made the title 4,000 px
        # wide and the layout collapsed the axes
        verdict = verdicts[0] if len(verdicts) == 1 else "\n" + "\n".join(verdicts)
        panel_title(ax, None if j else "", f"{ctrl.label}: {verdict}", fontsize=9)
    fig.suptitle(_title(run, groups))
    caption(
        fig,
        "The bounds are examples (the paper gives no numbers): the largest force the "
        "gripper may apply and the body length. "
        + deviations(run, cases_in(groups), sweep=True, groups=groups),
    )
    return fig


def build_ladder(run: RunView, groups: Sequence[Group]):
    from slipmj.figures.ladder import build_ladder as build

    return build(run, groups, deviations(run, cases_in(groups), sweep=True, groups=groups))
