"""How close a found Pareto front is to a reference front (both objectives minimised).

Three indicators, all of (MNF, TSD) points that are positive and finite:

- :func:`epsilon`: the multiplicative epsilon indicator, the smallest ``e`` such that
  every reference point ``(m, s)`` has a found point with ``m' <= e m`` and
  ``s' <= e s``. 1 when the found points cover the reference front; 1.01 means no
  reference point is more than 1 % better than some found point in both objectives.
- :func:`hypervolume_ratio`: the area dominated by the found points in (MNF, ln TSD),
  bounded by a reference point (the grid's worst MNF and TSD), over the area the
  reference front dominates. TSD spans decades, so it is measured in its logarithm.
- :func:`front_distance`: how far behind the reference front the found front lies: the
  largest, over the found front's points ``f``, of the factor by which ``f`` can be
  divided in both objectives and still be weakly dominated by a reference point,
  ``max over r of min(m'/m, s'/s)`` (the Chebyshev distance along the diagonal in
  (ln MNF, ln TSD) to the reference front's dominated region). 1.02: some found Pareto
  point is 2 % behind the front in both objectives; below 1: every found Pareto point
  beats the reference front. Only the found front counts (the search's exploratory
  points are far on purpose).

Points are ``(n, 2)`` arrays; rows with a NaN (diverged runs) are ignored.
"""

from __future__ import annotations

import numpy as np

from slipmj.core.pareto import pareto_front
from slipmj.errors import InputError


def _points(points, what: str) -> np.ndarray:
    """The finite rows of ``points``, checked to be ``(n, 2)`` and > 0."""
    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or points.shape[1] != 2:
        raise InputError(f"{what}: expected shape (n, 2), got {points.shape}")
    points = points[np.all(np.isfinite(points), axis=1)]
    if points.shape[0] == 0:
        raise InputError(f"{what}: expected at least one finite point")
    if np.any(points <= 0):
        raise InputError(f"{what}: expected objective values > 0 (MNF in N, TSD in m)")
    return points


def _front(points) -> np.ndarray:
    """The Pareto-optimal rows of ``points``, by increasing first (so decreasing second)
    objective. Exact comparison: an indicator must see a 1e-15 improvement too."""
    return points[pareto_front(points, digits=None)]


def _cover(a, b) -> np.ndarray:
    """For each row of ``b``, ``min over the rows of a of max(a_m/b_m, a_s/b_s)``, ``(len(b),)``.

    Only ``a``'s front matters (a dominated point never does better than the point
    dominating it). Along that front ``a_m`` rises and ``a_s`` falls, so for one ``b``
    ``max(a_m/b_m, a_s/b_s)`` is smallest where the two ratios cross: where ``a_m/a_s``
    passes ``b_m/b_s``, found by bisection. O((A + B) log A).
    """
    front = _front(a)
    ratio = front[:, 0] / front[:, 1]  # increasing along the front
    k = np.searchsorted(ratio, b[:, 0] / b[:, 1])
    best = np.full(b.shape[0], np.inf)
    for j in (k - 1, k):  # the last point before the crossing and the first after it
        ok = (j >= 0) & (j < front.shape[0])
        jj = np.clip(j, 0, front.shape[0] - 1)
        e = np.maximum(front[jj, 0] / b[:, 0], front[jj, 1] / b[:, 1])
        best = np.where(ok, np.minimum(best, e), best)
    return best


def epsilon(found, reference) -> float:
    """The multiplicative epsilon indicator of ``found`` against ``reference`` (>= 1 when
    the reference front is not beaten, < 1 when every reference point is beaten)."""
    return float(np.max(_cover(_points(found, "found"), _points(reference, "reference"))))


def hypervolume(points, ref_point) -> float:
    """Area dominated by ``points`` in (MNF, ln TSD) and bounded by ``ref_point``
    ``(MNF, TSD)``, units N (ln m). Points not below the reference point in both
    objectives add nothing."""
    pts = _points(points, "points")
    r_m, r_s = float(ref_point[0]), float(ref_point[1])
    if not (np.isfinite(r_m) and np.isfinite(r_s) and r_s > 0):
        raise InputError(f"ref_point: expected a finite (MNF, TSD > 0), got {tuple(ref_point)}")
    pts = pts[(pts[:, 0] < r_m) & (pts[:, 1] < r_s)]
    if pts.shape[0] == 0:
        return 0.0
    front = _front(pts)
    x, y = front[:, 0], np.log(front[:, 1])
    width = np.diff(np.append(x, r_m))  # each point's strip up to the next one's MNF
    return float(np.sum(width * (np.log(r_s) - y)))


def worst_point(points) -> tuple[float, float]:
    """The hypervolume's reference point: the largest MNF and TSD of ``points`` (the
    whole grid's, not only its front's)."""
    pts = _points(points, "points")
    return float(pts[:, 0].max()), float(pts[:, 1].max())


def hypervolume_ratio(found, reference, ref_point) -> float:
    """:func:`hypervolume` of ``found`` over that of ``reference``, both bounded by
    ``ref_point``; it can pass 1 where found points beat the reference front."""
    whole = hypervolume(reference, ref_point)
    if whole <= 0:
        raise InputError("reference: no point lies below ref_point in both objectives")
    return hypervolume(found, ref_point) / whole


def front_distance(found, reference) -> float:
    """How far behind the reference front the found front lies (see the module's
    docstring): ``max over the found front's f of 1 / min over r of max(r_m/f_m, r_s/f_s)``."""
    front = _front(_points(found, "found"))
    return float(1.0 / np.min(_cover(_points(reference, "reference"), front)))


def quality(found, reference_points) -> dict:
    """Every indicator of ``found`` against the front of ``reference_points`` (e.g. the
    whole grid's results, ``(n, 2)``), the hypervolume's reference point being the
    worst of ``reference_points``, as a JSON-ready dict."""
    ref_all = _points(reference_points, "reference")
    ref = _front(ref_all)
    return {
        "epsilon": epsilon(found, ref),
        "hypervolume_ratio": hypervolume_ratio(found, ref, worst_point(ref_all)),
        "front_distance": front_distance(found, ref),
        "reference_front_points": int(ref.shape[0]),
    }
