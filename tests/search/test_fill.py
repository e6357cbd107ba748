"""The gap filling of the kept sampler (slipmj.search.fill) against brute force and the
epsilon indicator it is meant to lower."""

import itertools

import numpy as np
import pytest

from slipmj.core import front_quality as fq
from slipmj.search import Bounds, fill

BOX = Bounds(10.0, 100.0, 10.0, 500.0)


def _front(rng, n):
    """A random front of ``n`` points: MNF rising, TSD falling (N, m)."""
    mnf = np.sort(rng.uniform(20, 100, n))
    tsd = np.sort(rng.uniform(0.01, 0.5, n))[::-1]
    return mnf, tsd


def test_a_gap_s_width_is_the_epsilon_of_the_corner_it_may_hide():
    # The worst front point between neighbours a and b is their corner (MNF_a, TSD_b):
    # the epsilon indicator of {a, b} against it is exp(width), by front_quality.
    rng = np.random.default_rng(3)
    mnf, tsd = _front(rng, 12)
    widths = fill.gap_widths(mnf, tsd)
    for j in range(11):
        found = np.array([[mnf[j], tsd[j]], [mnf[j + 1], tsd[j + 1]]])
        corner = np.array([[mnf[j], tsd[j + 1]]])
        assert np.exp(widths[j]) == pytest.approx(fq.epsilon(found, corner), rel=1e-12)


def test_shares_minimise_the_widest_piece_like_brute_force():
    rng = np.random.default_rng(5)
    for _ in range(20):
        w = rng.uniform(0.001, 0.05, 4)
        n = int(rng.integers(1, 8))
        k = fill.shares(w, n)
        assert k.sum() == n and np.all(k >= 0)
        best = min(
            np.max(w / (np.array(c) + 1))
            for c in itertools.product(range(n + 1), repeat=4)
            if sum(c) == n
        )
        assert np.max(w / (k + 1)) == pytest.approx(best, rel=1e-12)


def test_proposals_lie_between_front_neighbours_in_the_box():
    # Evaluated pairs whose objectives put pairs 0..4 on a front (by kp) and 5..9 off it;
    # the front's gains lie on the line ki = 5 kp, away from the box's edges.
    kp = np.array([20, 30, 40, 50, 60, 25, 35, 45, 55, 65], float)
    ki = np.array([100, 150, 200, 250, 300, 400, 400, 400, 400, 400], float)
    mnf = np.array([10, 11, 15, 16, 30, 40, 40, 40, 40, np.nan])
    tsd = np.array([1.0, 0.5, 0.45, 0.2, 0.1, 2.0, 2.0, 2.0, 2.0, 2.0])
    p, i = fill.propose(kp, ki, mnf, tsd, 20, BOX, np.random.default_rng(1))
    assert p.shape == i.shape == (20,)
    assert np.all((p >= 10) & (p <= 100) & (i >= 10) & (i <= 500))
    # 20 pairs: 2 around the ends, 6 around front points, 12 in the gaps, as many in
    # each as the shares say, all on the line (every segment joins two front points).
    n_gap, n_local = 20 - 2 - 6, 6
    k = fill.shares(fill.gap_widths(mnf[:5], tsd[:5]), n_gap)
    gp, gi = p[:n_gap], i[:n_gap]
    assert np.allclose(gi, 5 * gp, rtol=1e-12)
    row = 0
    for j in np.flatnonzero(k):
        for s in range(k[j]):
            x = gp[row]
            if s % 2 == 0:  # on the gap's own segment, in the middle half of stratum s
                t = (x - kp[j]) / (kp[j + 1] - kp[j])
                assert (s + 0.25) / k[j] <= t <= (s + 0.75) / k[j], (j, s, t)
            else:  # on a segment of front points up to 3 places either side
                assert kp[max(j - 2, 0)] <= x <= kp[min(j + 3, 4)], (j, s, x)
            row += 1
    # The local pairs lie around front points, within 5 of their standard deviations.
    lp, li = p[n_gap : n_gap + n_local], i[n_gap : n_gap + n_local]
    d_kp = np.abs(lp[:, None] - kp[None, :5]) / 90  # in box widths
    d_ki = np.abs(li[:, None] - ki[None, :5]) / 490
    dist = np.min(np.maximum(d_kp, d_ki), axis=1)
    assert dist.max() < 5 * fill.LOCAL_SPREAD
    # Deterministic given the generator's state.
    again = fill.propose(kp, ki, mnf, tsd, 20, BOX, np.random.default_rng(1))
    assert np.array_equal(again[0], p) and np.array_equal(again[1], i)


def test_every_other_pair_near_the_box_s_edge_is_put_on_it():
    # A front along K_I = 495 (1 % of the box below its top): no pair between its points
    # reaches K_I = 500, where (PI's case) the true front lies.
    kp = np.linspace(40, 60, 8)
    ki = np.full(8, 495.0)
    mnf = kp.copy()
    tsd = 1.0 / kp
    p, i = fill.propose(kp, ki, mnf, tsd, 50, BOX, np.random.default_rng(2))
    odd = np.arange(50) % 2 == 1
    near = i > 500 - fill.SNAP * 490
    assert np.all(i[odd & near] == 500) and np.sum(odd & near) >= 20
    # The other gap pairs stay on their segments, at K_I = 495.
    assert np.all(i[:30][~odd[:30]] == 495)
    # K_P is far from its edges (40-60 of 10-100): never moved.
    assert not np.any(p == 10) and not np.any(p == 100)


def test_off_segment_gap_pairs_reach_a_regime_the_neighbours_miss():
    # Two regimes interleaved along the front: points 0, 2, 4 have K_I 100, points
    # 1, 3, 5 300 (MPI: one holds MNF = K_P v0, the next not). The segment of a
    # gap joins the two regimes; the moved pairs also join points of one regime.
    kp = np.array([20.0, 22, 24, 26, 28, 30])
    ki = np.array([100.0, 300, 100, 300, 100, 300])
    mnf = kp.copy()
    tsd = 1.0 / kp**2
    p, i = fill.propose(kp, ki, mnf, tsd, 50, BOX, np.random.default_rng(4))
    gap = slice(0, 50 - 5 - 15)
    one_regime = (np.abs(i[gap] - 100) < 1e-9) | (np.abs(i[gap] - 300) < 1e-9)
    assert one_regime.sum() >= 3, i[gap]


def test_with_no_finite_point_the_proposals_are_uniform_in_the_box():
    nan = np.full(3, np.nan)
    p, i = fill.propose(nan, nan, nan, nan, 5, BOX, np.random.default_rng(0))
    assert np.all((p >= 10) & (p <= 100) & (i >= 10) & (i <= 500)) and len(set(p)) == 5
