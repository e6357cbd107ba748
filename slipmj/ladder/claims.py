"""The paper's claims rechecked on one rung of the ladder, against L0 on the same gains.

Given a rung's PI and MPI results over a sub-grid (and L0's on the same gains),
:func:`claim_rows` makes one row per claim or measure:

* **fig3**: PI with K_I = 30 N/m stops only for K_P = 10 N s/m (K_P in {10, 20, 30} as in
  the paper's Fig. 3, and 55, 100 where the sub-grid has them);
* **fig4**: PI with K_P = 10 stops for K_I in {20, 30}, not 10;
* **fig7**: MPI with K_P = 10 stops for K_I in {10, 20, 30};
* **fig8-dominance**: MPI's front dominates PI's: the multiplicative epsilon indicator
  (:func:`slipmj.core.front_quality.epsilon`) of MPI's points against PI's front is <= 1
  (within ``EPS_TOL``): every PI Pareto point has an MPI point at most as large in both;
* **fig8-cluster**: MPI's gains cluster closer to their front than PI's: the median over
  every gain pair of its *front gap* ``ln D``, ``D = 1 / min over the front's r of
  max(r_mnf / mnf, r_tsd / tsd)`` (1 on the front; 1.1: the front does 10 % better in
  both), is smaller for MPI;
* **fig15**: an arc of MPI's front lies in the feasible rectangle (MNF <= 40 N, TSD <=
  0.05 m, the shipped fig15 file's example bounds): feasible, with the count of feasible
  Pareto-optimal gains beside L0's (:func:`slipmj.core.feasible.analyse`);
* measures without a verdict: the least MNF with TSD <= 5 cm (each controller, vs L0);
  the share of L0's Pareto-optimal gain pairs still Pareto-optimal on the rung;
  the explaining quantities of the run (median over the gains of the extras
  ``max_rotation`` rad, ``contact_points``, ``contact_force_rms_dev``, ``sensor_delay`` s,
  ``creep_speed`` m/s: the slip speed left at the end of the runs that count as
  stopped, from ``tsd - tsd_euler = dt (v0 - v_end) / 2``, and ``creep_slip`` m: that
  speed times the time after the stop, the share of TSD the creep adds), NaN where the
  run has none.

"Stops" is the result's ``stopped``: the pads' friction strictly inside its cone at the
end (:mod:`slipmj.gripper.friction`). On a soft rung a stopped object may still creep;
``creep_speed`` says how fast.

Units: N, m, s, rad.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from slipmj.core import front_quality
from slipmj.core.feasible import analyse
from slipmj.core.pareto import pareto_front
from slipmj.errors import InputError

#: The feasible rectangle of Fig. 15 (the shipped fig15 file's example bounds).
MAX_FORCE = 40.0  # (N)
MAX_SLIP = 0.05  # (m)
#: Slack of the dominance test (-): MPI's MNF equals PI's to round-off on L0.
EPS_TOL = 1e-6  # (-)
#: The explaining extras read from a run (the physics side adds the first, second and
#: fourth); ``creep_speed`` is derived here.
EXPLAINING = ("max_rotation", "contact_points", "contact_force_rms_dev", "sensor_delay")
#: Gains of the claims (N s/m, N/m).
FIG3_KI, FIG3_KP, FIG3_STOPS = 30.0, (10.0, 20.0, 30.0, 55.0, 100.0), 10.0
FIG4_KP, FIG4_KI, FIG4_STOPS = 10.0, (10.0, 20.0, 30.0), (20.0, 30.0)
#: Columns of the claims table.
COLUMNS = ("rung", "claim", "paper", "L0", "rung_value", "verdict")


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

    def points(self) -> np.ndarray:
        return np.column_stack([self.mnf, self.tsd])

    def front(self) -> np.ndarray:
        return pareto_front(self.points())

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
        """Slip after the stop at the creep speed, m: ``creep_speed (duration - stop_time)``
        (a held object creeps at a constant speed on the soft rung), NaN where unknown."""
        if self.stop_time is None:
            return np.full(self.kp.shape, np.nan)
        return self.creep_speed() * (self.duration - self.stop_time)


def _scalars(extras: Mapping) -> dict:
    return {k: v for k, v in extras.items() if np.ndim(v) == 0 and isinstance(v, (int, float))}


@dataclass(frozen=True)
class Row:
    rung: str
    claim: str
    paper: str
    reference: str  # L0's value
    value: str  # the rung's
    verdict: str  # pass | fail | - (a measure) | n/a (the sub-grid lacks the gains)


def _stops(runs: Runs, gains: Sequence[tuple[float, float]]) -> list[bool] | None:
    idx = [runs.index(kp, ki) for kp, ki in gains]
    if any(i is None for i in idx):
        return None
    return [bool(runs.stopped[i]) for i in idx]


def _which(values: Sequence[float], stops: list[bool] | None) -> str:
    if stops is None:
        return "gains missing"
    hit = [f"{v:g}" for v, s in zip(values, stops) if s]
    return "{" + ", ".join(hit) + "}"


def _stop_claim(rung, name, paper, ref, runs, values, gains, expected) -> Row:
    """Which of ``gains`` stop on the rung and on L0; pass if the rung's are ``expected``.
    Gains the sub-grid lacks are left out (none left: n/a)."""
    keep = [i for i, g in enumerate(gains) if runs.index(*g) is not None]
    if not keep:
        return Row(rung, name, paper, "gains missing", "gains missing", "n/a")
    sub = [gains[i] for i in keep]
    got, want = _stops(runs, sub), _stops(ref, sub)
    shown = [values[i] for i in keep]
    verdict = "pass" if got == [expected[i] for i in keep] else "fail"
    return Row(rung, name, paper, _which(shown, want), _which(shown, got), verdict)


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


def _least_force(runs: Runs, max_slip: float = MAX_SLIP) -> float:
    ok = np.isfinite(runs.mnf) & (runs.tsd <= max_slip)
    return float(runs.mnf[ok].min()) if ok.any() else math.nan


def _pairs(runs: Runs, idx) -> set:
    return {(round(float(runs.kp[i]), 9), round(float(runs.ki[i]), 9)) for i in idx}


def _median(values: np.ndarray) -> float:
    values = np.asarray(values, float)
    values = values[np.isfinite(values)]
    return float(np.median(values)) if values.size else math.nan


def claim_rows(rung: str, pi: Runs, mpi: Runs, ref_pi: Runs, ref_mpi: Runs) -> list[Row]:
    """Every claim and measure of ``rung`` (module doc); ``ref_*``: L0 on the same gains."""
    for what, a, b in (("pi", pi, ref_pi), ("mpi", mpi, ref_mpi)):
        if not (np.array_equal(a.kp, b.kp) and np.array_equal(a.ki, b.ki)):
            raise InputError(f"{rung} {what}: expected the reference rung's gains, got others")
    rows = [
        _stop_claim(
            rung,
            "fig3: PI K_I=30, stops for K_P in",
            "{10}",
            ref_pi,
            pi,
            FIG3_KP,
            [(kp, FIG3_KI) for kp in FIG3_KP],
            [kp == FIG3_STOPS for kp in FIG3_KP],
        ),
        _stop_claim(
            rung,
            "fig4: PI K_P=10, stops for K_I in",
            "{20, 30}",
            ref_pi,
            pi,
            FIG4_KI,
            [(FIG4_KP, ki) for ki in FIG4_KI],
            [ki in FIG4_STOPS for ki in FIG4_KI],
        ),
        _stop_claim(
            rung,
            "fig7: MPI K_P=10, stops for K_I in",
            "{10, 20, 30}",
            ref_mpi,
            mpi,
            FIG4_KI,
            [(FIG4_KP, ki) for ki in FIG4_KI],
            [True] * len(FIG4_KI),
        ),
    ]
    eps = [
        front_quality.epsilon(m.points(), p.points()[p.front()])
        for m, p in ((ref_mpi, ref_pi), (mpi, pi))
    ]
    rows.append(
        Row(
            rung,
            "fig8: MPI front dominates PI's (epsilon of MPI vs PI front)",
            "<= 1",
            _fmt(eps[0], digits=6),
            _fmt(eps[1], digits=6),
            "pass" if eps[1] <= 1 + EPS_TOL else "fail",
        )
    )
    gaps = [
        (_median(front_gap(p.points())), _median(front_gap(m.points())))
        for p, m in ((ref_pi, ref_mpi), (pi, mpi))
    ]
    rows.append(
        Row(
            rung,
            "fig8: median front gap ln D, MPI < PI (PI / MPI)",
            "MPI < PI",
            f"{_fmt(gaps[0][0])} / {_fmt(gaps[0][1])}",
            f"{_fmt(gaps[1][0])} / {_fmt(gaps[1][1])}",
            "pass" if gaps[1][1] < gaps[1][0] else "fail",
        )
    )
    feas = []
    for runs in (ref_mpi, mpi):
        f = runs.front()
        feas.append(
            analyse(
                runs.kp[f],
                runs.ki[f],
                runs.mnf[f],
                runs.tsd[f],
                max_force=MAX_FORCE,
                max_slip=MAX_SLIP,
            )
        )
    rows.append(
        Row(
            rung,
            f"fig15: MPI Pareto gains in MNF<={MAX_FORCE:g} N, TSD<={MAX_SLIP:g} m",
            "feasible (an arc inside)",
            f"{len(feas[0].gains)} gains",
            f"{len(feas[1].gains)} gains",
            "pass" if feas[1].feasible else "fail",
        )
    )
    for name, runs, ref in (("PI", pi, ref_pi), ("MPI", mpi, ref_mpi)):
        need, base = _least_force(runs), _least_force(ref)
        change = (
            (need / base - 1) * 100 if math.isfinite(need) and math.isfinite(base) else math.nan
        )
        rows.append(
            Row(
                rung,
                f"{name}: least MNF with TSD <= {100 * MAX_SLIP:g} cm",
                "-",
                _fmt(base, "N"),
                f"{_fmt(need, 'N')} ({_fmt(change, digits=3)} %)",
                "-",
            )
        )
        kept = _pairs(ref, ref.front())
        share = len(kept & _pairs(runs, runs.front())) / len(kept) if kept else math.nan
        rows.append(
            Row(
                rung,
                f"{name}: share of L0's Pareto gains still Pareto",
                "-",
                "1",
                _fmt(share, digits=3),
                "-",
            )
        )
        for extra in (*EXPLAINING, "creep_speed", "creep_slip"):
            values, base_values = (
                (getattr(r, extra)() if extra.startswith("creep") else r.extra(extra))
                for r in (runs, ref)
            )
            rows.append(
                Row(
                    rung,
                    f"{name}: median {extra}",
                    "-",
                    _fmt(_median(base_values)),
                    _fmt(_median(values)),
                    "-",
                )
            )
    return rows


def ladder_rows(runs: Mapping[str, Mapping[str, Runs]], reference: str = "L0") -> list[Row]:
    """The rows of every rung in ``runs`` (``{rung: {"pi": Runs, "mpi": Runs}}``), each
    against ``reference``'s (which is itself a rung: its rows check the paper on L0)."""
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
        for row in claim_rows(name, by["pi"], by["mpi"], ref["pi"], ref["mpi"])
    ]


