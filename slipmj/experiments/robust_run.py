"""The robust part of a run: what an experiment with ``uncertainty:`` adds to its folder.

The runner computes the nominal plant's chunks as for any sweep; then, for each
controller, :func:`add_worst_case` streams the set's members over the same gain grid
(:func:`slipmj.experiments.robust.worst_case`, one member's metrics in memory at a time) and adds
the worst-case columns to the group's results (results.csv); :func:`write_tables` writes
``robust_pareto.csv`` and ``members.csv`` (:mod:`slipmj.experiments.robust_tables`), and
:func:`draw`, if asked, the ``robust`` figure (:mod:`slipmj.figures.robust`).

The members are not stored as chunks: on the closed form the whole 125-member set takes
seconds, so a resumed run recomputes them.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from slipmj.experiments import robust, robust_tables

ROBUST_FIGURE = "robust"


def add_worst_case(exp, groups) -> list:
    """The groups with the worst-case columns (:data:`slipmj.experiments.robust.WORST_COLUMNS`)
    in their results' extras: results.csv writes them, :func:`worst_of` reads them."""
    uset = exp.uncertainty
    kp, ki = exp.gains()
    out = []
    for g in groups:
        w = robust.worst_case(
            g.controller, kp, ki, uset, exp.duration, method=exp.method, dt=exp.dt
        )
        result = dataclasses.replace(
            g.result, extras={**g.result.extras, **robust_tables.worst_extras(w)}
        )
        out.append(dataclasses.replace(g, result=result))
    return out


def worst_of(exp, group) -> robust.WorstCase:
    """The :class:`~slipmj.experiments.robust.WorstCase` held in ``group``'s extras."""
    r, x = group.result, group.result.extras
    on_front = np.flatnonzero(np.asarray(x["robust_pareto"], bool))
    front = on_front[
        np.lexsort((np.asarray(x["tsd_worst"])[on_front], np.asarray(x["mnf_worst"])[on_front]))
    ]
    return robust.WorstCase(
        group.controller.name,
        r.kp,
        r.ki,
        np.asarray(x["mnf_worst"]),
        np.asarray(x["tsd_worst"]),
        np.asarray(x["stops_all"], bool),
        np.asarray(x["worst_member_mnf"], np.int64),
        np.asarray(x["worst_member_tsd"], np.int64),
        front,
        exp.uncertainty.members,
    )


def write_tables(exp, folder, groups) -> list[str]:
    """Writes robust_pareto.csv and members.csv of ``groups`` (after
    :func:`add_worst_case`); returns their names."""
    worsts = [worst_of(exp, g) for g in groups]
    pareto = "".join(
        robust_tables.robust_pareto_table(w, g.case.index, g.label, header=not k)
        for k, (g, w) in enumerate(zip(groups, worsts))
    )
    members = "".join(
        robust_tables.members_table(
            w,
            exp.uncertainty,
            exp.duration,
            case=g.case.index,
            label=g.label,
            header=not k,
            method=exp.method,
            dt=exp.dt,
        )
        for k, (g, w) in enumerate(zip(groups, worsts))
    )
    folder.write_table(robust_tables.ROBUST_PARETO, pareto)
    folder.write_table(robust_tables.MEMBERS, members)
    return [robust_tables.ROBUST_PARETO, robust_tables.MEMBERS]


def draw(exp, groups, fig_dir) -> list[Path]:
    """The robust figure (:mod:`slipmj.figures.robust`) if ``exp.figures`` names it."""
    if ROBUST_FIGURE not in exp.figures or exp.uncertainty is None:
        return []
    from slipmj.figures.canvas import save_figure
    from slipmj.figures.robust import build_robust

    bounds = (exp.bounds.max_force, exp.bounds.max_slip) if exp.bounds else None
    studies = []
    for g in groups:
        w = worst_of(exp, g)
        i = robust.chosen_pair(w, bounds)
        cloud = robust.member_table(
            g.controller,
            w.kp[i : i + 1],
            w.ki[i : i + 1],
            exp.uncertainty,
            exp.duration,
            method=exp.method,
            dt=exp.dt,
        )
        price = robust.price_of_robustness(
            g.result.mnf, g.result.tsd, w, _slips(g.result.tsd, w.tsd_worst)
        )
        studies.append(robust.RobustStudy(g.controller.name, g.result, w, price, i, cloud))
    from slipmj.figures.captions import settings

    ranges = [
        f"{key} {v['min']:g} to {v['max']:g} ({v['num']} values)"
        if isinstance(v, dict) and {"min", "max", "num"} <= set(v)
        else f"{key} {v}"
        for key, v in exp.uncertainty.spec.to_dict().items()
    ]
    note = f"Uncertainty set: {', '.join(ranges)}. Nominal run: " + settings(exp, groups)
    fig = build_robust(studies, title=f"{exp.name}: {exp.description}", note=note)
    return [save_figure(fig, Path(fig_dir) / f"{ROBUST_FIGURE}.png")]


def _slips(*tsds) -> np.ndarray:
    """Slip bounds spanning the fronts' TSD range, log-spaced, m."""
    values = np.concatenate([np.asarray(t, float) for t in tsds])
    values = values[np.isfinite(values) & (values > 0)]
    if values.size == 0:
        return np.geomspace(0.01, 1.0, 41)
    return np.geomspace(values.min(), values.max(), 41)
