"""Gain pairs that fill the largest gaps of a found Pareto front (MNF, TSD minimised)
and refine the points it has.

What bounds the epsilon indicator of a found front is what lies between its points: a
front point hidden between two neighbours ``a`` and ``b`` of the found front (``a`` of
smaller MNF, so of larger TSD) can sit as low as the corner ``(MNF_a, TSD_b)``, where the
nearest of the two covers it only within ``min(TSD_a / TSD_b, MNF_b / MNF_a)``. That
factor, in its logarithm, is each gap's width here: split into ``k + 1`` pieces, a gap's
width is about ``1 / (k + 1)`` of it, so the gap pairs are shared out one at a time to
the gap that is widest after its share (water filling).

A batch (:func:`propose`) has three parts:

- **gap pairs** (60 %): a gap's ``k`` pairs sit at the middles of ``k`` equal strata of
  the segment between the gains of its two ends (jittered by a quarter stratum: a pair
  at a stratum's edge, next to an end, would split nothing). Every other one is put
  instead on the segment between two other front points, up to :data:`SKIP_WINDOW`
  places before and after the gap, where it would land at the same MNF: neighbours
  on the front can lie in two regimes (MPI: one holds MNF = K_P v0, the next does not),
  and then the gains between them map elsewhere, while points further along of one
  regime still bracket the gap.
- **local pairs** (30 %): around front points (normal, :data:`LOCAL_SPREAD` of the box per
  gain), chosen with weights the widths of their two gaps: the found points are
  themselves behind the true front (by up to 1 % at 900 evaluations on PI), which no
  pair between them corrects.
- **end pairs** (10 %): around the front's two ends (normal, :data:`END_SPREAD`), where
  nothing bounds it.

Every other pair of the batch has each gain that lies within :data:`SNAP` of the box's
edge set to the edge: the box often cuts the front (PI's holds K_I = K_I,max from MNF
of about 31 N on, MPI's much of K_I = K_I,min), and a point a little inside it is behind
the front by more than the gap to its neighbours shows. No knowledge of the true front
is used: only the points evaluated so far.
"""

from __future__ import annotations

import numpy as np

from slipmj.core.pareto import pareto_front

#: Share of a batch spent around the two ends of the found front.
END_SHARE = 0.1
#: Spread of the pairs around a front end: this fraction of the box's width, per gain.
END_SPREAD = 0.02
#: Share of a batch spent around the found front's points (refining them).
LOCAL_SHARE = 0.3
#: Spread of those pairs around their front point: this fraction of the box's width.
LOCAL_SPREAD = 0.01
#: How many front points before and after a gap the off-segment gap pairs may join.
SKIP_WINDOW = 3
#: A gain this close to the box's edge (a fraction of its width) is set on it, in every
#: other pair.
SNAP = 0.05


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


def _gap_pairs(j, k, front, gains, log_mnf, rng):
    """``k`` pairs for the gap between front points ``j`` and ``j + 1``, ``(k, 2)``:
    the middles of ``k`` strata of its segment (jittered), every other one on a segment
    between front points up to :data:`SKIP_WINDOW` places either side, at the MNF the
    stratum's middle would have by linear interpolation in ln MNF."""
    t = (np.arange(k) + 0.5 + 0.5 * (rng.random(k) - 0.5)) / k
    a, b = gains[front[j]], gains[front[j + 1]]
    out = a + t[:, None] * (b - a)
    moved = np.arange(k) % 2 == 1
    m = int(moved.sum())
    left = j - rng.integers(0, min(SKIP_WINDOW, j + 1), m)
    right = j + 1 + rng.integers(0, min(SKIP_WINDOW, front.size - j - 1), m)
    target = log_mnf[j] + t[moved] * (log_mnf[j + 1] - log_mnf[j])
    s = (target - log_mnf[left]) / np.maximum(log_mnf[right] - log_mnf[left], 1e-300)
    ga, gb = gains[front[left]], gains[front[right]]
    out[moved] = ga + s[:, None] * (gb - ga)
    return out


def propose(kp, ki, mnf, tsd, n: int, bounds, rng: np.random.Generator):
    """``n`` gain pairs (K_P, K_I, ``(n,)`` each, inside ``bounds``) filling the gaps of
    the front of the evaluated pairs ``kp, ki`` with objectives ``mnf, tsd`` (NaN for a
    failed run) and refining its points. Deterministic given ``rng``'s state."""
    kp, ki = np.asarray(kp, float), np.asarray(ki, float)
    points = np.column_stack([mnf, tsd]).astype(float)
    ok = np.flatnonzero(np.all(np.isfinite(points), axis=1) & np.all(points > 0, axis=1))
    front = ok[pareto_front(points[ok], digits=None)] if ok.size else ok
    front = front[np.argsort(points[front, 0], kind="stable")]
    lo = np.array([bounds.kp_min, bounds.ki_min])
    hi = np.array([bounds.kp_max, bounds.ki_max])
    gains = np.column_stack([kp, ki])
    if front.size == 0:  # nothing to go by: uniform in the box
        return _split(np.clip(lo + rng.random((n, 2)) * (hi - lo), lo, hi))
    n_ends = n if front.size < 2 else int(round(END_SHARE * n))
    n_local = 0 if front.size < 2 else int(round(LOCAL_SHARE * n))
    widths = gap_widths(points[front, 0], points[front, 1])
    k = shares(widths, n - n_ends - n_local)
    log_mnf = np.log(points[front, 0])
    pieces = [_gap_pairs(j, k[j], front, gains, log_mnf, rng) for j in np.flatnonzero(k)]
    if n_local:
        # A front point's weight: its two gaps' widths, plus their mean, so that a point
        # between two narrow gaps is still refined now and then.
        w = np.zeros(front.size)
        w[:-1] += widths
        w[1:] += widths
        w += w.mean()
        pick = rng.choice(front.size, n_local, p=w / w.sum())
        noise = rng.normal(size=(n_local, 2)) * (LOCAL_SPREAD * (hi - lo))
        pieces.append(gains[front[pick]] + noise)
    ends = gains[front[[0, -1]]]
    which = np.arange(n_ends) % 2  # alternately the low-MNF and the low-TSD end
    pieces.append(ends[which] + rng.normal(size=(n_ends, 2)) * END_SPREAD * (hi - lo))
    out = np.vstack(pieces)
    # Every other pair onto the box's edge where it is near it (the box cuts the front).
    alt = (np.arange(out.shape[0]) % 2 == 1)[:, None]
    near_lo = (out - lo) < SNAP * (hi - lo)
    near_hi = (hi - out) < SNAP * (hi - lo)
    out = np.where(alt & near_lo, lo, np.where(alt & near_hi, hi, out))
    return _split(np.clip(out, lo, hi))


def _split(out: np.ndarray):
    return out[:, 0].copy(), out[:, 1].copy()
