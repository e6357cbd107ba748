"""The rest of a slide whose slip per interval has become a sum of one or two geometric
modes: the sum of those modes over the intervals left.

A linear loop that slides without stopping (an over-damped PI on its friction cones)
moves by ``d_j = A q^j + B r^j`` in its j-th interval of equal length once its faster
modes have died (``1 > q > |r|``). Given the last increments of such a slide, this module
finds its modes and sums them to the end of the run, or says that the increments are not
(yet) such a sum. It is what the MuJoCo loop's *decaying* end
(:mod:`slipmj.gripper.loop`) adds to a free object's slip.

* One mode: every ratio ``d_{j+1} / d_j`` equals ``q`` to ``ratio_tol`` of ``1 - q``.
* Two modes: ``d_{j+2} = (q + r) d_{j+1} - q r d_j``, the recurrence fitted to the
  latest increments and checked on the earliest to ``fit_tol`` of it, with real roots
  ``1 > q > |r|`` and a slow mode that slides forward (``A > 0``). Near critical damping
  (the two rates within 10 % of each other) the second mode dies slowly, and waiting for
  one mode alone can outlast the solver's convergence (MuJoCo's noslip reaches its cap
  first).

Units: the increments' (m), the intervals' count (-).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: One mode: the ratios' spread at most this fraction of 1 - q (-).
RATIO_TOL = 1e-6  # (-)
#: Two modes: the recurrence's miss on the earliest increment at most this fraction of it
#: (-); MuJoCo's converged increments follow theirs to 1e-10 or better.
FIT_TOL = 1e-7  # (-)
#: Two modes are looked for only where one does not fit and the increments' second
#: difference of ratios is this far from zero (-): below it the two-mode fit is
#: ill-conditioned (a second mode that has all but died).
SECOND_MODE_SEEN = 1e-6  # (-)


@dataclass(frozen=True)
class Rest:
    """What :func:`rest_of_slide` found, ``(n,)`` arrays: ``ok`` (the increments are one
    or two modes), ``slip`` (the rest of the slip over the intervals left, m; 0 where not
    ok), ``slow`` (the slow mode's ratio q per interval, -), ``speed_factor`` (the slip
    speed at the end over the speed now, -)."""

    ok: np.ndarray
    slip: np.ndarray
    slow: np.ndarray
    speed_factor: np.ndarray


def _geometric(first: np.ndarray, q: np.ndarray, intervals: int, part: float) -> np.ndarray:
    """``sum_{m=1..intervals} first q^m`` plus a part interval ``part`` (0..1) pro rata."""
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        whole = first * q * (1.0 - q**intervals) / (1.0 - q)
        return whole + first * q ** (intervals + 1) * part


def rest_of_slide(
    increments: np.ndarray,
    intervals: int,
    part: float = 0.0,
    ratio_tol: float = RATIO_TOL,
    fit_tol: float = FIT_TOL,
) -> Rest:
    """The rest of each slide, from its last increments ``(n, k)`` (oldest first, m;
    ``k >= 4``), over ``intervals`` more whole intervals and a part interval ``part``
    (0..1) (module doc)."""
    d = np.asarray(increments, float)
    ok = np.all(d > 0, axis=1) & np.all(np.isfinite(d), axis=1)
    safe = np.where(ok[:, None], d, 1.0)
    ratios = safe[:, 1:] / safe[:, :-1]
    q1 = ratios[:, -1]
    one = ok & (q1 < 1.0)
    one &= ratios.max(axis=1) - ratios.min(axis=1) <= ratio_tol * (1.0 - q1)
    slip = np.where(one, _geometric(safe[:, -1], np.where(one, q1, 0.5), intervals, part), 0.0)
    slow = np.where(one, q1, np.nan)
    factor = np.where(one, np.where(one, q1, 0.5) ** (intervals + part), np.nan)
    # two modes, where one does not fit: the recurrence from the latest three increments
    d0, d1, d2, d3 = safe[:, -4], safe[:, -3], safe[:, -2], safe[:, -1]
    det = d1 * d1 - d0 * d2
    two = ok & ~one & (np.abs(det) > SECOND_MODE_SEEN * d1 * d1)
    det = np.where(two, det, 1.0)
    # d2 = c1 d1 + c2 d0 and d3 = c1 d2 + c2 d1
    c1 = (d2 * d1 - d3 * d0) / det
    c2 = (d3 * d1 - d2 * d2) / det
    disc = c1 * c1 + 4.0 * c2
    two &= disc > 0
    root = np.sqrt(np.where(two, disc, 1.0))
    q, r = (c1 + root) / 2.0, (c1 - root) / 2.0
    two &= (q < 1.0) & (np.abs(r) < q)
    # checked on the earlier increments: each must be what the recurrence says
    for j in range(d.shape[1] - 4):
        predicted = c1 * safe[:, j + 1] + c2 * safe[:, j]
        two &= np.abs(safe[:, j + 2] - predicted) <= fit_tol * safe[:, j + 2]
    # amplitudes of the modes in the latest interval: d3 = a + b, d2 = a / q + b / r
    gap = np.where(two, q - r, 1.0)
    a = np.where(two, (d3 - r * d2) * q / gap, 0.0)  # the slow mode's part of d3
    b = np.where(two, d3 - a, 0.0)
    two &= a > 0
    qs, rs = np.where(two, q, 0.5), np.where(two, r, 0.5)
    both = _geometric(a, qs, intervals, part) + _geometric(b, rs, intervals, part)
    slip = np.where(two, both, slip)
    slow = np.where(two, qs, slow)
    with np.errstate(invalid="ignore", divide="ignore"):
        end = a * qs ** (intervals + part) + b * rs ** (intervals + part)
        factor = np.where(two, end / np.where(two, d3, 1.0), factor)
    found = one | two
    return Rest(found, np.where(found, slip, 0.0), slow, factor)
