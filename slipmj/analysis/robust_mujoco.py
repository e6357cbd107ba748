"""Robust gains checked in MuJoCo: does the worst case of the 1-D model hold there too?

The robust front is computed on the exact 1-D model. For chosen gains, :func:`verify`
runs the MuJoCo gripper at the members given (by default the set's corners, where the
worst cases of the shipped sets lie) through the cross-validation
(:func:`slipmj.analysis.crossval.crossval_variants`, all plants of a noise setting in one
MuJoCo batch) and compares

* per member: MuJoCo's MNF and TSD with the exact model's, ``rel = MuJoCo / 1-D - 1``;
* the worst case: MuJoCo's max over those members with the exact model's max over them.

The tolerances of `slipmj crossval` apply: median |rel| <= 1 % and worst
<= 3 % (:data:`MEDIAN_TOLERANCE`, :data:`WORST_TOLERANCE`).

The MuJoCo side is any scene the gripper settings make: by default L0 (the bar scene), or
a rung of the realism ladder (``rung="L2"``: the free box between patch pads, the tactile
slip sensor, 1 kHz control over 0.25 ms physics; :mod:`slipmj.ladder.rungs`), or explicit
:class:`~slipmj.gripper.settings.GripperSettings`.

Command line (prints the per-member and worst-case figures as JSON; ``--out`` writes them)::

    slipmj robust verify experiments/robust_pi.yaml \
        --gains 25 208 --rung L2 --out runs/robust_pi_L2.json
"""

from __future__ import annotations

import numpy as np

from slipmj.analysis.crossval import crossval_variants
from slipmj.core.plant import NOMINAL_DURATION
from slipmj.errors import InputError
from slipmj.experiments.plan import RunPlan
from slipmj.experiments.robust_run import load_robust
from slipmj.experiments.uncertainty import UncertaintySet

MEDIAN_TOLERANCE = 0.01
WORST_TOLERANCE = 0.03


def verify(
    controller,
    kp,
    ki,
    uset: UncertaintySet,
    duration: float = NOMINAL_DURATION,
    *,
    members=None,
    nthread: int | None = None,
    force: bool = False,
    rung: str | None = None,
    settings=None,
) -> dict:
    """MuJoCo against the exact model at ``members`` (default :meth:`corners`) for each
    gain pair of ``kp, ki`` (``(n,)``, e.g. the robust feasible gains).

    The MuJoCo scene: ``rung`` (a ladder rung's name, e.g. "L2") or ``settings`` (a
    :class:`~slipmj.gripper.settings.GripperSettings`), not both; neither is L0.

    Returns a dict: ``members`` (labels), for m in (mnf, tsd): ``m_mujoco`` and
    ``m_exact`` (``(n_members, n)``), ``rel_m``, ``median_m``, ``worst_m`` (of |rel| over
    every member and pair), ``m_worst_mujoco`` / ``m_worst_exact`` (``(n,)``, the max over
    the members), ``rel_m_worst`` (``(n,)``), ``holds`` (every figure within the
    tolerances), ``rung`` (its name, "L0" by default) and ``timestep`` (s, MuJoCo's
    physics step).
    """
    label = rung or ("L0" if settings is None else "custom settings")
    settings = _settings(rung, settings)
    members = list(members if members is not None else uset.corners())
    kp, ki = np.atleast_1d(np.asarray(kp, float)), np.atleast_1d(np.asarray(ki, float))
    plants = {m.label: m.plant for m in members}
    out: dict = {"members": list(plants), "kp": kp, "ki": ki, "rung": label}
    # crossval runs a K_P x K_I grid: one pair at a time is a 1 x 1 grid
    rows = [
        crossval_variants(
            controller,
            kp[p : p + 1],
            ki[p : p + 1],
            plants,
            duration,
            nthread=nthread,
            force=force,
            settings=settings,
        )
        for p in range(kp.size)
    ]
    # the MuJoCo physics step the settings gave (s): says which scene settings ran
    out["timestep"] = float(rows[0][members[0].label]["timestep"]) if rows else None
    holds = True
    for metric in ("mnf", "tsd"):
        mj = np.array([[r[label][f"{metric}_mujoco"][0] for r in rows] for label in plants])
        ex = np.array([[r[label][f"{metric}_exact"][0] for r in rows] for label in plants])
        rel = mj / ex - 1.0
        worst_mj, worst_ex = mj.max(axis=0), ex.max(axis=0)
        out.update(
            {
                f"{metric}_mujoco": mj,
                f"{metric}_exact": ex,
                f"rel_{metric}": rel,
                f"median_{metric}": float(np.median(np.abs(rel))),
                f"worst_{metric}": float(np.max(np.abs(rel))),
                f"{metric}_worst_mujoco": worst_mj,
                f"{metric}_worst_exact": worst_ex,
                f"rel_{metric}_worst": worst_mj / worst_ex - 1.0,
            }
        )
        holds &= (
            out[f"median_{metric}"] <= MEDIAN_TOLERANCE
            and out[f"worst_{metric}"] <= WORST_TOLERANCE
            and bool(np.all(np.abs(out[f"rel_{metric}_worst"]) <= WORST_TOLERANCE))
        )
    out["holds"] = bool(holds)
    return out


