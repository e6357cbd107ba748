"""Robust gains checked in MuJoCo: does the worst case of the 1-D model hold there too?

The robust front is computed on the exact 1-D model. For chosen gains, :func:`verify`
runs the MuJoCo gripper at the members given (by default the set's corners, where the
worst cases of the shipped sets lie) through the cross-validation
(:func:`slipmj.analysis.crossval.crossval_variants`, all plants of a noise setting in one
MuJoCo batch) and compares

* per member: MuJoCo's MNF and TSD with the exact model's, ``rel = MuJoCo / 1-D - 1``;
* the worst case: MuJoCo's max over those members with the exact model's max over them.

The cross-validation's tolerances apply (issues 8 and 10): median |rel| <= 1 % and worst
<= 3 % (:data:`MEDIAN_TOLERANCE`, :data:`WORST_TOLERANCE`).
"""

from __future__ import annotations

import numpy as np

from slipmj.analysis.crossval import crossval_variants
from slipmj.core.plant import NOMINAL_DURATION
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
) -> dict:
    """MuJoCo against the exact model at ``members`` (default :meth:`corners`) for each
    gain pair of ``kp, ki`` (``(n,)``, e.g. the robust feasible gains).

    Returns a dict: ``members`` (labels), for m in (mnf, tsd): ``m_mujoco`` and
    ``m_exact`` (``(n_members, n)``), ``rel_m``, ``median_m``, ``worst_m`` (of |rel| over
    every member and pair), ``m_worst_mujoco`` / ``m_worst_exact`` (``(n,)``, the max over
    the members), ``rel_m_worst`` (``(n,)``), and ``holds`` (every figure within the
    tolerances).
    """
    members = list(members if members is not None else uset.corners())
    kp, ki = np.atleast_1d(np.asarray(kp, float)), np.atleast_1d(np.asarray(ki, float))
    plants = {m.label: m.plant for m in members}
    out: dict = {"members": list(plants), "kp": kp, "ki": ki}
    # crossval runs a K_P x K_I grid: one pair at a time is a 1 x 1 grid
    rows = [
        crossval_variants(
            controller, kp[p : p + 1], ki[p : p + 1], plants, duration, nthread=nthread, force=force
        )
        for p in range(kp.size)
    ]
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
