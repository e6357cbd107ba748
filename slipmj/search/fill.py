"""Gain pairs that fill the largest gaps of a found Pareto front (MNF, TSD minimised).

What bounds the epsilon indicator of a found front is what lies between its points: a
front point hidden between two neighbours ``a`` and ``b`` of the found front (``a`` of
smaller MNF, so of larger TSD) can sit as low as the corner ``(MNF_a, TSD_b)``, where the
nearest of the two covers it only within ``min(TSD_a / TSD_b, MNF_b / MNF_a)``. That
factor, in its logarithm, is each gap's width here: split into ``k + 1`` pieces, a gap's
width is about ``1 / (k + 1)`` of it, so ``n`` new pairs are shared out one at a time to
the gap that is widest after its share (water filling).

A gap's pairs are drawn on the segment between the gains of its two ends, one in each of
``k`` equal strata (the front is the image of a curve in the gains, and neighbours on the
front are near each other on it), every other one moved off the segment: neighbours can
lie in two regimes (MPI: one holds MNF = K_P v0, the next does not), and then the gains
between them map elsewhere. Each front end gets pairs around its own gains (the front
may go on past it: nothing above bounds those gaps). No knowledge of the true
front is used: only the points evaluated so far.
"""

from __future__ import annotations

import numpy as np

from slipmj.core.pareto import pareto_front

#: Share of a batch spent around the two ends of the found front (the rest fills gaps).
END_SHARE = 0.1
#: Spread of the pairs around a front end: this fraction of the box's width, per gain.
END_SPREAD = 0.02
#: Spread of every other gap pair around its segment, as a fraction of the box's width.
GAP_SPREAD = 0.005


def gap_widths(mnf: np.ndarray, tsd: np.ndarray) -> np.ndarray:
    """ln of the worst-case epsilon between neighbours of a front sorted by increasing
    MNF (so decreasing TSD), ``(n - 1,)``: ``min(ln(TSD_j / TSD_j+1), ln(MNF_j+1 / MNF_j))``."""
    return np.minimum(np.log(tsd[:-1] / tsd[1:]), np.log(mnf[1:] / mnf[:-1]))


def shares(widths: np.ndarray, n: int) -> np.ndarray:
    """New pairs per gap, ``(len(widths),)`` summing to ``n``: each given in turn to the
    gap of largest ``width / (pairs + 1)`` (ties: the first)."""
    k = np.zeros(widths.size, dtype=np.int64)
    for _ in range(n):
        k[np.argmax(widths / (k + 1))] += 1
    return k


def propose(kp, ki, mnf, tsd, n: int, bounds, rng: np.random.Generator):
    """``n`` gain pairs (K_P, K_I, ``(n,)`` each, inside ``bounds``) filling the gaps of
    the front of the evaluated pairs ``kp, ki`` with objectives ``mnf, tsd`` (NaN for a
    failed run). Deterministic given ``rng``'s state."""
    kp, ki = np.asarray(kp, float), np.asarray(ki, float)
    points = np.column_stack([mnf, tsd]).astype(float)
    ok = np.flatnonzero(np.all(np.isfinite(points), axis=1) & np.all(points > 0, axis=1))
    front = ok[pareto_front(points[ok], digits=None)] if ok.size else ok
    front = front[np.argsort(points[front, 0], kind="stable")]
    lo = np.array([bounds.kp_min, bounds.ki_min])
    hi = np.array([bounds.kp_max, bounds.ki_max])
    gains = np.column_stack([kp, ki])
    out = np.empty((0, 2))
    if front.size == 0:  # nothing to go by: uniform in the box
        out = lo + rng.random((n, 2)) * (hi - lo)
    else:
        n_ends = n if front.size < 2 else int(round(END_SHARE * n))
        k = shares(gap_widths(points[front, 0], points[front, 1]), n - n_ends)
        pieces = []
        for j in np.flatnonzero(k):
            t = (np.arange(k[j]) + rng.random(k[j])) / k[j]
            a, b = gains[front[j]], gains[front[j + 1]]
            on = a + t[:, None] * (b - a)
            # Every other one around the segment: the front may leave it (a regime
            # change between a and b: the gains in between map elsewhere).
            off = rng.normal(size=on.shape) * GAP_SPREAD * (hi - lo)
            pieces.append(on + off * (np.arange(k[j]) % 2 == 1)[:, None])
        ends = gains[front[[0, -1]]]
        which = np.arange(n_ends) % 2  # alternately the low-MNF and the low-TSD end
        pieces.append(ends[which] + rng.normal(size=(n_ends, 2)) * END_SPREAD * (hi - lo))
        out = np.vstack(pieces)
    out = np.clip(out, lo, hi)
    return out[:, 0].copy(), out[:, 1].copy()
