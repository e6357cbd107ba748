"""Physical sense checks on stored results: a hash proves a file is the one written, not
that what was written (or edited in with its hash kept) is a possible answer.

Every stored value is checked against what the model allows, for a chunk before it is
reused (:func:`check_part`) and for the tables before they are read
(:func:`check_tables`):

* types: MNF, TSD and the stop time are floating-point numbers (an MNF truncated to
  integers is not slipmj's), the flags 0 or 1;
* signs: MNF >= 0 N (the command is clipped at 0), TSD >= 0 m where the bar cannot move
  up (m g + f_d >= 0, see :attr:`Plant.driving_force`);
* the first command: with a built-in law (PI or MPI), no lag and no noise, the force at
  t = 0 is K_P v0, so MNF >= K_P v0 (Sec. III of the paper; 1e-9 relative slack);
* the stop time lies within [0, duration] (or is NaN: never stopped);
* exact solvers (closed form, piecewise exact) do not diverge;
* ``pareto.csv`` holds exactly the Pareto-optimal rows of ``results.csv``, group by
  group (recomputed from results.csv with :func:`slipmj.core.pareto.pareto_front`).

Each check returns (or raises with) one line that names the value and the bound.
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import numpy as np

from slipmj.core.plant import Plant
from slipmj.errors import DamagedFileError

#: Relative slack of MNF >= K_P v0 (rounding of the stored repr is exact; solvers are not).
FIRST_COMMAND_SLACK = 1e-9
#: Slack of the sign checks: TSD > -1e-12 m (a trapezoid of exact zeros is 0 exactly).
SIGN_SLACK = 1e-12
#: Methods that solve the 1-D model exactly: they never diverge.
EXACT_METHODS = ("closed-form", "piecewise-exact")
BUILTIN_LAWS = ("pi", "mpi")


def check_values(
    *,
    kp,
    ki,
    mnf,
    tsd,
    stop_time,
    diverged,
    plant: Plant,
    duration: float,
    law_fixes_first_command: bool,
    exact: bool,
) -> str | None:
    """Why these stored values (each ``(n,)``) cannot be results of ``plant`` over
    ``duration`` s, or None. ``law_fixes_first_command``: a built-in law on a plant
    without lag and noise (then MNF >= K_P v0)."""
    for name, a in (("mnf", mnf), ("tsd", tsd), ("stop_time", stop_time)):
        if np.asarray(a).dtype.kind != "f":
            return f"holds {np.asarray(a).dtype} values of {name}, expected floating-point"
    kp, ki = np.asarray(kp, float), np.asarray(ki, float)
    mnf, tsd, stop = (np.asarray(a, float) for a in (mnf, tsd, stop_time))
    live = ~np.asarray(diverged, bool)
    if exact and not live.all():
        return f"marks {int((~live).sum())} run(s) diverged, which an exact solver never does"
    if np.any(kp < 0) or np.any(ki < 0) or not np.all(np.isfinite(kp) & np.isfinite(ki)):
        return "holds negative or non-finite gains"
    bad = live & (mnf < 0)
    if bad.any():
        return f"holds MNF {float(mnf[bad][0]):g} N < 0 (the command is clipped at 0 N)"
    if plant.driving_force >= 0:
        bad = live & (tsd < -SIGN_SLACK)
        if bad.any():
            return (
                f"holds TSD {float(tsd[bad][0]):g} m < 0 (the bar cannot move up while "
                "m g + f_d >= 0)"
            )
    if law_fixes_first_command and plant.v0 > 0:
        first = kp * plant.v0
        bad = live & (mnf < first * (1 - FIRST_COMMAND_SLACK))
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            return (
                f"holds MNF {mnf[i]:g} N for K_P = {kp[i]:g} N s/m, below the first "
                f"command K_P v0 = {first[i]:g} N that the law fixes"
            )
    bad = live & ~np.isnan(stop) & ((stop < 0) | (stop > duration * (1 + 1e-12)))
    if bad.any():
        return f"holds stop time {float(stop[bad][0]):g} s outside the run's [0, {duration:g}] s"
    return None


def law_fixes_first_command(controller_name: str, plant: Plant) -> bool:
    """A built-in law with no lag and no noise: the force at t = 0 is K_P v0."""
    return controller_name in BUILTIN_LAWS and plant.tau == 0 and plant.noise_psd == 0


def check_part(exp, chunk, stored) -> str | None:
    """Why the stored chunk ``stored`` (a RunResult) of ``chunk`` makes no physical
    sense for ``exp``, or None."""
    plant = chunk.case.plant
    name = chunk.controller.name
    method = str(stored.method)
    return check_values(
        kp=stored.kp,
        ki=stored.ki,
        mnf=stored.mnf,
        tsd=stored.tsd,
        stop_time=stored.stop_time,
        diverged=stored.diverged,
        plant=plant,
        duration=exp.duration,
        law_fixes_first_command=(
            exp.backend.value == "1d" and law_fixes_first_command(name, plant)
        ),
        exact=any(method.startswith(m) for m in EXACT_METHODS),
    )


def _dropped(row) -> bool:
    """True where a results.csv row's object left the grasp (its ``dropped`` is 1; a
    table without the column, or an empty or NaN cell, holds none)."""
    value = row.get("dropped")
    return isinstance(value, (int, float)) and value == value and value != 0


def _groups(rows) -> dict:
    out = defaultdict(list)
    for r in rows:
        out[(r["case"], r["controller"])].append(r)
    return out


def first_command_of(config: dict):
    """``row -> K_P v0`` (N) for the rows whose law fixes the first command (a built-in
    law on the 1-D model, no lag, no noise; the row's variation applied), else None."""
    backend = config.get("backend", "1d")
    given = config.get("plant")
    plant = given if isinstance(given, dict) else {}
    nominal = Plant()

    def bound(row: dict) -> float | None:
        if backend != "1d" or row.get("controller") not in BUILTIN_LAWS:
            return None
        fields = dict(plant)
        key = row.get("vary_key") or ""
        if key.startswith("plant.") and row.get("vary_value") is not None:
            fields[key.removeprefix("plant.")] = row["vary_value"]
        try:
            v0 = float(fields.get("v0", nominal.v0))
            lag = float(fields.get("tau", nominal.tau))
            noise = float(fields.get("noise_psd", nominal.noise_psd))
        except (TypeError, ValueError):
            return None
        if lag != 0 or noise != 0 or not v0 > 0:
            return None
        return float(row["kp"]) * v0

    return bound


def check_tables(
    results_path: Path,
    results: list[dict],
    pareto_path: Path,
    pareto: list[dict],
    *,
    duration: float | None = None,
    first_command=None,
) -> None:
    """Raises :class:`DamagedFileError` where the tables make no sense: a value out of
    its range, MNF below the first command (``first_command``: :func:`first_command_of`
    the run's config), or pareto.csv other than the Pareto front of results.csv."""
    from slipmj.core.pareto import pareto_front

    for path, rows in ((results_path, results), (pareto_path, pareto)):
        for line, r in enumerate(rows, start=2):
            mnf, tsd, stop = r.get("mnf"), r.get("tsd"), r.get("stop_time")
            if r.get("diverged"):
                continue
            if mnf is not None and not mnf >= 0:
                raise DamagedFileError(
                    path, f"line {line}: MNF {mnf:g} N < 0 (the command is clipped at 0 N)"
                )
            first = first_command(r) if first_command is not None and mnf is not None else None
            if first is not None and mnf < first * (1 - FIRST_COMMAND_SLACK):
                raise DamagedFileError(
                    path,
                    f"line {line}: MNF {mnf:g} N for K_P = "
                    f"{r['kp']:g} N s/m, below the first command "
                    f"K_P v0 = {first:g} N that the law fixes",
                )
            if tsd is not None and tsd < -SIGN_SLACK:
                raise DamagedFileError(path, f"line {line}: TSD {tsd:g} m < 0")
            if (
                stop is not None
                and not np.isnan(stop)
                and duration is not None
                and not 0 <= stop <= duration * (1 + 1e-12)
            ):
                raise DamagedFileError(
                    path, f"line {line}: stop time {stop:g} s outside the run's [0, {duration:g}] s"
                )
    by_group = _groups(results)
    for key, rows in _groups(pareto).items():
        full = by_group.get(key)
        if not full:
            raise DamagedFileError(
                pareto_path,
                f"a front of case {key[0]}, controller {key[1]} that {results_path.name} lacks",
            )
        # the front as the run computed it (slipmj.core.groups.Group.of): of the group's
        # rows whose object stayed in the grasp (a dropped run is on no front)
        points = np.array([[r["mnf"], r["tsd"]] for r in full], dtype=float).reshape(-1, 2)
        points[[_dropped(r) for r in full]] = np.nan
        front = pareto_front(points)
        want = sorted((full[i]["kp"], full[i]["ki"], full[i]["mnf"], full[i]["tsd"]) for i in front)
        got = sorted((r["kp"], r["ki"], r["mnf"], r["tsd"]) for r in rows)
        if want != got:
            raise DamagedFileError(
                pareto_path,
                f"the front of case {key[0]}, controller "
                f"{key[1]} is not the Pareto front of "
                f"{results_path.name} ({len(got)} rows, "
                f"expected {len(want)})",
            )
    missing = set(by_group) - set(_groups(pareto))
    if pareto and missing:
        case, controller = sorted(missing)[0]
        raise DamagedFileError(
            pareto_path,
            f"no front of case {case}, controller {controller} (results.csv has its rows)",
        )
