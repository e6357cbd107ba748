"""Polynomials batched over a leading axis: Taylor coefficients of ``y' = B y``, Horner
evaluation and the refinement of a bracketed root.

A polynomial is a row ``a`` of ``(n, terms)`` coefficients, ``a[:, 0] + a[:, 1] s + ...``;
every function works on all ``n`` rows at once. :mod:`slipmj.onedim.event_walk` locates
events on these polynomials inside one sub-step.
"""

from __future__ import annotations

import numpy as np

from slipmj.onedim.batched_linalg import matvec

#: Bisections of every bracket before the Newton steps (the bracket shrinks to 1/16, inside
#: which Newton's method converges from either side), and the most safeguarded Newton steps
#: per root (each row stops once converged; a double root converges only linearly).
BISECTIONS = 4
MAX_NEWTON_STEPS = 64
#: Nudges past a root approached from the positive side (the last one 4^15 times the first).
NUDGES = 16


def taylor(Bh: np.ndarray, y0: np.ndarray, terms: int) -> np.ndarray:
    """Taylor coefficients of ``y(sigma) = expm(Bh sigma) y0``: ``Y[:, j] = Bh^j y0 / j!``,
    (n, terms, d), for Bh (n, d, d) and y0 (n, d).

    Built term-major, each term a contiguous (n, d) block (strided terms made the
    products about twice as slow), and returned as an (n, terms, d) view of it.
    """
    Y = np.empty((terms, y0.shape[0], y0.shape[1]))
    Y[0] = y0
    for j in range(1, terms):
        np.divide(matvec(Bh, Y[j - 1]), j, out=Y[j])
    return np.moveaxis(Y, 0, 1)


def horner(a: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Polynomials ``a[:, 0] + a[:, 1] s + ...`` (a: (n, terms)) at ``s`` (n,)."""
    v = a[:, -1].copy()
    for j in range(a.shape[1] - 2, -1, -1):
        v = v * s + a[:, j]
    return v


def deriv(a: np.ndarray) -> np.ndarray:
    """Coefficients of the derivatives of the polynomials ``a`` (n, terms) -> (n, terms - 1)."""
    return a[:, 1:] * np.arange(1, a.shape[1])


def horner_with_slope(a: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The polynomials ``a`` (n, terms) and their derivatives at ``s`` (n,), in one pass."""
    v = a[:, -1].copy()
    d = np.zeros_like(v)
    for j in range(a.shape[1] - 2, -1, -1):
        d = d * s + v
        v = v * s + a[:, j]
    return v, d


def crossing(a: np.ndarray, lo: np.ndarray, hi: np.ndarray, strict) -> np.ndarray:
    """The root where each polynomial crosses into ``<= 0`` (``< 0`` if strict) in (lo, hi].

    ``a`` (n, terms) is positive at lo (or counted as such) and on the event side at hi.
    :data:`BISECTIONS` bisections, then safeguarded Newton steps (a bisection where a step
    would leave the bracket) until each row's step is below 2 ulp or its value below the
    round-off of its evaluation (s in [0, 1]). The point returned is on the event side,
    within a few ulp of the root for a simple root: Newton's last point if it lies there,
    else the first of that point nudged past the root by 1, 4, 16, ... times twice its last
    step that does, else the bracket's end.
    """
    n = a.shape[0]
    lo, hi = lo.astype(float), hi.astype(float)
    strict = np.broadcast_to(np.asarray(strict, bool), (n,))

    def positive(v, st):
        return np.where(st, v >= 0, v > 0)

    for _ in range(BISECTIONS):
        mid = 0.5 * (lo + hi)
        pos = positive(horner(a, mid), strict)
        lo = np.where(pos, mid, lo)
        hi = np.where(pos, hi, mid)
    x = 0.5 * (lo + hi)
    v = np.zeros(n)
    d = np.zeros(n)
    # |g| below the round-off of its evaluation on [0, 1]: as close to the root as g can tell
    noise = 4 * np.finfo(float).eps * np.abs(a).sum(axis=1)
    todo = np.arange(n)
    for _ in range(MAX_NEWTON_STEPS):
        r = todo
        xr, lr, hr = x[r], lo[r], hi[r]
        vr, dr = horner_with_slope(a[r], xr)
        v[r], d[r] = vr, dr
        pos = positive(vr, strict[r])
        lr = np.where(pos, np.maximum(lr, xr), lr)
        hr = np.where(pos, hr, np.minimum(hr, xr))
        with np.errstate(divide="ignore", invalid="ignore"):
            step = xr - vr / dr
        inside = np.isfinite(step) & (step > lr) & (step < hr)
        xn = np.where(inside, step, 0.5 * (lr + hr))
        tiny = 2 * np.spacing(np.maximum(np.abs(xn), np.abs(hr)))
        done = (np.abs(xn - xr) <= tiny) | (hr - lr <= tiny) | (np.abs(vr) <= noise[r])
        lo[r], hi[r] = lr, hr
        # a converged row keeps the point it evaluated (v and d belong to it)
        x[r] = np.where(done, xr, xn)
        todo = r[~done]
        if todo.size == 0:
            break
    # Newton from the positive side stays there: step past the root, by twice the last
    # Newton step (and 2 ulp) times 1, 4, 16, ... until the event side is reached
    result = np.where(positive(v, strict), hi, x)
    need = np.flatnonzero(positive(v, strict))
    with np.errstate(divide="ignore", invalid="ignore"):
        push = 2 * np.abs(v / d) + 2 * np.spacing(np.abs(x))
    push = np.where(np.isfinite(push), push, hi - x)
    for k in range(NUDGES):
        if need.size == 0:
            break
        cand = np.minimum(x[need] + push[need] * 4.0**k, hi[need])
        ok = ~positive(horner(a[need], cand), strict[need])
        result[need[ok]] = cand[ok]
        need = need[~ok]
    return result
