"""The paper's claims rechecked on one rung of the ladder, against a reference rung on the
same gains, and whether each survives a tighter solver.

Given a rung's PI and MPI results over a sub-grid (and the reference rung's on the same
gains; L0 unless the experiment's ``ladder.reference`` names another), :func:`claim_rows`
makes one row per claim or measure:

* **fig3**: PI with K_I = 30 N/m stops only for K_P = 10 N s/m (K_P in {10, 20, 30} as in
  the paper's Fig. 3 must be on the grid; 55 and 100 join where the sub-grid has them);
* **fig4**: PI with K_P = 10 stops for K_I in {20, 30}, not 10 (all three needed);
* **fig7**: MPI with K_P = 10 stops for K_I in {10, 20, 30} (all three needed);
* **fig8-dominance**: MPI's front dominates PI's: the multiplicative epsilon indicator
  (:func:`slipmj.core.front_quality.epsilon`) of MPI's points against PI's front is <= 1
  (within ``EPS_TOL``): every PI Pareto point has an MPI point at most as large in both;
* **fig8-cluster**: MPI's gains cluster closer to their front than PI's: the median over
  every gain pair of its *front gap* ``ln D``, ``D = 1 / min over the front's r of
  max(r_mnf / mnf, r_tsd / tsd)`` (1 on the front; 1.1: the front does 10 % better in
  both), is smaller for MPI;
* **fig15**: an arc of MPI's front lies in the experiment's ``bounds:`` rectangle (MNF <=
  max_force, TSD <= max_slip): feasible, with the count of feasible Pareto-optimal gains
  beside the reference's (:func:`slipmj.core.feasible.analyse`);
* measures without a verdict: the share of gains that hold the object (not ``dropped``);
  the MNF and TSD change against the reference on the gains both hold (median and worst:
  the *shifts* a rung reports); the least MNF with TSD <= max_slip; the share of the
  reference's Pareto-optimal gain pairs still Pareto-optimal; the explaining quantities
  of the run (median over the gains of the extras ``max_rotation`` rad,
  ``contact_points``, ``contact_force_rms_dev``, ``sensor_delay`` s, ``creep_speed`` m/s:
  the slip speed left at the end of the runs that count as stopped, from ``tsd -
  tsd_euler = dt (v0 - v_end) / 2``, and ``creep_slip`` m: that speed times the time after
  the stop), NaN where the run has none.

**Dropped runs** (the object left the grasp) are an outcome of their own: they are left
out of every front, of the dominance, clustering and Fig. 15 tests and of the shifts, and
the stop claims list them apart (a dropped run never counts as stopped).

**Not testable on this grid**: a claim whose gains the sub-grid lacks (Fig. 4 without K_I
= 20), Fig. 15 where no MPI gain pair of the reference rung lies inside the rectangle (or
the experiment has no ``bounds:``), the front tests where a controller holds nothing. Such
a row is neither a pass nor a fail.

**From a search** (``sweep.method: search``, ``searched=True``): each rung and controller
has its own samples, the gains its search asked (the same seed asks the same first
batches on every rung: TPE's random start, so those pairs are shared). The fronts, the
dominance, Fig. 15, the share that holds, the least MNF within the bounds and the
explaining medians are computed from each rung's samples as from a grid's pairs. The MNF
and TSD changes are on the gain pairs both searches ran (every pair, on a grid). The
claims on named gains (Figs. 3, 4, 7) are not testable unless both searches ran those
exact pairs (a search samples a continuous box: in practice never), the clustering is not
testable (a search's samples crowd near its front, so their median gap measures the
sampler, not the controller) and neither is the share of the reference's Pareto gains
(each rung's front is made of its own gains); in their place each controller's front is
compared with the reference's by the epsilon indicator both ways (the rung's front
against the reference's: > 1 where the reference's is ahead somewhere; the reference's
against the rung's: > 1 where the rung's is).

**The solver check** (:func:`solver_check`): the same rows computed from every rung rerun
with the tighter solver (:data:`slipmj.gripper.settings.TIGHT`, the tight rung against the
tight reference). A claim *holds* where both give the same verdict on the same gains; a
measure where its two values agree within ``tolerance`` (relative, or both below its
floor); otherwise it is *solver-sensitive*: a solver setting, not a finding, and the
tables show both values.

"Stops" is the result's ``stopped``: the pads' friction strictly inside its cone at the
end (:mod:`slipmj.gripper.friction`).

Units: N, m, s, rad.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from slipmj.core import front_quality
from slipmj.core.feasible import analyse
from slipmj.core.pareto import pareto_front
from slipmj.errors import InputError

#: Slack of the dominance test (-): MPI's MNF equals PI's to round-off on L0.
EPS_TOL = 1e-6  # (-)
#: The explaining extras read from a run; ``creep_*`` are derived here.
EXPLAINING = ("max_rotation", "contact_points", "contact_force_rms_dev", "sensor_delay")
#: Gains of the claims (N s/m, N/m): the paper's, which the grid must hold, and extras
#: used where the grid has them.
FIG3_KI, FIG3_KP, FIG3_EXTRA_KP, FIG3_STOPS = 30.0, (10.0, 20.0, 30.0), (55.0, 100.0), 10.0
FIG4_KP, FIG4_KI, FIG4_STOPS = 10.0, (10.0, 20.0, 30.0), (20.0, 30.0)
#: Verdicts.
PASS, FAIL, NOT_TESTABLE, MEASURE = "pass", "fail", "not testable on this grid", "-"
#: Solver-check outcomes.
HOLDS, SENSITIVE, UNCHECKED = "holds", "solver-sensitive", "not checked"
#: A measure holds under the tighter solver where its two values agree within this
#: fraction of the larger (-) ...
SHIFT_RTOL = 0.25  # (-)
#: ... or both lie below its floor (its unit): a relative MNF / TSD change of 1e-4
#: (0.01 %), a share of 0.05 (3 of 64 gains), and per explaining quantity.
CHANGE_FLOOR = 1e-4  # (-)
SHARE_FLOOR = 0.05  # (-)
EXPLAINING_FLOOR = {
    "max_rotation": 1e-6,  # (rad)
    "contact_points": 0.25,  # (-)
    "contact_force_rms_dev": 1e-4,  # (-)
    "sensor_delay": 0.0,  # (s)
    "creep_speed": 1e-9,  # (m/s)
    "creep_slip": 1e-6,  # (m)
}
#: Columns of claims.csv.
COLUMNS = (
    "rung",
    "claim",
    "paper",
    "reference",
    "rung_value",
    "verdict",
    "tight_reference",
    "tight_value",
    "tight_verdict",
    "solver_check",
    "reference_rung",
    "mujoco",
    "slipmj",
)


@dataclass(frozen=True)
class Bounds:
    """Fig. 15's rectangle, the experiment's ``bounds:`` (N, m)."""

    max_force: float
    max_slip: float


@dataclass(frozen=True)
class Runs:
    """One (rung, controller) over the sub-grid: arrays ``(n,)`` per gain pair."""

    kp: np.ndarray
    ki: np.ndarray
    mnf: np.ndarray
    tsd: np.ndarray
    stopped: np.ndarray
    extras: Mapping[str, np.ndarray] = field(default_factory=dict)
    v0: float = 1.0  # (m/s), for the creep speed
    stop_time: np.ndarray | None = None  # (s), NaN where it never stopped
    duration: float = math.nan  # (s), of the runs

    @classmethod
    def of(cls, result, v0: float = 1.0) -> Runs:
        """From a :class:`~slipmj.core.results.RunResult`."""
        return cls(
            result.kp,
            result.ki,
            result.mnf,
            result.tsd,
            np.asarray(result.stopped, bool),
            dict(result.per_simulation_extras()) | _scalars(result.extras),
            v0,
            np.asarray(result.stop_time, float),
            float(result.duration),
        )

    def index(self, kp: float, ki: float) -> int | None:
        hit = np.flatnonzero(np.isclose(self.kp, kp) & np.isclose(self.ki, ki))
        return int(hit[0]) if hit.size else None

    @property
    def dropped(self) -> np.ndarray:
        """True where the object left the grasp (the result's ``dropped``), ``(n,)``."""
        value = self.extras.get("dropped")
        if value is None:
            return np.zeros(self.kp.shape, bool)
        value = np.broadcast_to(np.asarray(value, dtype=float), self.kp.shape)
        return np.nan_to_num(value) != 0

    @property
    def held(self) -> np.ndarray:
        return ~self.dropped

    def points(self) -> np.ndarray:
        """(MNF, TSD) of every gain pair, ``(n, 2)``; dropped ones NaN (no front, no
        dominance, no gap: a drop is its own outcome)."""
        pts = np.column_stack([self.mnf, self.tsd]).astype(float)
        pts[self.dropped] = np.nan
        return pts

    def front(self) -> np.ndarray:
        """Indices of the Pareto-optimal held gain pairs."""
        held = np.flatnonzero(self.held & np.isfinite(self.mnf) & np.isfinite(self.tsd))
        if held.size == 0:
            return held
        return held[pareto_front(np.column_stack([self.mnf, self.tsd])[held])]

    def extra(self, name: str) -> np.ndarray:
        value = self.extras.get(name)
        if value is None:
            return np.full(self.kp.shape, np.nan)
        return np.broadcast_to(np.asarray(value, dtype=float), self.kp.shape)

    def creep_speed(self) -> np.ndarray:
        """|slip speed| at the end of the stopped runs (m/s), NaN elsewhere."""
        dt, euler = self.extras.get("timestep"), self.extras.get("tsd_euler")
        if dt is None or euler is None:
            return np.full(self.kp.shape, np.nan)
        v_end = self.v0 - 2.0 * (self.tsd - np.asarray(euler, float)) / np.asarray(dt, float)
        return np.where(self.stopped, np.abs(v_end), np.nan)

    def creep_slip(self) -> np.ndarray:
        """Slip after the stop at the creep speed, m: ``creep_speed (duration - stop_time)``,
        NaN where unknown."""
        if self.stop_time is None:
            return np.full(self.kp.shape, np.nan)
        return self.creep_speed() * (self.duration - self.stop_time)


def _scalars(extras: Mapping) -> dict:
    return {k: v for k, v in extras.items() if np.ndim(v) == 0 and isinstance(v, (int, float))}


@dataclass(frozen=True)
class Row:
    """One claim or measure of one rung.

    ``reference``, ``value``: the reference rung's and this rung's, as shown; ``verdict``:
    pass | fail | not testable on this grid | - (a measure). ``key``: this rung's value
    in a comparable form (the set of gains that stop, a number), and ``tol``: ``(rtol,
    floor)`` where ``key`` is a number (None: the keys must be equal), for the solver
    check.
    """

    rung: str
    claim: str
    paper: str
    reference: str
    value: str
    verdict: str
    key: Any = None
    tol: tuple[float, float] | None = None


@dataclass(frozen=True)
class Checked:
    """A row and, with the solver check, the same row under the tighter solver."""

    row: Row
    tight: Row | None = None

    @property
    def solver(self) -> str:
        """holds | solver-sensitive | not checked (no check) | - (not testable in both, or a
        measure the runs do not report: NaN in both)."""
        row, tight = self.row, self.tight
        if tight is None:
            return UNCHECKED
        if row.verdict == tight.verdict == NOT_TESTABLE or _both_nan(row, tight):
            return MEASURE
        return HOLDS if row.verdict == tight.verdict and _agree(row, tight) else SENSITIVE


def _both_nan(a: Row, b: Row) -> bool:
    return (
        a.tol is not None
        and isinstance(a.key, float)
        and isinstance(b.key, float)
        and math.isnan(a.key)
        and math.isnan(b.key)
    )


def _agree(a: Row, b: Row) -> bool:
    if a.tol is None:
        return a.key == b.key
    x, y = float(a.key), float(b.key)
    if math.isnan(x) or math.isnan(y):
        return math.isnan(x) and math.isnan(y)
    rtol, floor = a.tol
    big = max(abs(x), abs(y))
    return big <= floor or abs(x - y) <= rtol * big


def _gains_text(values: Sequence[float]) -> str:
    return "{" + ", ".join(f"{v:g}" for v in values) + "}"


def _stop_claim(rung, name, paper, ref, runs, axis, needed, extra, other, expected) -> Row:
    """Which of the gains stop on the rung and on the reference: ``axis`` "kp" (K_I fixed
    at ``other``) or "ki" (K_P at ``other``), over the ``needed`` values (all on the grid,
    else not testable) and those of ``extra`` the grid has. Pass if the rung's stops are
    ``expected(value)``. Dropped gains are shown apart and never stop."""

    def pair(v):
        return (v, other) if axis == "kp" else (other, v)

    def ran(v) -> bool:  # on the rung and on the reference (a search's samples differ)
        return runs.index(*pair(v)) is not None and ref.index(*pair(v)) is not None

    missing = [v for v in needed if not ran(v)]
    if missing:
        label = "K_P" if axis == "kp" else "K_I"
        why = f"gains missing: {label} {', '.join(f'{v:g}' for v in missing)}"
        return Row(rung, name, paper, why, why, NOT_TESTABLE, key=None)
    values = [*needed, *(v for v in extra if ran(v))]

    def outcome(r: Runs):
        idx = [r.index(*pair(v)) for v in values]
        stops = [v for v, i in zip(values, idx) if r.stopped[i] and not r.dropped[i]]
        drops = [v for v, i in zip(values, idx) if r.dropped[i]]
        text = _gains_text(stops) + (f", dropped {_gains_text(drops)}" if drops else "")
        return stops, drops, text

    stops, drops, text = outcome(runs)
    verdict = PASS if stops == [v for v in values if expected(v)] else FAIL
    return Row(rung, name, paper, outcome(ref)[2], text, verdict, key=(stops, drops))


def front_gap(points: np.ndarray) -> np.ndarray:
    """ln D of every row of ``points`` (MNF, TSD) to their own front (module doc); NaN rows
    stay NaN. Brute force over the front: the sub-grids are small."""
    pts = np.asarray(points, float)
    ok = np.all(np.isfinite(pts), axis=1) & np.all(pts > 0, axis=1)
    out = np.full(pts.shape[0], np.nan)
    if not ok.any():
        return out
    front = pts[ok][pareto_front(pts[ok], digits=None)]
    ratio = np.maximum(
        front[None, :, 0] / pts[ok][:, None, 0], front[None, :, 1] / pts[ok][:, None, 1]
    )
    out[ok] = -np.log(np.min(ratio, axis=1))
    return out


def _fmt(x, unit: str = "", digits: int = 4) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "nan"
    return f"{x:.{digits}g}{(' ' + unit) if unit else ''}"


def _pct(x: float) -> str:
    return "nan" if not math.isfinite(x) else f"{100 * x:+.3g} %"


def _least_force(runs: Runs, max_slip: float) -> float:
    ok = runs.held & np.isfinite(runs.mnf) & (runs.tsd <= max_slip)
    return float(runs.mnf[ok].min()) if ok.any() else math.nan


def _pair(runs: Runs, i) -> tuple[float, float]:
    return round(float(runs.kp[i]), 9), round(float(runs.ki[i]), 9)


def _pairs(runs: Runs, idx) -> set:
    return {_pair(runs, i) for i in idx}


def common_pairs(runs: Runs, ref: Runs) -> tuple[np.ndarray, np.ndarray]:
    """Indices ``(i, j)`` with ``runs``' pair ``i[k]`` equal to ``ref``'s ``j[k]``: the gain
    pairs both ran, in ``runs``' order (on a grid: every pair, each at its own index)."""
    at = {_pair(ref, j): j for j in range(ref.kp.size)}
    both = [(i, at[p]) for i, p in ((i, _pair(runs, i)) for i in range(runs.kp.size)) if p in at]
    i, j = (np.array(x, dtype=int) for x in zip(*both)) if both else (np.zeros(0, int),) * 2
    return i, j


def _median(values: np.ndarray) -> float:
    values = np.asarray(values, float)
    values = values[np.isfinite(values)]
    return float(np.median(values)) if values.size else math.nan


def _changes(runs: Runs, ref: Runs, metric: str) -> np.ndarray:
    """Relative change ``rung / reference - 1`` of ``metric`` on the gains both ran and
    both hold (NaN on the others), one value per pair both ran."""
    i, j = common_pairs(runs, ref)
    a, b = getattr(runs, metric)[i], getattr(ref, metric)[j]
    both = runs.held[i] & ref.held[j] & np.isfinite(a) & np.isfinite(b) & (b != 0)
    return np.where(both, a / np.where(b != 0, b, 1.0) - 1.0, np.nan)


def _worst(values: np.ndarray) -> float:
    """The value of largest magnitude (signed), NaN if none."""
    values = np.asarray(values, float)
    values = values[np.isfinite(values)]
    return float(values[np.argmax(np.abs(values))]) if values.size else math.nan


def claim_rows(
    rung: str,
    pi: Runs,
    mpi: Runs,
    ref_pi: Runs,
    ref_mpi: Runs,
    bounds: Bounds | None = None,
    reference: str = "L0",
    searched: bool = False,
) -> list[Row]:
    """Every claim and measure of ``rung`` (module doc); ``ref_*``: the ``reference``
    rung on the same gains (``searched``: each rung's own search's samples, module doc);
    ``bounds``: the experiment's (None: Fig. 15 and the least MNF are not testable)."""
    for what, a, b in (("pi", pi, ref_pi), ("mpi", mpi, ref_mpi)):
        same = np.array_equal(a.kp, b.kp) and np.array_equal(a.ki, b.ki)
        if not (same or searched):
            raise InputError(f"{rung} {what}: expected the reference rung's gains, got others")
    rows = [
        _stop_claim(
            rung,
            "fig3: PI K_I=30, stops for K_P in",
            "{10}",
            ref_pi,
            pi,
            "kp",
            FIG3_KP,
            FIG3_EXTRA_KP,
            FIG3_KI,
            lambda kp: kp == FIG3_STOPS,
        ),
        _stop_claim(
            rung,
            "fig4: PI K_P=10, stops for K_I in",
            "{20, 30}",
            ref_pi,
            pi,
            "ki",
            FIG4_KI,
            (),
            FIG4_KP,
            lambda ki: ki in FIG4_STOPS,
        ),
        _stop_claim(
            rung,
            "fig7: MPI K_P=10, stops for K_I in",
            "{10, 20, 30}",
            ref_mpi,
            mpi,
            "ki",
            FIG4_KI,
            (),
            FIG4_KP,
            lambda ki: True,
        ),
    ]
    rows.append(_dominance(rung, pi, mpi, ref_pi, ref_mpi))
    rows.append(_clustering(rung, pi, mpi, ref_pi, ref_mpi, searched))
    rows.append(_fig15(rung, mpi, ref_mpi, bounds))
    for name, runs, ref in (("PI", pi, ref_pi), ("MPI", mpi, ref_mpi)):
        rows += _measures(rung, name, runs, ref, bounds, reference, searched)
    return rows


def _dominance(rung, pi, mpi, ref_pi, ref_mpi) -> Row:
    name = "fig8: MPI front dominates PI's (epsilon of MPI vs PI front)"
    eps = []
    for m, p in ((ref_mpi, ref_pi), (mpi, pi)):
        front, found = p.points()[p.front()], m.points()
        found = found[np.all(np.isfinite(found), axis=1)]
        eps.append(front_quality.epsilon(found, front) if len(front) and len(found) else math.nan)
    if not math.isfinite(eps[1]):
        why = "a controller holds no gain pair"
        return Row(rung, name, "<= 1", _fmt(eps[0], digits=6), why, NOT_TESTABLE)
    verdict = PASS if eps[1] <= 1 + EPS_TOL else FAIL
    return Row(
        rung,
        name,
        "<= 1",
        _fmt(eps[0], digits=6),
        _fmt(eps[1], digits=6),
        verdict,
        key=eps[1],
        tol=(SHIFT_RTOL, 0.0),
    )


#: Why the clustering is not testable on a search's samples.
SAMPLER_GAPS = "a search's samples crowd near its front: their gaps measure the sampler"


def _clustering(rung, pi, mpi, ref_pi, ref_mpi, searched: bool = False) -> Row:
    name = "fig8: median front gap ln D, MPI < PI (PI / MPI)"
    if searched:
        return Row(rung, name, "MPI < PI", SAMPLER_GAPS, SAMPLER_GAPS, NOT_TESTABLE)
    gaps = [
        (_median(front_gap(p.points())), _median(front_gap(m.points())))
        for p, m in ((ref_pi, ref_mpi), (pi, mpi))
    ]
    shown = [f"{_fmt(a)} / {_fmt(b)}" for a, b in gaps]
    pi_gap, mpi_gap = gaps[1]
    if not (math.isfinite(pi_gap) and math.isfinite(mpi_gap)):
        return Row(rung, name, "MPI < PI", shown[0], shown[1], NOT_TESTABLE)
    verdict = PASS if mpi_gap < pi_gap else FAIL
    return Row(rung, name, "MPI < PI", shown[0], shown[1], verdict, key=verdict)


def _fig15(rung, mpi: Runs, ref_mpi: Runs, bounds: Bounds | None) -> Row:
    if bounds is None:
        name = "fig15: MPI Pareto gains in the bounds"
        why = "no bounds: in the experiment"
        return Row(rung, name, "feasible (an arc inside)", why, why, NOT_TESTABLE)
    name = f"fig15: MPI Pareto gains in MNF<={bounds.max_force:g} N, TSD<={bounds.max_slip:g} m"
    feas = []
    for runs in (ref_mpi, mpi):
        f = runs.front()
        feas.append(
            analyse(
                runs.kp[f],
                runs.ki[f],
                runs.mnf[f],
                runs.tsd[f],
                max_force=bounds.max_force,
                max_slip=bounds.max_slip,
            )
        )
    inside = ref_mpi.held & (ref_mpi.mnf <= bounds.max_force) & (ref_mpi.tsd <= bounds.max_slip)
    counts = [f"{len(x.gains)} gains" for x in feas]
    if not inside.any():
        why = "no gain pair of the reference rung inside the bounds"
        return Row(rung, name, "feasible (an arc inside)", why, why, NOT_TESTABLE)
    verdict = PASS if feas[1].feasible else FAIL
    return Row(rung, name, "feasible (an arc inside)", counts[0], counts[1], verdict, key=verdict)


def _front_points(runs: Runs) -> np.ndarray:
    return runs.points()[runs.front()]


def _front_epsilon(rung, name, runs: Runs, ref: Runs, reference) -> Row:
    """The rung's front against the reference's and back (epsilon both ways, module
    doc): a search's fronts compared where its gains are not the reference's."""
    claim = f"{name}: epsilon of the front against {reference}'s / of {reference}'s against it"
    mine, theirs = _front_points(runs), _front_points(ref)
    if not (len(mine) and len(theirs)):
        why = "a rung holds no gain pair"
        return Row(rung, claim, "-", why, why, NOT_TESTABLE)
    ahead = front_quality.epsilon(mine, theirs)  # > 1: the reference's front is ahead
    behind = front_quality.epsilon(theirs, mine)  # > 1: this rung's front is ahead
    value = f"{_fmt(ahead, digits=6)} / {_fmt(behind, digits=6)}"
    return Row(rung, claim, "-", "1 / 1", value, MEASURE, key=ahead, tol=(SHIFT_RTOL, 0.0))


def _measures(rung, name, runs: Runs, ref: Runs, bounds, reference, searched=False) -> list[Row]:
    rows = []
    n = runs.kp.size
    held = float(np.mean(runs.held)) if n else math.nan
    rows.append(
        Row(
            rung,
            f"{name}: share of gains that hold the object",
            "-",
            _fmt(float(np.mean(ref.held)) if n else math.nan, digits=3),
            f"{_fmt(held, digits=3)} ({int(np.sum(runs.dropped))} of {n} dropped)",
            MEASURE,
            key=held,
            tol=(0.0, SHARE_FLOOR),
        )
    )
    gains = "held gains both searches ran" if searched else "held gains"
    for metric, unit_name in (("tsd", "TSD"), ("mnf", "MNF")):
        change = _changes(runs, ref, metric)
        for what, value in (("median", _median(change)), ("worst", _worst(change))):
            claim = f"{name}: {unit_name} change vs {reference} ({gains}), {what}"
            if searched and not np.isfinite(change).any():
                why = "no held gain pair both searches ran"
                rows.append(Row(rung, claim, "-", "0", why, NOT_TESTABLE))
                continue
            shown = _pct(value)
            if searched:
                shown += f" ({int(np.isfinite(change).sum())} pairs)"
            rows.append(
                Row(
                    rung,
                    claim,
                    "-",
                    "0",
                    shown,
                    MEASURE,
                    key=value,
                    tol=(SHIFT_RTOL, CHANGE_FLOOR),
                )
            )
    if bounds is None:
        rows.append(
            Row(
                rung,
                f"{name}: least MNF with TSD within the bounds",
                "-",
                "no bounds",
                "no bounds",
                NOT_TESTABLE,
            )
        )
    else:
        need, base = _least_force(runs, bounds.max_slip), _least_force(ref, bounds.max_slip)
        pct = (need / base - 1) * 100 if math.isfinite(need) and math.isfinite(base) else math.nan
        rows.append(
            Row(
                rung,
                f"{name}: least MNF with TSD <= {100 * bounds.max_slip:g} cm",
                "-",
                _fmt(base, "N"),
                f"{_fmt(need, 'N')} ({_fmt(pct, digits=3)} %)",
                MEASURE,
                key=need,
                tol=(SHIFT_RTOL, 0.0),
            )
        )
    kept = _pairs(ref, ref.front())
    share = len(kept & _pairs(runs, runs.front())) / len(kept) if kept else math.nan
    claim = f"{name}: share of {reference}'s Pareto gains still Pareto"
    if searched:  # each front is made of its own search's gains: compared as fronts
        why = "a search's fronts hold its own gains (the epsilon row compares the fronts)"
        rows.append(Row(rung, claim, "-", "1", why, NOT_TESTABLE))
        rows.append(_front_epsilon(rung, name, runs, ref, reference))
    else:
        rows.append(
            Row(
                rung,
                claim,
                "-",
                "1",
                _fmt(share, digits=3),
                MEASURE,
                key=share,
                tol=(0.0, SHARE_FLOOR),
            )
        )
    for extra in (*EXPLAINING, "creep_speed", "creep_slip"):
        values, base_values = (
            (getattr(r, extra)() if extra.startswith("creep") else r.extra(extra))
            for r in (runs, ref)
        )
        value = _median(values[runs.held])
        rows.append(
            Row(
                rung,
                f"{name}: median {extra}",
                "-",
                _fmt(_median(base_values[ref.held])),
                _fmt(value),
                MEASURE,
                key=value,
                tol=(SHIFT_RTOL, EXPLAINING_FLOOR[extra]),
            )
        )
    return rows


def ladder_rows(
    runs: Mapping[str, Mapping[str, Runs]],
    reference: str = "L0",
    bounds: Bounds | None = None,
    searched: bool = False,
) -> list[Row]:
    """The rows of every rung in ``runs`` (``{rung: {"pi": Runs, "mpi": Runs}}``), each
    against ``reference``'s (which is itself a rung: its rows check the paper on it);
    ``searched``: the runs are each rung's search's samples (module doc)."""
    if reference not in runs:
        raise InputError(f"rungs: expected the reference rung {reference} among {', '.join(runs)}")
    for name, by in runs.items():
        for c in ("pi", "mpi"):
            if c not in by:
                raise InputError(f"rung {name}: expected pi and mpi results, got {', '.join(by)}")
    ref = runs[reference]
    return [
        row
        for name, by in runs.items()
        for row in claim_rows(
            name, by["pi"], by["mpi"], ref["pi"], ref["mpi"], bounds, reference, searched
        )
    ]


def solver_check(rows: Sequence[Row], tight: Sequence[Row] | None) -> list[Checked]:
    """Each row beside the same (rung, claim) under the tighter solver (``tight``; None:
    no check in this run)."""
    if tight is None:
        return [Checked(r) for r in rows]
    by = {(r.rung, r.claim): r for r in tight}
    return [Checked(r, by.get((r.rung, r.claim))) for r in rows]


def _checked(rows) -> list[Checked]:
    return [r if isinstance(r, Checked) else Checked(r) for r in rows]


def to_csv(
    rows: Sequence[Row | Checked], versions: Mapping[str, str] | None = None, reference="L0"
) -> str:
    """claims.csv: one line per (rung, claim), ``COLUMNS``."""
    versions = versions or {}
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(COLUMNS)
    for c in _checked(rows):
        r, t = c.row, c.tight
        w.writerow(
            [
                r.rung,
                r.claim,
                r.paper,
                r.reference,
                r.value,
                r.verdict,
                "" if t is None else t.reference,
                "" if t is None else t.value,
                "" if t is None else t.verdict,
                c.solver,
                reference,
                versions.get("mujoco", ""),
                versions.get("slipmj", ""),
            ]
        )
    return out.getvalue()


def _table(rows: Sequence[Checked], reference: str, tight: bool) -> str:
    head = f"| rung | claim / measure | paper | {reference} | rung | verdict |"
    rule = "|---|---|---|---|---|---|"
    if tight:
        head += f" {reference}, tight solver | rung, tight solver | verdict, tight solver |"
        rule += "---|---|---|"
    lines = [head, rule]
    for c in rows:
        r = c.row
        line = f"| {r.rung} | {r.claim} | {r.paper} | {r.reference} | {r.value} | {r.verdict} |"
        if tight:
            t = c.tight
            line += " - | - | - |" if t is None else f" {t.reference} | {t.value} | {t.verdict} |"
        lines.append(line)
    return "\n".join(lines) + "\n"


def to_markdown(
    rows: Sequence[Row | Checked],
    versions: dict[str, str] | None = None,
    reference: str = "L0",
    bounds: Bounds | None = None,
    check: str = "",
    search: str = "",
) -> str:
    """claims.md: a header (software versions, reference rung, bounds, the solver check),
    then with the check the findings (what holds), the solver-sensitive rows (both values)
    and what is not testable; without it one table, none of it yet a finding.
    ``check``: one sentence saying what the tighter solver was; ``search``: one saying
    what searched the gains (empty: a grid)."""
    from slipmj.core.versions import line

    checked = _checked(rows)
    tight = any(c.tight is not None for c in checked)
    rect = (
        f"MNF <= {bounds.max_force:g} N, TSD <= {bounds.max_slip:g} m (the experiment's bounds)"
        if bounds is not None
        else "none (the experiment has no bounds:)"
    )
    head = [
        "# The paper's claims on each rung of the realism ladder",
        "",
        f"Computed with {line(versions)}." if versions else "",
        (
            f"Reference rung: {reference} (each value beside the reference's own search; "
            "the MNF and TSD changes on the gain pairs both searches ran)."
            if search
            else f"Reference rung: {reference} (each value beside the reference's on the same "
            "gains)."
        ),
        *([search] if search else []),
        f"Fig. 15's rectangle: {rect}.",
        "",
    ]
    out = "\n".join(x for x in head if x is not None) + "\n"
    if not tight:
        out += (
            "No solver check in this run (`ladder: {solver_check: true}` reruns every rung "
            "with a tighter solver): none of these is a finding yet.\n\n"
        )
        return out + _table(checked, reference, False)
    out += (check + " ") if check else ""
    out += "Measures no rung's runs report (NaN under both solvers) are in claims.csv only.\n\n"
    sections = (
        ("Findings: hold under the tighter solver", HOLDS),
        ("Solver-sensitive: not findings (both values shown)", SENSITIVE),
    )
    for title, outcome in sections:
        chosen = [c for c in checked if c.solver == outcome and c.row.verdict != NOT_TESTABLE]
        out += f"## {title}\n\n" + (_table(chosen, reference, True) if chosen else "None.\n") + "\n"
    untestable = [
        c for c in checked if NOT_TESTABLE in (c.row.verdict, getattr(c.tight, "verdict", ""))
    ]
    out += "## Not testable on this grid\n\n"
    out += _table(untestable, reference, True) if untestable else "None.\n"
    return out


def runs_of_groups(groups) -> dict[str, dict[str, Runs]]:
    """``{rung name: {controller name: Runs}}`` from an experiment's groups (the rung is
    the case's value, never its label)."""
    out: dict[str, dict[str, Runs]] = {}
    for g in groups:
        out.setdefault(str(g.case.value), {})[g.controller.name] = Runs.of(
            g.result, g.case.plant.v0
        )
    return out


def _floats(values) -> np.ndarray:
    """A results.csv column as floats; an empty cell (an extra this group lacks) is NaN."""
    return np.array([math.nan if v == "" or v is None else float(v) for v in values])


def runs_of_rows(
    rows,
    rung_of: Mapping[str, str] | None = None,
    timesteps: Mapping[str, float] | None = None,
    v0: float = 1.0,
    duration: float = math.nan,
) -> dict[str, dict[str, Runs]]:
    """The same from a run folder's results.csv rows
    (:func:`slipmj.experiments.tables.read_table`) of the labels in ``rung_of`` (label ->
    rung name; None: every label, itself the rung); ``timesteps``: each label's physics
    step (s), for the creep speed (results.csv holds per-simulation extras only)."""
    by: dict[tuple, list] = {}
    for r in rows:
        if rung_of is None or r["label"] in rung_of:
            by.setdefault((r["label"], r["controller"]), []).append(r)
    out: dict[str, dict[str, Runs]] = {}
    for (label, ctrl), rs in by.items():
        col = {
            k: _floats([r[k] for r in rs])
            for k in rs[0]
            if k not in ("label", "controller", "vary_key", "vary_value")
        }
        extras = {
            k: v.astype(float)
            for k, v in col.items()
            if k not in ("kp", "ki", "mnf", "tsd", "stopped")
        }
        if timesteps and label in timesteps:
            extras["timestep"] = np.asarray(timesteps[label], float)
        name = label if rung_of is None else rung_of[label]
        out.setdefault(name, {})[ctrl] = Runs(
            col["kp"].astype(float),
            col["ki"].astype(float),
            col["mnf"].astype(float),
            col["tsd"].astype(float),
            col["stopped"].astype(bool),
            extras,
            v0,
            col["stop_time"].astype(float),
            duration,
        )
    return out
