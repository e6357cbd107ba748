"""Worst case of every gain pair over an uncertainty set, and what robustness costs.

For gains ``(K_P, K_I)`` and a set of plants (:mod:`slipmj.experiments.uncertainty`) the gripper
must keep the force and the slip inside their bounds whatever member it meets, so what
counts is

    mnf_worst = max over members of MNF (N),   tsd_worst = max over members of TSD (m),

with ``stops_all`` (every member stops within the run) and ``worst_member_mnf`` /
``worst_member_tsd`` (the index of the member that gives each worst value; the first one
on a tie). The *robust front* is the Pareto front of ``(mnf_worst, tsd_worst)``: a gain
pair off it is beaten, on both worst cases, by one on it.

Members are run one after the other over the whole gain grid and folded into running
maxima (:func:`worst_case`), so memory is one member's metrics, never the set's. A member
that diverged (NaN) makes the pair's worst case NaN: such a pair is on no front.

The *price of robustness* (:func:`price_of_robustness`) compares, for each slip bound S,
the least force any gain pair needs when the plant is known (``min MNF`` with ``TSD <= S``
on the nominal plant) with the least worst-case force when it is only known to lie in the
set (``min mnf_worst`` with ``tsd_worst <= S``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slipmj import simulation
from slipmj.core.choices import Method
from slipmj.core.controllers import builtin
from slipmj.core.feasible import Feasibility, analyse
from slipmj.core.pareto import pareto_front
from slipmj.core.plant import NOMINAL_DURATION
from slipmj.core.results import RunResult
from slipmj.errors import InputError, NotApplicableError
from slipmj.experiments.uncertainty import Member, UncertaintySet

#: Columns of the worst case, as results.csv writes them after the nominal ones.
WORST_COLUMNS = (
    "mnf_worst",
    "tsd_worst",
    "stops_all",
    "worst_member_mnf",
    "worst_member_tsd",
    "robust_pareto",
)


@dataclass(frozen=True)
class WorstCase:
    """The worst case of ``n`` gain pairs over a set's members.

    Attributes, each ``(n,)`` unless said:
      kp, ki: the gains, N s/m and N/m.
      mnf_worst: the largest MNF over the members, N (NaN if a member diverged).
      tsd_worst: the largest TSD over the members, m (NaN if a member diverged).
      stops_all: every member stopped within the run.
      worst_member_mnf, worst_member_tsd: index into ``members`` of the member giving
        each worst value (the first on a tie), int.
      front: indices of the robust Pareto front, by increasing mnf_worst.
      members: the set's members, ``(n_members,)``.
      controller: the controller's name ("pi", "mpi", or a user's class).
    """

    controller: str
    kp: np.ndarray
    ki: np.ndarray
    mnf_worst: np.ndarray
    tsd_worst: np.ndarray
    stops_all: np.ndarray
    worst_member_mnf: np.ndarray
    worst_member_tsd: np.ndarray
    front: np.ndarray
    members: tuple[Member, ...]

    @property
    def n(self) -> int:
        return int(self.kp.shape[0])

    def points(self) -> np.ndarray:
        """``(n, 2)``: (mnf_worst, tsd_worst) of every pair."""
        return np.column_stack([self.mnf_worst, self.tsd_worst])

    def columns(self) -> dict[str, np.ndarray]:
        """The :data:`WORST_COLUMNS` as arrays ``(n,)``."""
        on_front = np.zeros(self.n, bool)
        on_front[self.front] = True
        return {
            "mnf_worst": self.mnf_worst,
            "tsd_worst": self.tsd_worst,
            "stops_all": self.stops_all,
            "worst_member_mnf": self.worst_member_mnf,
            "worst_member_tsd": self.worst_member_tsd,
            "robust_pareto": on_front,
        }


def _name(controller) -> str:
    return str(getattr(controller, "value", controller))


def run_member(
    controller,
    kp,
    ki,
    member: Member,
    duration: float = NOMINAL_DURATION,
    *,
    method: Method | str = Method.AUTO,
    dt: float | None = None,
):
    """One member's :class:`~slipmj.core.results.RunResult` over the gains (1-D model)."""
    return simulation.simulate(
        "1d", controller, kp, ki, member.plant, duration, method=method, dt=dt, force=True
    )


#: :func:`run_member` itself (a caller's own ``run``, or a wrapper of it, is called as given).
_RUN_1D = run_member


