"""Pareto fronts of two objectives, both minimised (here MNF and TSD)."""

from __future__ import annotations

import numpy as np

from slipmj.errors import InputError

#: Objective values equal to this many significant digits count as equal. Simulated
#: MNF and TSD that are equal in exact arithmetic (e.g. MPI holding K_P v0 from t = 0,
#: whatever K_I) differ by round-off (~1e-15); without this, round-off would decide
#: which of them is "dominated".
SIGNIFICANT_DIGITS = 12


def quantize(values, digits: int | None = SIGNIFICANT_DIGITS) -> np.ndarray:
    """``values`` rounded to ``digits`` significant digits (None: unchanged)."""
    values = np.asarray(values, dtype=float)
    if digits is None:
        return values
    with np.errstate(divide="ignore", invalid="ignore"):
        exponent = np.floor(np.log10(np.abs(values)))
        scale = 10.0 ** np.where(np.isfinite(exponent), exponent - (digits - 1), 0.0)
        return np.where(values == 0, 0.0, np.round(values / scale) * scale)


def pareto_mask(points, digits: int | None = SIGNIFICANT_DIGITS) -> np.ndarray:
    """Which rows of ``points`` are non-dominated, ``(n,)`` bool.

    Args:
      points: ``(n, 2)`` objective values, both minimised. Rows with a NaN are never
        on the front (a diverged or missing run).
      digits: compare values rounded to this many significant digits
        (:data:`SIGNIFICANT_DIGITS`); None compares them exactly.

    A row is dominated if another row is <= in both objectives and < in at least one.
    Identical rows do not dominate each other, so duplicates on the front are all
    kept; of rows tied in the first objective only the smallest second one survives.
    O(n log n): sort by (f1, f2), then a row is on the front iff its f2 is below the
    smallest f2 of every row sorted before its group of identical rows.
    """
    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or points.shape[1] != 2:
        raise InputError(f"points: expected shape (n, 2), got {points.shape}")
    points = quantize(points, digits)
    n = points.shape[0]
    mask = np.zeros(n, dtype=bool)
    valid = np.flatnonzero(np.all(np.isfinite(points), axis=1))
    if valid.size == 0:
        return mask
    f1, f2 = points[valid, 0], points[valid, 1]
    order = np.lexsort((f2, f1))
    s1, s2 = f1[order], f2[order]
    new_group = np.ones(order.size, dtype=bool)
    new_group[1:] = (s1[1:] != s1[:-1]) | (s2[1:] != s2[:-1])
    group_start = np.maximum.accumulate(np.where(new_group, np.arange(order.size), 0))
    best_before = np.concatenate(([np.inf], np.minimum.accumulate(s2)))[group_start]
    mask[valid[order[s2 < best_before]]] = True
    return mask


def pareto_front(points, digits: int | None = SIGNIFICANT_DIGITS) -> np.ndarray:
    """Indices of the non-dominated rows of ``points``, ordered by the first objective."""
    points = np.asarray(points, dtype=float)
    idx = np.flatnonzero(pareto_mask(points, digits))
    return idx[np.lexsort((points[idx, 1], points[idx, 0]))]


def distinct_points(points, idx, digits: int | None = SIGNIFICANT_DIGITS) -> int:
    """How many different objective pairs the rows ``idx`` of ``points`` hold.

    A front can hold many gain pairs with the same (MNF, TSD): for MPI whose PI output
    peaks at t = 0, every K_I gives the same run.
    """
    front = quantize(np.asarray(points, dtype=float)[idx], digits)
    return int(np.unique(front, axis=0).shape[0]) if front.size else 0
