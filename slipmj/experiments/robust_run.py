"""The robust part of a run: what an experiment with ``uncertainty:`` adds to its folder.

The runner computes the nominal plant's chunks as for any sweep; then, for each
controller, :func:`add_worst_case` streams the set's members over the same gain grid
(:func:`slipmj.core.robust.worst_case`, one member's metrics in memory at a time), adds
the worst-case columns to the group's results (results.csv), and writes
``robust_pareto.csv`` and ``members.csv`` (:mod:`slipmj.experiments.robust_tables`) and,
if asked, the ``robust`` figure (:mod:`slipmj.figures.robust`).

The members are not stored as chunks: on the closed form the whole 125-member set takes
seconds, so a resumed run recomputes them.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from slipmj.core import robust
from slipmj.experiments import robust_tables

ROBUST_FIGURE = "robust"


def add_worst_case(exp, groups) -> tuple[list, dict]:
    """The groups with the worst-case columns in their results' extras, and the
    :class:`~slipmj.core.robust.WorstCase` of each, keyed by controller name."""
    uset = exp.uncertainty
    kp, ki = exp.gains()
    out, worsts = [], {}
    for g in groups:
        w = robust.worst_case(g.controller, kp, ki, uset, exp.duration, method=exp.method,
                              dt=exp.dt)
        worsts[g.controller.name] = w
        result = dataclasses.replace(g.result,
                                     extras={**g.result.extras, **robust_tables.worst_extras(w)})
        out.append(dataclasses.replace(g, result=result))
    return out, worsts


def write(exp, folder, groups, *, figures: bool = True) -> tuple[list, list[str], list[Path]]:
    """Adds the worst case to ``groups``, writes the robust tables (and the robust figure
    when ``exp.figures`` names it); returns the new groups, the table names written and
    the figure paths."""
    groups, worsts = add_worst_case(exp, groups)
    pareto = "".join(robust_tables.robust_pareto_table(worsts[g.controller.name], g.case.index,
                                                       g.label, header=not k)
                     for k, g in enumerate(groups))
    members = "".join(robust_tables.members_table(worsts[g.controller.name], exp.uncertainty,
                                                  exp.duration, case=g.case.index,
                                                  label=g.label, header=not k,
                                                  method=exp.method, dt=exp.dt)
                      for k, g in enumerate(groups))
    folder.write_table(robust_tables.ROBUST_PARETO, pareto)
    folder.write_table(robust_tables.MEMBERS, members)
    drawn: list[Path] = []
    if figures and ROBUST_FIGURE in exp.figures:
        from slipmj.analysis.robust_study import RobustStudy, chosen_pair
        from slipmj.figures.canvas import save_figure
        from slipmj.figures.robust import build_robust

        bounds = (exp.bounds.max_force, exp.bounds.max_slip) if exp.bounds else None
        studies = []
        for g in groups:
            w = worsts[g.controller.name]
            i = chosen_pair(w, bounds)
            cloud = robust.member_table(g.controller, w.kp[i:i + 1], w.ki[i:i + 1],
                                        exp.uncertainty, exp.duration, method=exp.method,
                                        dt=exp.dt)
            price = robust.price_of_robustness(g.result.mnf, g.result.tsd, w,
                                               _slips(g.result.tsd, w.tsd_worst))
            studies.append(RobustStudy(g.controller.name, g.result, w, price, i, cloud))
        path = Path(folder.figures_dir) / f"{ROBUST_FIGURE}.png"
        drawn.append(save_figure(build_robust(studies, title=f"{exp.name}: "
                                                            f"{exp.description}"), path))
    return groups, [robust_tables.ROBUST_PARETO, robust_tables.MEMBERS], drawn


def _slips(*tsds) -> np.ndarray:
    """Slip bounds spanning the fronts' TSD range, log-spaced, m."""
    values = np.concatenate([np.asarray(t, float) for t in tsds])
    values = values[np.isfinite(values) & (values > 0)]
    if values.size == 0:
        return np.geomspace(0.01, 1.0, 41)
    return np.geomspace(values.min(), values.max(), 41)