def worst_case(
    controller,
    kp,
    ki,
    members: UncertaintySet | tuple[Member, ...],
    duration: float = NOMINAL_DURATION,
    *,
    method: Method | str = Method.AUTO,
    dt: float | None = None,
    progress=None,
    run=run_member,
) -> WorstCase:
    """The worst case of every gain pair over ``members``, streamed member by member.

    Args:
      controller: "pi", "mpi", or a user's controller (as :func:`slipmj.simulate`).
      kp, ki: gains, N s/m and N/m, ``(n,)``.
      members: an :class:`~slipmj.experiments.uncertainty.UncertaintySet` or its members.
      duration: run length, s.
      method, dt: the 1-D solver and its step (as :func:`slipmj.simulate`).
      progress: optional ``progress(members_done, members_total)``.
      run: ``run(controller, kp, ki, member, duration, method=, dt=)`` -> RunResult; the
        1-D model by default (a test or a caller may pass another model).
    """
    members = tuple(members.members if isinstance(members, UncertaintySet) else members)
    if not members:
        raise InputError("uncertainty: expected at least one member")
    kp, ki = (np.atleast_1d(np.asarray(g, dtype=float)) for g in (kp, ki))
    folded = fold_members(
        controller,
        kp,
        ki,
        members,
        duration=duration,
        method=method,
        dt=dt,
        progress=progress,
        run=run,
    )
    return from_folded(controller, kp, ki, members, folded)


#: The arrays of a fold over members (:func:`fold_members`), each ``(n,)``.
FOLDED = ("mnf_worst", "tsd_worst", "stops_all", "worst_member_mnf", "worst_member_tsd")


def fold_members(
    controller,
    kp,
    ki,
    members,
    start: int = 0,
    duration: float = NOMINAL_DURATION,
    *,
    method: Method | str = Method.AUTO,
    dt: float | None = None,
    progress=None,
    run=run_member,
) -> dict[str, np.ndarray]:
    """The running worst case over ``members`` (the set's members ``start``,
    ``start + 1``, ...), one member's metrics in memory at a time: the :data:`FOLDED`
    arrays, member numbers counted from the set's first. Folds of consecutive slices of
    a set, joined in order by :func:`join`, equal the fold of the whole set."""
    return fold_many(
        (controller,),
        kp,
        ki,
        members,
        start,
        duration,
        method=method,
        dt=dt,
        progress=progress,
        run=run,
    )[0]


def _closed_form_together(controllers, member: Member, ki, method, run) -> bool:
    """The built-in PI and MPI both on the closed form here, run by :func:`run_member`:
    solved in one call (:func:`slipmj.onedim.closed_form.metrics_of`)."""
    if run is not _RUN_1D or len(controllers) < 2:
        return False
    try:
        chosen = [simulation.resolve_method(method, member.plant, ki, c) for c in controllers]
    except NotApplicableError:
        return False
    return all(m is Method.CLOSED_FORM for m in chosen)


def fold_many(
    controllers,
    kp,
    ki,
    members,
    start: int = 0,
    duration: float = NOMINAL_DURATION,
    *,
    method: Method | str = Method.AUTO,
    dt: float | None = None,
    progress=None,
    run=run_member,
) -> list[dict[str, np.ndarray]]:
    """:func:`fold_members` of each of ``controllers`` over the same members, member by
    member: where the built-in PI and MPI both take the closed form they are solved
    together (the same bits, about half the work of two calls)."""
    from slipmj.onedim import closed_form

    kp, ki = (np.atleast_1d(np.asarray(g, dtype=float)) for g in (kp, ki))
    n = kp.shape[0]
    folds = []
    for _ in controllers:
        folds.append(
            {
                "mnf_worst": np.full(n, -np.inf),
                "tsd_worst": np.full(n, -np.inf),
                "stops_all": np.ones(n, bool),
                "worst_member_mnf": np.zeros(n, np.int64),
                "worst_member_tsd": np.zeros(n, np.int64),
            }
        )
    for j, member in enumerate(members, start=start):
        if _closed_form_together(controllers, member, ki, method, run):
            both = closed_form.metrics_of(
                [builtin(c) for c in controllers], kp, ki, member.plant, float(duration)
            )
            runs = [both[builtin(c)] for c in controllers]
        else:
            runs = []
            for c in controllers:
                r = run(c, kp, ki, member, duration, method=method, dt=dt)
                runs.append((r.mnf, r.tsd, r.stop_time))
        for acc, (r_mnf, r_tsd, r_stop) in zip(folds, runs):
            mnf, tsd = acc["mnf_worst"], acc["tsd_worst"]
            # NaN (a diverged run) wins and stays: "> or NaN" takes it, and nothing beats it.
            new_mnf = ~np.isnan(mnf) & ((r_mnf > mnf) | np.isnan(r_mnf))
            new_tsd = ~np.isnan(tsd) & ((r_tsd > tsd) | np.isnan(r_tsd))
            acc["mnf_worst"] = np.where(new_mnf, r_mnf, mnf)
            acc["tsd_worst"] = np.where(new_tsd, r_tsd, tsd)
            acc["worst_member_mnf"][new_mnf] = j
            acc["worst_member_tsd"][new_tsd] = j
            acc["stops_all"] &= np.isfinite(r_stop)
        if progress is not None:
            progress(j - start + 1, len(members))
    return folds


