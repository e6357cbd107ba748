"""Figures of an experiment run (paper Figs. 3-15), drawn from finished results.

Nothing here simulates: every function reads the :class:`~slipmj.experiments.runner.Group`
list of a run (results per variation and controller, with their Pareto fronts) and
writes one PNG through :func:`slipmj.figures.canvas.save_figure` (atomic). Axes are MNF (N)
up and TSD (m) across on a log scale, as in the paper.

Figures (``figures:`` in an experiment file):
  time_response        v, slip distance, f_n over time and the MNF/TSD points, one
                       column per controller (Figs. 3, 4, 7)
  pareto               all sweep points, Pareto front highlighted (Figs. 5a, 8a)
  pareto_gains         K_P vs K_I of the Pareto-optimal pairs, coloured by MNF (5b, 8b)
  gains_vs_objectives  K_P and K_I along the front against MNF and TSD (Figs. 6, 9)
  fronts               overlaid fronts, one per variation (Figs. 10a-14a)
  front_gains          K_P and K_I along each variation's front against MNF (10b-14b)
  feasible             the front with the feasible rectangle (Fig. 15)
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from slipmj.core.feasible import analyse
from slipmj.core.pareto import distinct_points
from slipmj.figures import runs as plotting
from slipmj.figures.canvas import colours as colour_cycle
from slipmj.figures.canvas import new_figure, save_figure

_TSD = "total slip distance TSD (m)"
_MNF = "maximum normal force MNF (N)"
_KP = "$K_P$ (N s/m)"
_KI = "$K_I$ (N/m)"
_BACKEND = {"1d": "1-D model", "mujoco": "MuJoCo"}


def _title(exp) -> str:
    return f"{exp.description or exp.name}  [{_BACKEND.get(exp.backend.value, exp.backend.value)}]"


def _by_controller(exp, groups):
    return [(c, [g for g in groups if g.controller is c]) for c in exp.controllers]


def _case_name(g) -> str:
    return g.label or "nominal"


def draw(exp, groups, fig_dir) -> list[Path]:
    """Draws every figure named in ``exp.figures`` into ``fig_dir``; returns the paths."""
    fig_dir = Path(fig_dir)
    paths = []
    for name in exp.figures:
        paths.append(_DRAW[name](exp, groups, fig_dir / f"{name}.png"))
    return paths


def time_response(exp, groups, path) -> Path:
    cols = _by_controller(exp, groups)
    fig, axes = new_figure(4, len(cols), figsize=(5.5 * len(cols), 12), squeeze=False)
    styles = ["-", "--", ":", "-."]
    colours = colour_cycle()
    stops = [s for g in groups for s in g.result.stop_time if np.isfinite(s)]
    t_show = min(exp.duration, 3.0 * max(stops)) if stops else exp.duration
    for j, (ctrl, gs) in enumerate(cols):
        ax_v, ax_x, ax_f, ax_p = axes[:, j]
        for g in gs:
            r, ls = g.result, styles[g.case.index % len(styles)]
            for i in range(r.n):
                c = colours[i % len(colours)]
                lab = f"$K_P$={r.kp[i]:g}, $K_I$={r.ki[i]:g}"
                if g.label:
                    lab += f" ({g.label})"
                ax_v.plot(r.t, r.velocity[i], ls, color=c, label=lab)
                ax_x.plot(r.t, r.slip[i], ls, color=c)
                ax_f.plot(r.t, r.normal_force[i], ls, color=c)
                ax_p.plot(r.tsd[i], r.mnf[i], "o", color=c, ms=8, label=lab)
        for ax, ylabel, letter in ((ax_v, "slip velocity $v$ (m/s)", "a"),
                                   (ax_x, r"slip distance $\delta$ (m)", "b"),
                                   (ax_f, "normal force $f_n$ (N)", "c")):
            ax.set_xlabel("time $t$ (s)")
            ax.set_ylabel(ylabel)
            ax.set_xlim(0, t_show)
            ax.grid(alpha=0.3)
            ax.set_title(f"{letter}) {ctrl.value.upper()}", loc="left")
        ax_p.set_xlabel(_TSD)
        ax_p.set_ylabel(_MNF)
        ax_p.grid(alpha=0.3)
        ax_p.set_title(f"d) {ctrl.value.upper()}: MNF and TSD", loc="left")
        ax_v.legend(fontsize=8)
    if len(cols) > 1:  # same scales, so PI and MPI compare at a glance
        for row in axes:
            lo = min(a.get_ylim()[0] for a in row)
            hi = max(a.get_ylim()[1] for a in row)
            for a in row:
                a.set_ylim(lo, hi)
    fig.suptitle(_title(exp))
    fig.tight_layout()
    return save_figure(fig, path)


def pareto(exp, groups, path) -> Path:
    cols = _by_controller(exp, groups)
    nrows = len(exp.cases())
    fig, axes = new_figure(nrows, len(cols), figsize=(6 * len(cols), 4.8 * nrows),
                             squeeze=False, sharex=True, sharey=True)
    for j, (ctrl, gs) in enumerate(cols):
        for i, g in enumerate(gs):
            title = f"{ctrl.value.upper()}" + (f", {g.label}" if g.label else "")
            plotting.plot_sweep(g.result, None, ax=axes[i, j], title=title)
    fig.suptitle(_title(exp))
    fig.tight_layout()
    return save_figure(fig, path)


def pareto_gains(exp, groups, path) -> Path:
    cols = _by_controller(exp, groups)
    fig, axes = new_figure(1, len(cols), figsize=(6 * len(cols), 4.8), squeeze=False)
    for j, (ctrl, gs) in enumerate(cols):
        ax = axes[0, j]
        markers = ["o", "s", "^", "D"]
        for g in gs:
            r, f = g.result, g.front
            sc = ax.scatter(r.kp[f], r.ki[f], c=r.mnf[f], s=14, cmap="viridis",
                            marker=markers[g.case.index % 4], label=_case_name(g))
        fig.colorbar(sc, ax=ax, label=_MNF)
        ax.set_xlabel(_KP)
        ax.set_ylabel(_KI)
        ax.set_xlim(min(exp.kp.values) - 1, max(exp.kp.values) + 1)
        ax.set_ylim(min(exp.ki.values) - 5, max(exp.ki.values) + 5)
        ax.grid(alpha=0.3)
        ax.legend(title="Pareto-optimal gains", fontsize=8)
        ax.set_title(f"b) {ctrl.value.upper()}", loc="left")
    fig.suptitle(_title(exp))
    fig.tight_layout()
    return save_figure(fig, path)


def _gain_lines(groups, axes_mnf, axes_tsd, *, by_case: bool):
    """K_P (row 0) and K_I (row 1) along each front, against MNF and TSD."""
    # Markers only: MPI fronts hold ties (every K_I with the same K_P can give the same
    # MNF and TSD when the PI output peaks at t = 0), which a line would zigzag through.
    markers = [".", "x", "+", "1"]
    for k, g in enumerate(groups):
        r, f = g.result, g.front
        colour = f"C{k}"
        name = (_case_name(g) if by_case else g.controller.value.upper())
        for row, gains in enumerate((r.kp, r.ki)):
            kw = dict(color=colour, ls="none", marker=markers[k % 4], ms=3, label=name)
            if axes_mnf is not None:
                axes_mnf[row].plot(r.mnf[f], gains[f], **kw)
            if axes_tsd is not None:
                axes_tsd[row].plot(r.tsd[f], gains[f], **kw)


def gains_vs_objectives(exp, groups, path) -> Path:
    fig, axes = new_figure(2, 2, figsize=(11, 8))
    _gain_lines(groups, axes[:, 0], axes[:, 1], by_case=False)
    for row, ylabel in enumerate((_KP, _KI)):
        axes[row, 0].set_xlabel(_MNF)
        axes[row, 1].set_xlabel(_TSD)
        axes[row, 1].set_xscale("log")
        for col in range(2):
            ax = axes[row, col]
            ax.set_ylabel(f"Pareto-optimal {ylabel}")
            ax.grid(alpha=0.3, which="both")
            ax.legend(fontsize=8)
    axes[0, 0].set_title("a) gains vs MNF", loc="left")
    axes[0, 1].set_title("b) gains vs TSD", loc="left")
    fig.suptitle(_title(exp))
    fig.tight_layout()
    return save_figure(fig, path)


def fronts(exp, groups, path) -> Path:
    cols = _by_controller(exp, groups)
    fig, axes = new_figure(1, len(cols), figsize=(6.5 * len(cols), 5), squeeze=False,
                             sharey=True)
    for j, (ctrl, gs) in enumerate(cols):
        ax = axes[0, j]
        for k, g in enumerate(gs):
            r, f = g.result, g.front
            ax.plot(r.tsd[f], r.mnf[f], "o-", ms=2.5, lw=1, color=f"C{k}",
                    label=f"{_case_name(g)} ({f.size} gain pairs, "
                          f"{distinct_points(np.column_stack([r.mnf, r.tsd]), f)} distinct)")
        ax.set_xscale("log")
        ax.set_xlabel(_TSD)
        ax.set_ylabel(_MNF)
        ax.grid(alpha=0.3, which="both")
        ax.legend(title="Pareto-optimal front", fontsize=8)
        ax.set_title(f"a) {ctrl.value.upper()}", loc="left")
    fig.suptitle(_title(exp))
    fig.tight_layout()
    return save_figure(fig, path)


def front_gains(exp, groups, path) -> Path:
    cols = _by_controller(exp, groups)
    fig, axes = new_figure(2, len(cols), figsize=(6.5 * len(cols), 8), squeeze=False,
                             sharex=True)
    for j, (ctrl, gs) in enumerate(cols):
        _gain_lines(gs, axes[:, j], None, by_case=True)
        for row, ylabel in enumerate((_KP, _KI)):
            ax = axes[row, j]
            ax.set_ylabel(f"Pareto-optimal {ylabel}")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
        axes[1, j].set_xlabel(_MNF)
        axes[0, j].set_title(f"b) {ctrl.value.upper()}: gains along each front", loc="left")
    fig.suptitle(_title(exp))
    fig.tight_layout()
    return save_figure(fig, path)


def feasible(exp, groups, path) -> Path:
    from matplotlib.patches import Rectangle

    F, L = exp.bounds.max_force, exp.bounds.max_slip
    cols = _by_controller(exp, groups)
    fig, axes = new_figure(1, len(cols), figsize=(6.5 * len(cols), 5), squeeze=False,
                             sharey=True)
    for j, (ctrl, gs) in enumerate(cols):
        ax = axes[0, j]
        verdicts = []
        for k, g in enumerate(gs):
            r, f = g.result, g.front
            ax.plot(r.tsd[f], r.mnf[f], "-", lw=1, color=f"C{k}",
                    label=f"POF {_case_name(g)}" if g.label else "Pareto-optimal front (POF)")
            res = analyse(r.kp[f], r.ki[f], r.mnf[f], r.tsd[f], max_force=F, max_slip=L)
            inside = (r.mnf[f] <= F) & (r.tsd[f] <= L)
            ax.plot(r.tsd[f][inside], r.mnf[f][inside], "o", ms=4, color="C2",
                    label="feasible POF" if k == 0 else None)
            verdicts.append(f"{_case_name(g)}: {len(res.gains)} feasible" if res.feasible else
                            f"{_case_name(g)}: infeasible (x{res.scale:.2f})")
        x_lo = min(np.nanmin(g.result.tsd[g.front]) for g in gs)
        ax.add_patch(Rectangle((x_lo * 0.5, 0), L - x_lo * 0.5, F, fill=True, alpha=0.12,
                               color="C2", label=f"MNF <= {F:g} N, TSD <= {L:g} m"))
        ax.axhline(F, color="C2", lw=0.8, ls="--")
        ax.axvline(L, color="C2", lw=0.8, ls="--")
        ax.set_xscale("log")
        ax.set_xlabel(_TSD)
        ax.set_ylabel(_MNF)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
        ax.set_title(f"{ctrl.value.upper()}: " + "; ".join(verdicts), loc="left", fontsize=9)
    fig.suptitle(_title(exp))
    fig.tight_layout()
    return save_figure(fig, path)


_DRAW = {
    "time_response": time_response,
    "pareto": pareto,
    "pareto_gains": pareto_gains,
    "gains_vs_objectives": gains_vs_objectives,
    "fronts": fronts,
    "front_gains": front_gains,
    "feasible": feasible,
}