def _settings(rung: str | None, settings):
    """The GripperSettings of ``rung`` or ``settings`` (None: the default scene, L0)."""
    if rung is not None and settings is not None:
        raise InputError("verify: give a rung or gripper settings, not both")
    if rung is None:
        return settings
    from slipmj.ladder.rungs import rung as named

    return named(rung).settings


def summary(r: dict) -> dict:
    """:func:`verify`'s result as plain numbers for JSON: per pair, per member MuJoCo,
    exact and rel of MNF (N) and TSD (m), the worst case of each, and the overall figures."""
    pairs = []
    for p, (kp, ki) in enumerate(zip(r["kp"], r["ki"])):
        row: dict = {"kp": float(kp), "ki": float(ki), "members": {}}
        for j, label in enumerate(r["members"]):
            row["members"][label] = {
                f"{m}_{side}": float(r[f"{m}_{side}"][j, p])
                for m in ("mnf", "tsd")
                for side in ("mujoco", "exact")
            } | {f"rel_{m}": float(r[f"rel_{m}"][j, p]) for m in ("mnf", "tsd")}
        for m in ("mnf", "tsd"):
            row[f"{m}_worst_mujoco"] = float(r[f"{m}_worst_mujoco"][p])
            row[f"{m}_worst_exact"] = float(r[f"{m}_worst_exact"][p])
            row[f"rel_{m}_worst"] = float(r[f"rel_{m}_worst"][p])
        pairs.append(row)
    return {
        "rung": r["rung"],
        "timestep": r["timestep"],
        "pairs": pairs,
        **{f"{k}_{m}": r[f"{k}_{m}"] for k in ("median", "worst") for m in ("mnf", "tsd")},
        "holds": r["holds"],
    }


def verify_file(
    path,
    overrides=(),
    gains=(),
    *,
    rung: str | None = None,
    corners: bool = True,
    duration: float | None = None,
) -> list[dict]:
    """:func:`summary` of :func:`verify` per controller of an experiment file with an
    ``uncertainty:`` set (:func:`slipmj.experiments.robust_run.load_robust`), at ``gains``
    (``(kp, ki)`` pairs), on the set's corners (``corners``) or every member, for
    ``duration`` s (None: the file's)."""
    exp = load_robust(path, overrides)
    uset = exp.uncertainty
    kp, ki = np.array(gains, float).reshape(-1, 2).T
    members = uset.corners() if corners else list(uset.members)
    out = []
    for c in RunPlan.of(exp).controllers:
        r = verify(
            c,
            kp,
            ki,
            uset,
            duration if duration is not None else exp.duration,
            members=members,
            rung=rung,
        )
        out.append({"controller": str(getattr(c, "value", c))} | summary(r))
    return out
