"""The robust part of a run: what an experiment with ``uncertainty:`` adds to its folder.

The runner computes the nominal plant's chunks as for any sweep; then, for each
controller, :func:`add_worst_case` streams the set's members over the same gain grid
(:func:`slipmj.experiments.robust.worst_case`, one member's metrics in memory at a time) and adds
the worst-case columns to the group's results (results.csv); :func:`write_tables` writes
``robust_pareto.csv`` and ``members.csv`` (:mod:`slipmj.experiments.robust_tables`), and
:func:`build` the ``robust`` figure (:mod:`slipmj.figures.robust`), which a run draws if
its file names it (:mod:`slipmj.experiments.catalog`).

The worst case is computed in *member chunks* (:func:`member_chunks`: consecutive
members, about :data:`RUNS_PER_CHUNK` runs each), each stored in ``parts/`` as soon as it
is done (its fold, :func:`slipmj.experiments.robust.fold_members`) under a hash of
everything that determines it, like the nominal chunks: an interrupted robust run started
again reuses the stored member chunks and computes only the rest, and the folds joined in
member order (:func:`slipmj.experiments.robust.join`) equal the uninterrupted run's bit for
bit. The second pass for members.csv (every member at the front's distinct points,
:func:`members_text`) is small, recomputed, and shared out on the same pool.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import warnings
from dataclasses import dataclass

import numpy as np

from slipmj.core.groups import cases_in
from slipmj.errors import InputError
from slipmj.experiments import robust, robust_tables
from slipmj.experiments.pool import SerialPool

#: Bumped when a member chunk's part changes meaning, or the solvers' numbers change by
#: round-off (2: piecewise_exact.NUMERICS 2).
MEMBER_PART_FORMAT = 2
#: Runs (members x gain pairs) per member chunk: the paper grid's 44,681 pairs make 5
#: members a chunk (under a second on the closed form, about 7 CPU-seconds with lag for
#: both controllers). Small enough that 2 workers share the 81-member lag set evenly (17
#: tasks; with 22 members a chunk its 4 tasks of 23-36 s left one worker idle for a
#: quarter of the run: 88 s against 77 s, measured one after the other).
RUNS_PER_CHUNK = 250_000
#: members.csv's pass is split into at least this many slices of members per group.
MEMBER_SLICES = 8


@dataclass(frozen=True)
class MemberChunk:
    """Members ``[start, stop)`` of the set for one controller; ``key`` names its part."""

    controller: object
    start: int
    stop: int
    key: str


def load_robust(path, overrides=()):
    """The experiment file ``path`` with its ``--set`` ``overrides``
    (:func:`slipmj.experiments.schema.load`), which must have an ``uncertainty:`` set.

    Raises:
      InputError: the file does not load, or has no set (one line naming the file).
    """
    from slipmj.experiments import schema

    exp = schema.load(path, overrides)
    if exp.uncertainty is None:
        raise InputError(f"{path}: uncertainty: missing (expected a set of plants)")
    return exp


def member_chunks(exp, controller, kp, ki) -> list[MemberChunk]:
    """The member chunks of ``controller``'s worst case, in member order."""
    members = exp.uncertainty.members
    per = max(1, RUNS_PER_CHUNK // max(1, kp.size))
    ident_base = {
        "format": MEMBER_PART_FORMAT,
        "what": "robust members",
        "controller": controller.name if controller.builtin else controller.fingerprint(),
        "duration": exp.duration,
        "method": exp.method.value,
        "dt": exp.dt,
        "gains": hashlib.sha256(kp.tobytes() + ki.tobytes()).hexdigest(),
    }
    out = []
    for start in range(0, len(members), per):
        stop = min(start + per, len(members))
        ident = {
            **ident_base,
            "start": start,
            "plants": [dataclasses.asdict(m.plant) for m in members[start:stop]],
        }
        key = hashlib.sha256(json.dumps(ident, sort_keys=True).encode()).hexdigest()[:20]
        out.append(MemberChunk(controller, start, stop, key))
    return out


def _verify(part: dict, chunk: MemberChunk, n: int) -> str | None:
    """Why a stored member chunk cannot be ``chunk``'s fold over ``n`` pairs, or None."""
    for k in robust.FOLDED:
        if k not in part or part[k].shape != (n,) or part[k].dtype.kind not in "fiub":
            return f"incomplete or damaged (no {n} values of {k})"
    for k in ("worst_member_mnf", "worst_member_tsd"):
        who = part[k]
        if np.any((who < chunk.start) | (who >= chunk.stop)):
            return f"{k} names members outside {chunk.start}..{chunk.stop - 1}"
    return None


def compute_member_chunks(exp, kp, ki, chunks: list[MemberChunk]) -> list[dict[str, np.ndarray]]:
    """The folds of member chunks of the same members (one per controller) over the whole
    gain grid ``kp``, ``ki``, solved together (:func:`slipmj.experiments.robust.fold_many`);
    runs on a pool's worker too."""
    first = chunks[0]
    return robust.fold_many(
        [c.controller for c in chunks],
        kp,
        ki,
        exp.uncertainty.members[first.start : first.stop],
        first.start,
        exp.duration,
        method=exp.method,
        dt=exp.dt,
        run=robust.run_member,
    )


def fold(exp, controllers, kp, ki, folder=None, pool=None) -> list[dict[str, np.ndarray]]:
    """Each of ``controllers``' fold over every member, chunk by chunk; with a run
    ``folder``, stored member chunks that verify are reused and the others stored as each
    is done; ``pool`` (:mod:`slipmj.experiments.pool`, default this process) computes
    them, the controllers' chunks of the same members in one task."""
    plans = [member_chunks(exp, c, kp, ki) for c in controllers]
    parts: dict[tuple[int, int], dict] = {}
    for ci, chunks in enumerate(plans):
        for k, chunk in enumerate(chunks):
            if folder is None:
                break
            part, why = folder.load_part(chunk.key)
            if part is not None:
                why = _verify(part, chunk, kp.size)
            if why is not None:
                warnings.warn(
                    f"{folder.part_path(chunk.key)}: {why}; computing it again", stacklevel=2
                )
            elif part is not None:
                parts[ci, k] = part
    tasks, owners = [], []
    for k in range(len(plans[0])):
        todo = [ci for ci in range(len(controllers)) if (ci, k) not in parts]
        if todo:
            tasks.append((exp, kp, ki, [plans[ci][k] for ci in todo]))
            owners.append([(ci, k) for ci in todo])
    for j, folds in (pool or SerialPool()).run(compute_member_chunks, tasks):
        assert isinstance(folds, list)  # compute_member_chunks' list of folds
        for (ci, k), part in zip(owners[j], folds):
            if folder is not None:
                folder.save_part(plans[ci][k].key, part)  # stored at once: a rerun resumes
            parts[ci, k] = part
    out = []
    for ci, chunks in enumerate(plans):
        total = parts[ci, 0]
        for k in range(1, len(chunks)):
            total = robust.join(total, parts[ci, k])
        out.append(total)
    return out


def add_worst_case(work, groups, folder=None, pool=None) -> list:
    """The groups with the worst-case columns (:data:`slipmj.experiments.robust.WORST_COLUMNS`)
    in their results' extras: results.csv writes them, :func:`worst_of` reads them.
    ``work``: the run's :class:`~slipmj.experiments.plan.RunPlan`; ``folder``: the run
    folder whose ``parts/`` keeps the member chunks, ``pool`` where they are computed
    (:func:`fold`)."""
    exp, (kp, ki) = work.exp, work.gains
    uset = exp.uncertainty
    controllers = list(dict.fromkeys(g.controller for g in groups))
    folds = dict(zip(controllers, fold(exp, controllers, kp, ki, folder, pool)))
    out = []
    for g in groups:
        w = robust.from_folded(g.controller, kp, ki, uset.members, folds[g.controller])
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


def _member_rows(exp, controller, kp, ki, start: int, stop: int, cells: dict) -> str:
    """members.csv's rows of members ``[start, stop)`` of the set at the gains ``kp, ki``
    (:func:`slipmj.experiments.robust.member_table`, then
    :func:`slipmj.experiments.robust_tables.members_rows` with ``cells``, the group's
    case, label and controller name); runs on a pool's worker too."""
    t = robust.member_table(
        controller,
        kp,
        ki,
        exp.uncertainty.members[start:stop],
        exp.duration,
        method=exp.method,
        dt=exp.dt,
    )
    t = dataclasses.replace(t, member=t.member + start)
    return robust_tables.members_rows(t, exp.uncertainty, kp, ki, **cells)


def members_text(exp, groups, worsts, pool=None) -> str:
    """members.csv: for each group, every member at its robust front's distinct points
    (:func:`slipmj.experiments.robust_tables.distinct_front`), a second pass over the
    members computed (and formatted) on ``pool`` in slices of members (about
    :data:`RUNS_PER_CHUNK` runs, at least :data:`MEMBER_SLICES` slices a group, so that a
    pool's workers share it: on the 81-member lag set it is some 9 CPU-seconds), joined
    in group and member order."""
    members = exp.uncertainty.members
    tasks = []
    for g, w in zip(groups, worsts):
        at = robust_tables.distinct_front(w)
        cells = {"case": g.case.index, "label": g.label, "controller": w.controller}
        per = min(max(1, RUNS_PER_CHUNK // max(1, at.size)), -(-len(members) // MEMBER_SLICES))
        for start in range(0, len(members), per):
            stop = min(start + per, len(members))
            tasks.append((exp, g.controller, w.kp[at], w.ki[at], start, stop, cells))
    rows: list[str] = [""] * len(tasks)
    for j, text in (pool or SerialPool()).run(_member_rows, tasks):
        assert isinstance(text, str)
        rows[j] = text
    return robust_tables.members_header(exp.uncertainty) + "".join(rows)


def write_tables(exp, folder, groups, pool=None) -> list[str]:
    """Writes robust_pareto.csv and members.csv of ``groups`` (after
    :func:`add_worst_case`), members.csv's pass computed on ``pool``
    (:func:`members_text`); returns their names."""
    worsts = [worst_of(exp, g) for g in groups]
    pareto = "".join(
        robust_tables.robust_pareto_table(w, g.case.index, g.label, header=not k)
        for k, (g, w) in enumerate(zip(groups, worsts))
    )
    folder.write_table(robust_tables.ROBUST_PARETO, pareto)
    folder.write_table(robust_tables.MEMBERS, members_text(exp, groups, worsts, pool))
    return [robust_tables.ROBUST_PARETO, robust_tables.MEMBERS]


def build(exp, groups):
    """The robust figure (:mod:`slipmj.figures.robust`) of a run's ``groups``: for each
    controller its nominal and robust fronts, the price of robustness and the cloud of
    the set's members at the pair its bounds choose."""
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
    from slipmj.experiments.catalog import view_of
    from slipmj.figures.captions import settings

    ranges = [
        f"{key} {v['min']:g} to {v['max']:g} ({v['num']} values)"
        if isinstance(v, dict) and {"min", "max", "num"} <= set(v)
        else f"{key} {v}"
        for key, v in exp.uncertainty.spec.to_dict().items()
    ]
    plants = [c.plant for c in cases_in(groups)]
    note = f"Uncertainty set: {', '.join(ranges)}. Nominal run: " + settings(
        view_of(exp), plants, groups
    )
    return build_robust(studies, title=f"{exp.name}: {exp.description}", note=note)


def _slips(*tsds) -> np.ndarray:
    """Slip bounds spanning the fronts' TSD range, log-spaced, m."""
    values = np.concatenate([np.asarray(t, float) for t in tsds])
    values = values[np.isfinite(values) & (values > 0)]
    if values.size == 0:
        return np.geomspace(0.01, 1.0, 41)
    return np.geomspace(values.min(), values.max(), 41)