def join(earlier: dict[str, np.ndarray], later: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The fold of two consecutive slices of members (``earlier``'s members first): the
    rule of :func:`fold_members` with ``later``'s worst case as one member (a NaN stays,
    a tie keeps the earlier member)."""
    out = {}
    for value, who in (("mnf_worst", "worst_member_mnf"), ("tsd_worst", "worst_member_tsd")):
        a, b = earlier[value], later[value]
        new = ~np.isnan(a) & ((b > a) | np.isnan(b))
        out[value] = np.where(new, b, a)
        out[who] = np.where(new, later[who], earlier[who])
    out["stops_all"] = earlier["stops_all"] & later["stops_all"]
    return out


def from_folded(controller, kp, ki, members, folded: dict[str, np.ndarray]) -> WorstCase:
    """The :class:`WorstCase` of a fold over every member (its robust front found here)."""
    mnf, tsd = folded["mnf_worst"], folded["tsd_worst"]
    front = pareto_front(np.column_stack([mnf, tsd]))
    return WorstCase(
        _name(controller),
        kp,
        ki,
        mnf,
        tsd,
        np.asarray(folded["stops_all"], bool),
        np.asarray(folded["worst_member_mnf"], np.int64),
        np.asarray(folded["worst_member_tsd"], np.int64),
        front,
        tuple(members),
    )


@dataclass(frozen=True)
class MemberTable:
    """Every member's metrics at some gain pairs: arrays ``(n_members * n_pairs,)``,
    member-major; ``pair`` indexes the gains given."""

    member: np.ndarray
    pair: np.ndarray
    kp: np.ndarray
    ki: np.ndarray
    mnf: np.ndarray
    tsd: np.ndarray
    stop_time: np.ndarray


def member_table(
    controller,
    kp,
    ki,
    members,
    duration: float = NOMINAL_DURATION,
    *,
    method: Method | str = Method.AUTO,
    dt: float | None = None,
    run=run_member,
) -> MemberTable:
    """Each member's MNF, TSD and stop time at the gains ``kp, ki`` (e.g. the robust front).

    A second, small pass: the worst-case pass keeps no member's metrics.
    """
    members = tuple(members.members if isinstance(members, UncertaintySet) else members)
    kp, ki = (np.atleast_1d(np.asarray(g, dtype=float)) for g in (kp, ki))
    if (
        kp.size
        and np.all(kp >= 0)
        and _closed_form_everywhere(controller, members, ki, method, run)
    ):
        return _stacked_member_table(controller, kp, ki, members, duration)
    cols: dict[str, list] = {k: [] for k in ("member", "pair", "mnf", "tsd", "stop_time")}
    for j, member in enumerate(members):
        r = run(controller, kp, ki, member, duration, method=method, dt=dt)
        cols["member"].append(np.full(kp.size, j))
        cols["pair"].append(np.arange(kp.size))
        for k in ("mnf", "tsd", "stop_time"):
            cols[k].append(np.asarray(getattr(r, k), float))
    cat = {k: np.concatenate(v) if v else np.zeros(0) for k, v in cols.items()}
    return MemberTable(
        cat["member"].astype(np.int64),
        cat["pair"].astype(np.int64),
        kp[cat["pair"].astype(np.int64)],
        ki[cat["pair"].astype(np.int64)],
        cat["mnf"],
        cat["tsd"],
        cat["stop_time"],
    )


#: Runs (members x gain pairs) solved in one closed-form call of :func:`member_table`.
_STACKED_RUNS = 200_000


def _closed_form_everywhere(controller, members, ki, method, run) -> bool:
    """Every member runs ``controller`` on the closed form through :func:`run_member`."""
    if run is not _RUN_1D:
        return False
    try:
        chosen = {simulation.resolve_method(method, m.plant, ki, controller) for m in members}
    except NotApplicableError:
        return False
    return chosen == {Method.CLOSED_FORM}


def _stacked_member_table(controller, kp, ki, members, duration) -> MemberTable:
    """:func:`member_table` on the closed form, many members per call (each member's
    plant repeated over the gains: the same bits as one call per member)."""
    from slipmj.onedim import closed_form

    law = builtin(controller)
    per = max(1, _STACKED_RUNS // kp.size)
    cols: dict[str, list] = {"mnf": [], "tsd": [], "stop_time": []}
    for start in range(0, len(members), per):
        group = members[start : start + per]
        plants = closed_form.PlantArrays.stack([m.plant for m in group], kp.size)
        k = len(group)
        got = closed_form.metrics_of(
            (law,), np.tile(kp, k), np.tile(ki, k), plants, float(duration)
        )[law]
        for name, values in zip(cols, got):
            cols[name].append(values)
    pair = np.tile(np.arange(kp.size), len(members))
    return MemberTable(
        np.repeat(np.arange(len(members), dtype=np.int64), kp.size),
        pair,
        kp[pair],
        ki[pair],
        *(np.concatenate(cols[k]) for k in ("mnf", "tsd", "stop_time")),
    )


def force_needed(mnf, tsd, slips) -> np.ndarray:
    """For each slip bound in ``slips`` (m), the least ``mnf`` (N) among the pairs with
    ``tsd <= bound``; NaN where none reaches it. ``mnf, tsd``: ``(n,)``, NaN rows ignored."""
    mnf, tsd = np.asarray(mnf, float), np.asarray(tsd, float)
    ok = np.isfinite(mnf) & np.isfinite(tsd)
    mnf, tsd = mnf[ok], tsd[ok]
    slips = np.atleast_1d(np.asarray(slips, float))
    if mnf.size == 0:
        return np.full(slips.shape, np.nan)
    order = np.argsort(tsd, kind="stable")
    best = np.minimum.accumulate(mnf[order])  # least force among the k smallest slips
    k = np.searchsorted(tsd[order], slips, side="right")  # pairs with tsd <= bound
    return np.where(k > 0, best[np.maximum(k, 1) - 1], np.nan)


@dataclass(frozen=True)
class Price:
    """The price of robustness at slip bounds ``slip`` (m), each ``(k,)``: the least
    force with the plant known (``nominal``, N), with only the set known (``robust``, N),
    their difference ``extra`` (N) and ratio ``ratio`` (NaN where either is missing)."""

    slip: np.ndarray
    nominal: np.ndarray
    robust: np.ndarray

    @property
    def extra(self) -> np.ndarray:
        return self.robust - self.nominal

    @property
    def ratio(self) -> np.ndarray:
        return self.robust / self.nominal


def price_of_robustness(nominal_mnf, nominal_tsd, worst: WorstCase, slips) -> Price:
    """How much more force the robust choice needs than the nominal plant's, per slip
    bound in ``slips`` (m)."""
    slips = np.atleast_1d(np.asarray(slips, float))
    return Price(
        slips,
        force_needed(nominal_mnf, nominal_tsd, slips),
        force_needed(worst.mnf_worst, worst.tsd_worst, slips),
    )


def feasibility(worst: WorstCase, *, max_force: float, max_slip: float) -> Feasibility:
    """Robust feasible gains: the robust-front pairs whose worst case lies inside
    MNF <= ``max_force`` (N), TSD <= ``max_slip`` (m)
    (``describe(f, members=len(worst.members))`` says it in words)."""
    i = worst.front
    return analyse(
        worst.kp[i],
        worst.ki[i],
        worst.mnf_worst[i],
        worst.tsd_worst[i],
        max_force=max_force,
        max_slip=max_slip,
    )


# -- a study of one controller over a set, as the robust figure shows it ----------------


@dataclass(frozen=True)
class Adaptive:
    """A controller placed on the robust plane: its worst case at ``kp, ki`` over the
    members it ran on, and its cloud at the chosen pair."""

    name: str
    worst: WorstCase
    cloud: MemberTable
    members: int
    fixed: WorstCase  # the fixed gains' worst case over the same members


@dataclass(frozen=True)
class RobustStudy:
    controller: str
    nominal: RunResult
    worst: WorstCase
    price: Price
    chosen: int  # index into the gain grid
    cloud: MemberTable
    adaptive: Adaptive | None = None

    def summary(self) -> dict:
        """The figures of the study as JSON-ready numbers."""
        i, w = self.chosen, self.worst
        ok = np.isfinite(self.price.extra)

        def num(x):
            return float(x) if np.isfinite(x) else None

        out = {
            "controller": self.controller,
            "members": len(w.members),
            "pairs": w.n,
            "robust_front_pairs": int(w.front.size),
            "chosen": {
                "kp": float(w.kp[i]),
                "ki": float(w.ki[i]),
                "mnf_nominal": float(self.nominal.mnf[i]),
                "tsd_nominal": float(self.nominal.tsd[i]),
                "mnf_worst": float(w.mnf_worst[i]),
                "tsd_worst": float(w.tsd_worst[i]),
                "worst_member_mnf": w.members[w.worst_member_mnf[i]].label,
                "worst_member_tsd": w.members[w.worst_member_tsd[i]].label,
            },
            "price": [
                {"max_slip": float(s), "force_nominal": num(n), "force_robust": num(r)}
                for s, n, r in zip(self.price.slip, self.price.nominal, self.price.robust)
            ],
            "extra_force_median_N": num(np.median(self.price.extra[ok])) if ok.any() else None,
            "ratio_median": num(np.median(self.price.ratio[ok])) if ok.any() else None,
        }
        if self.adaptive is not None:
            a = self.adaptive
            save = savings(self)
            out["adaptive"] = {
                "name": a.name,
                "members": a.members,
                "beats_fixed": beats(self),
                "largest_saving": num(np.nanmax(save)) if np.isfinite(save).any() else None,
                "points": [
                    {
                        "kp": float(k),
                        "ki": float(q),
                        "mnf_worst": num(m),
                        "tsd_worst": num(t),
                        "stops_all": bool(st),
                        "saving": num(sv),
                    }
                    for k, q, m, t, st, sv in zip(
                        a.worst.kp,
                        a.worst.ki,
                        a.worst.mnf_worst,
                        a.worst.tsd_worst,
                        a.worst.stops_all,
                        save,
                    )
                ],
            }
        return out


def knee(worst: WorstCase) -> int:
    """The robust-front pair nearest the utopia point in log scale: least
    ``(mnf_worst / min) * (tsd_worst / min)`` over the front; the smallest K_I on a tie."""
    f = worst.front
    m, t = worst.mnf_worst[f], worst.tsd_worst[f]
    score = np.round(np.log(m / m.min()) + np.log(t / t.min()), 12)
    return int(f[np.lexsort((worst.ki[f], score))[0]])


#: An adaptive point beats the fixed gains if it needs this much less force than the
#: fixed gains' robust front at its worst TSD (a grid's steps alone make smaller gaps).
BEAT_MARGIN = 0.01


def savings(s: RobustStudy) -> np.ndarray:
    """Per adaptive point, ``1 - MNF / (least fixed-gain worst-case MNF with that worst
    TSD or less)`` over the same members: > 0 where the adaptive controller needs less
    force than any fixed gain pair of the grid for its slip; NaN where some member did
    not stop within its run, or no fixed pair slips that little."""
    if s.adaptive is None:
        return np.zeros(0)
    a, w = s.adaptive.worst, s.adaptive.fixed
    need = force_needed(w.mnf_worst, w.tsd_worst, a.tsd_worst)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = 1.0 - a.mnf_worst / need
    return np.where(a.stops_all, out, np.nan)


def beats(s: RobustStudy) -> int:
    """How many adaptive points need :data:`BEAT_MARGIN` less force than the fixed robust
    gains for the same worst-case slip (0: fixed gains are as good wherever it ran)."""
    return int(np.sum(savings(s) > BEAT_MARGIN))


def chosen_pair(worst: WorstCase, bounds=None) -> int:
    """The gain pair shown with its cloud: with ``bounds`` (max_force N, max_slip m) the
    best robust feasible pair, or the nearest miss; without, :func:`knee`."""
    if bounds is None:
        return knee(worst)
    f = feasibility(worst, max_force=bounds[0], max_slip=bounds[1])
    g = f.gains[0] if f.gains else f.nearest
    if g is None:
        return knee(worst)
    return int(np.flatnonzero((worst.kp == g["kp"]) & (worst.ki == g["ki"]))[0])
