"""Feasible gains (paper Sec. V, Fig. 15).

Bounds on the normal force the gripper may apply (``max_force``, N) and on the slip
the body can afford (``max_slip``, its length, m) form a rectangle in the MNF/TSD
plane. Every Pareto-optimal gain pair whose (MNF, TSD) lies inside is feasible; if no
point of the front is inside, slip suppression is impossible for those bounds (for
this initial velocity, mass and friction), since a point of the front dominates every
other gain pair.

"Best first" orders the feasible pairs by their margin
``max(MNF / max_force, TSD / max_slip)``: the pair that leaves the largest fraction
of both budgets unused comes first. When the front misses the rectangle, the
smallest such ratio over the front (> 1) says by which common factor both bounds
would have to grow.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from slipmj.errors import InputError


@dataclass(frozen=True)
class Feasibility:
    """Result of :func:`analyse` for one Pareto front.

    Attributes:
      feasible: True if some front point satisfies both bounds.
      gains: the feasible points, best first: dicts with kp, ki, mnf, tsd, margin.
      scale: min over the front of max(MNF/max_force, TSD/max_slip); <= 1 iff feasible.
      nearest: the front point achieving ``scale`` (dict as in ``gains``), None if empty.
      force_needed: smallest MNF on the front with TSD <= max_slip, N (None: none reaches it).
      slip_needed: smallest TSD on the front with MNF <= max_force, m (None: none reaches it).
    """

    max_force: float
    max_slip: float
    feasible: bool
    gains: list = field(default_factory=list)
    scale: float | None = None
    nearest: dict | None = None
    force_needed: float | None = None
    slip_needed: float | None = None

    def to_dict(self) -> dict:
        return asdict(self)


def analyse(kp, ki, mnf, tsd, *, max_force: float, max_slip: float) -> Feasibility:
    """Feasible Pareto-optimal gains inside MNF <= max_force, TSD <= max_slip.

    Args:
      kp, ki, mnf, tsd: the front (or any set of gain pairs), each ``(n,)``; rows with
        a NaN are ignored.
      max_force: bound on MNF, N (> 0).
      max_slip: bound on TSD, m (> 0).
    """
    if not (max_force > 0 and max_slip > 0):
        raise InputError(
            f"bounds: expected max_force > 0 N and max_slip > 0 m, got "
            f"{max_force!r} and {max_slip!r}"
        )
    kp, ki, mnf, tsd = (np.asarray(a, dtype=float) for a in (kp, ki, mnf, tsd))
    ok = np.isfinite(mnf) & np.isfinite(tsd)
    kp, ki, mnf, tsd = kp[ok], ki[ok], mnf[ok], tsd[ok]
    if mnf.size == 0:
        return Feasibility(max_force, max_slip, False)
    margin = np.maximum(mnf / max_force, tsd / max_slip)

    def row(i):
        return {
            "kp": float(kp[i]),
            "ki": float(ki[i]),
            "mnf": float(mnf[i]),
            "tsd": float(tsd[i]),
            "margin": float(margin[i]),
        }

    inside = np.flatnonzero((mnf <= max_force) & (tsd <= max_slip))
    inside = inside[np.lexsort((mnf[inside], margin[inside]))]
    best = int(np.lexsort((mnf, margin))[0])
    slip_ok, force_ok = tsd <= max_slip, mnf <= max_force
    return Feasibility(
        max_force,
        max_slip,
        bool(inside.size),
        [row(i) for i in inside],
        float(margin[best]),
        row(best),
        float(mnf[slip_ok].min()) if slip_ok.any() else None,
        float(tsd[force_ok].min()) if force_ok.any() else None,
    )


def describe(
    f: Feasibility, title: str = "", *, limit: int | None = None, members: int | None = None
) -> str:
    """The plain-language verdict, several lines; at most ``limit`` gain rows.

    ``members``: the front is a robust one (:mod:`slipmj.experiments.robust`), its MNF and TSD
    the worst case over this many plants; the verdict then speaks of the set.
    """
    bounds = f"MNF <= {f.max_force:g} N and TSD <= {f.max_slip:g} m"
    head = f"{title}: " if title else ""
    robust = members is not None
    if f.feasible:
        rows = _same_run_groups(f.gains)
        what = (
            f"robust Pareto-optimal gain pair(s) whose worst case over {members} plants "
            f"lies inside {bounds}"
            if robust
            else f"Pareto-optimal gain pair(s) inside {bounds}"
        )
        lines = [
            f"{head}{len(f.gains)} {what}, best first"
            f" (K_I ranges: every K_I listed gives the same MNF and TSD):",
            f"  {'K_P (N s/m)':>12} {'K_I (N/m)':>14} {'MNF (N)':>10} {'TSD (m)':>11} "
            f"{'margin':>7}",
        ]
        # Said in the output itself: the column is not a standard term.
        legend = (
            "  margin = max(MNF / max_force, TSD / max_slip), the larger share of a "
            "budget the pair uses"
        )
        for g, kis in rows[:limit]:
            ki = f"{kis[0]:g}" if len(kis) == 1 else f"{kis[0]:g}-{kis[-1]:g} ({len(kis)})"
            lines.append(
                f"  {g['kp']:12g} {ki:>14} {g['mnf']:10.6g} {g['tsd']:11.6g} {g['margin']:7.3f}"
            )
        if limit is not None and len(rows) > limit:
            lines.append(f"  ... and {len(rows) - limit} more rows (--limit 0 lists all)")
        lines.append(legend)
        return "\n".join(lines)
    if f.nearest is None:
        return f"{head}slip suppression is impossible: no finite MNF/TSD point to judge"
    n = f.nearest
    lines = [
        f"{head}slip suppression is impossible for this set ({members} plants) with "
        f"{bounds}: the worst cases of the robust Pareto front miss the feasible rectangle."
        if robust
        else f"{head}slip suppression is impossible for {bounds}: the Pareto front misses the "
        f"feasible rectangle.",
        f"  closest point: K_P = {n['kp']:g} N s/m, K_I = {n['ki']:g} N/m with MNF "
        f"{n['mnf']:.4g} N and TSD {n['tsd']:.4g} m; both bounds would have to grow "
        f"x{f.scale:.3g}.",
    ]
    lines.append(
        f"  with TSD <= {f.max_slip:g} m the front needs MNF >= {f.force_needed:.4g} N"
        if f.force_needed is not None
        else f"  no gain pair on the grid reaches TSD <= {f.max_slip:g} m"
    )
    lines.append(
        f"  with MNF <= {f.max_force:g} N the front slips at least TSD = {f.slip_needed:.4g} m"
        if f.slip_needed is not None
        else f"  every gain pair on the grid needs MNF > {f.max_force:g} N"
    )
    return "\n".join(lines)


def _same_run_groups(gains: list) -> list:
    """Consecutive gain rows with the same K_P, MNF and TSD as ``(first row, [K_I...])``.

    MPI whose PI output peaks at t = 0 holds K_P v0 whatever K_I is, so a whole range of
    K_I gives one and the same run.
    """
    groups: list[tuple[dict, list]] = []
    for g in gains:
        if groups and all(groups[-1][0][k] == g[k] for k in ("kp", "mnf", "tsd")):
            groups[-1][1].append(g["ki"])
        else:
            groups.append((g, [g["ki"]]))
    return groups


def analyse_fronts(rows, *, max_force: float, max_slip: float, controller=None, label=None):
    """Feasibility of each (variation, controller) front in ``rows``.

    Args:
      rows: the rows of a run's ``pareto.csv`` (dicts with case, label, controller, kp,
        ki, mnf, tsd), as :meth:`slipmj.experiments.store.RunFolder.pareto_rows` reads them.
      controller, label: keep only the fronts of this controller / variation label.

    Returns a list of ``(group, Feasibility)``, ``group`` a dict of case, label, controller,
    in the order the fronts first appear.
    """
    groups: dict[tuple, list] = {}
    for r in rows:
        groups.setdefault((r["case"], r["label"], r["controller"]), []).append(r)
    out = []
    for (case, lab, ctrl), sel in groups.items():
        if (controller is not None and ctrl != controller) or (label is not None and lab != label):
            continue
        f = analyse(
            [r["kp"] for r in sel],
            [r["ki"] for r in sel],
            [r["mnf"] for r in sel],
            [r["tsd"] for r in sel],
            max_force=max_force,
            max_slip=max_slip,
        )
        out.append(({"case": case, "label": lab, "controller": ctrl}, f))
    return out