def to_csv(rows: Sequence[Row]) -> str:
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(COLUMNS)
    for r in rows:
        w.writerow([r.rung, r.claim, r.paper, r.reference, r.value, r.verdict])
    return out.getvalue()


def to_markdown(rows: Sequence[Row]) -> str:
    head = "| rung | claim / measure | paper | L0 | rung | verdict |\n|---|---|---|---|---|---|\n"
    return head + "".join(
        f"| {r.rung} | {r.claim} | {r.paper} | {r.reference} | {r.value} | {r.verdict} |\n"
        for r in rows
    )


def runs_of_groups(groups) -> dict[str, dict[str, Runs]]:
    """``{rung label: {controller name: Runs}}`` from an experiment's groups."""
    out: dict[str, dict[str, Runs]] = {}
    for g in groups:
        out.setdefault(g.label, {})[g.controller.name] = Runs.of(g.result, g.case.plant.v0)
    return out


def _floats(values) -> np.ndarray:
    """A results.csv column as floats; an empty cell (an extra this group lacks) is NaN."""
    return np.array([math.nan if v == "" or v is None else float(v) for v in values])


def runs_of_rows(
    rows,
    timesteps: Mapping[str, float] | None = None,
    v0: float = 1.0,
    duration: float = math.nan,
) -> dict[str, dict[str, Runs]]:
    """The same from a run folder's results.csv rows
    (:func:`slipmj.experiments.tables.read_table`); ``timesteps``: each rung's physics step
    (s), for the creep speed (results.csv holds per-simulation extras only)."""
    by: dict[tuple, list] = {}
    for r in rows:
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
        out.setdefault(label, {})[ctrl] = Runs(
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
