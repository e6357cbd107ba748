"""Polynomials batched over a leading axis: Taylor coefficients of ``y' = B y``, Horner
evaluation and the refinement of a bracketed root.

A polynomial is a row ``a`` of ``(n, terms)`` coefficients, ``a[:, 0] + a[:, 1] s + ...``;
every function works on all ``n`` rows at once. :mod:`slipmj.onedim.event_walk` locates
events on these polynomials inside one sub-step.
"""

from __future__ import annotations

import numpy as np

from slipmj.onedim.batched_linalg import matvec

#: Bisections before the Newton steps of a root refinement, and Newton steps.
BISECTIONS = 30
NEWTON_STEPS = 6


def taylor(Bh: np.ndarray, y0: np.ndarray, terms: int) -> np.ndarray:
    """Taylor coefficients of ``y(sigma) = expm(Bh sigma) y0``: ``Y[:, j] = Bh^j y0 / j!``,
    (n, terms, d), for Bh (n, d, d) and y0 (n, d)."""
    Y = np.empty((y0.shape[0], terms, y0.shape[1]))
    Y[:, 0] = y0
    for j in range(1, terms):
        Y[:, j] = matvec(Bh, Y[:, j - 1]) / j
    return Y


def horner(a: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Polynomials ``a[:, 0] + a[:, 1] s + ...`` (a: (n, terms)) at ``s`` (n,)."""
    v = a[:, -1].copy()
    for j in range(a.shape[1] - 2, -1, -1):
        v = v * s + a[:, j]
    return v


def deriv(a: np.ndarray) -> np.ndarray:
    """Coefficients of the derivatives of the polynomials ``a`` (n, terms) -> (n, terms - 1)."""
    return a[:, 1:] * np.arange(1, a.shape[1])


def crossing(a: np.ndarray, lo: np.ndarray, hi: np.ndarray, strict) -> np.ndarray:
    """First point of each polynomial's crossing into ``<= 0`` (``< 0`` if strict) in (lo, hi].

    ``a`` (n, terms) is positive at lo (or counted as such) and on the event side at hi.
    :data:`BISECTIONS` bisections, then :data:`NEWTON_STEPS` Newton steps kept inside the
    bracket; returns the last Newton point if it lies on the event side, else the
    bracket's end on that side (Newton from the positive side stays there, so the result
    is within about 1e-11 of the bracket's width of the root, on its event side).
    """
    lo, hi = lo.copy(), hi.copy()
    strict = np.broadcast_to(strict, lo.shape)

    def positive(v):
        return np.where(strict, v >= 0, v > 0)

    for _ in range(BISECTIONS):
        mid = 0.5 * (lo + hi)
        pos = positive(horner(a, mid))
        lo = np.where(pos, mid, lo)
        hi = np.where(pos, hi, mid)
    da = deriv(a)
    x = 0.5 * (lo + hi)
    for _ in range(NEWTON_STEPS):
        v = horner(a, x)
        d = horner(da, x)
        pos = positive(v)
        lo = np.where(pos, np.maximum(lo, x), lo)
        hi = np.where(pos, hi, np.minimum(hi, x))
        with np.errstate(divide="ignore", invalid="ignore"):
            step = x - v / d
        inside = np.isfinite(step) & (step > lo) & (step < hi)
        x = np.where(inside, step, 0.5 * (lo + hi))
    pos = positive(horner(a, x))
    return np.where(pos, hi, x)
