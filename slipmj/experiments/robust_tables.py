"""The tables of a robust run (an experiment with ``uncertainty:``).

* ``results.csv`` keeps one row per gain pair with the nominal plant's metrics and adds the
  worst-case columns (:data:`slipmj.experiments.robust.WORST_COLUMNS`, through the result's
  extras: :func:`worst_extras`);
* ``robust_pareto.csv`` (:func:`robust_pareto_table`): the robust front, ``mnf`` and ``tsd``
  being the worst case, as ``slipmj feasible`` reads it;
* ``members.csv`` (:func:`members_header`, :func:`members_rows`): every member's own
  MNF, TSD and stop time at the robust front's distinct points (one gain pair per
  distinct worst case, the smallest K_I; MPI's front holds thousands of tied pairs),
  with the member's plant values.
"""

from __future__ import annotations

import csv
import io

import numpy as np

from slipmj.core.pareto import quantize
from slipmj.experiments import robust
from slipmj.experiments.tables import column_texts, csv_lines
from slipmj.experiments.uncertainty import UncertaintySet

ROBUST_PARETO = "robust_pareto.csv"
MEMBERS = "members.csv"


def judged_front(folder) -> tuple[list[dict], int | None]:
    """The front a finished run's gains are judged by, as ``slipmj feasible`` and the
    report read it from ``folder`` (a :class:`~slipmj.experiments.store.RunFolder`): a
    robust run's robust_pareto.csv (MNF and TSD the worst case over the set) and the
    number of members of the set (None when the front is empty); else pareto.csv (the
    run's plant) and None."""
    from slipmj.experiments.store import PARETO

    if folder.expects(ROBUST_PARETO):
        rows = folder.read_table(ROBUST_PARETO)
        return rows, (int(rows[0]["members"]) if rows else None)
    return folder.read_table(PARETO), None


def worst_extras(worst: robust.WorstCase) -> dict[str, np.ndarray]:
    """The worst-case columns as a RunResult's extras (results.csv writes extras)."""
    return dict(worst.columns())


def distinct_front(worst: robust.WorstCase) -> np.ndarray:
    """The robust front's indices, one per distinct (mnf_worst, tsd_worst), smallest K_I."""
    f = worst.front
    if f.size == 0:
        return f
    pts = quantize(worst.points()[f])
    order = np.lexsort((worst.ki[f], pts[:, 1], pts[:, 0]))
    pts, f = pts[order], f[order]
    first = np.ones(f.size, bool)
    first[1:] = np.any(pts[1:] != pts[:-1], axis=1)
    return f[first]


def robust_pareto_table(
    worst: robust.WorstCase, case: int = 0, label: str = "", *, header: bool = True
) -> str:
    """robust_pareto.csv text: the robust front by increasing worst MNF."""
    out = io.StringIO()
    if header:
        csv.writer(out, lineterminator="\n").writerow(
            [
                "case",
                "label",
                "controller",
                "rank",
                "kp",
                "ki",
                "mnf",
                "tsd",
                "stops_all",
                "worst_member_mnf",
                "worst_member_tsd",
                "members",
            ]
        )
    f = worst.front
    n = f.size
    cols = [
        column_texts(np.arange(n)),
        *(
            column_texts(a[f])
            for a in (
                worst.kp,
                worst.ki,
                worst.mnf_worst,
                worst.tsd_worst,
                worst.stops_all,
                worst.worst_member_mnf,
                worst.worst_member_tsd,
            )
        ),
        [str(len(worst.members))] * n,
    ]
    out.write(csv_lines([case, label, worst.controller], cols))
    return out.getvalue()


def members_header(uset: UncertaintySet) -> str:
    """members.csv's header line."""
    out = io.StringIO()
    cols = ["case", "label", "controller", "member", *(f"plant.{k}" for k in uset.keys)]
    csv.writer(out, lineterminator="\n").writerow([*cols, "kp", "ki", "mnf", "tsd", "stop_time"])
    return out.getvalue()


def members_rows(
    t: robust.MemberTable,
    uset: UncertaintySet,
    kp: np.ndarray,
    ki: np.ndarray,
    *,
    case: int = 0,
    label: str = "",
    controller: str = "",
) -> str:
    """members.csv's rows of ``t``: members at the gains ``kp, ki`` (N s/m, N/m; the
    robust front's distinct points, :func:`distinct_front`), from the second pass over
    the members (:func:`slipmj.experiments.robust.member_table`, whose ``pair`` indexes
    ``kp, ki`` and ``member`` the set's members)."""
    # The table is member-major over the same pairs: each member's own cells (its number
    # and plant values) and each pair's gains are formatted once and repeated.
    seen = np.unique(t.member)
    values = np.array([[dict(uset.members[j].values)[k] for k in uset.keys] for j in seen])
    own = [column_texts(seen), *(column_texts(v) for v in values.reshape(seen.size, -1).T)]
    per_member = dict(zip(seen.tolist(), (",".join(c) for c in zip(*own))))
    gains = np.array([",".join(c) for c in zip(column_texts(kp), column_texts(ki))], dtype=object)
    cols = [
        [per_member[j] for j in t.member.tolist()],
        gains[t.pair].tolist(),
        *(column_texts(a) for a in (t.mnf, t.tsd, t.stop_time)),
    ]
    return csv_lines([case, label, controller], cols)
