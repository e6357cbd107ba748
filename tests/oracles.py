"""Independent references for the tests: plain, slow, straight from the definitions."""

from __future__ import annotations

import numpy as np

from slipmj.core.pareto import quantize


def pareto_mask_brute_force(points, digits: int | None = 12) -> np.ndarray:
    """O(n^2) reference for :func:`pareto_mask`, straight from the definition."""
    points = quantize(points, digits)
    n = points.shape[0]
    mask = np.zeros(n, dtype=bool)
    for i in range(n):
        if not np.all(np.isfinite(points[i])):
            continue
        others = points[np.all(np.isfinite(points), axis=1)]
        dominated = np.any(
            np.all(others <= points[i], axis=1) & np.any(others < points[i], axis=1)
        )
        mask[i] = not dominated
    return mask
