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
    # Evaluated pairs whose objectives put pairs 0..4 on a front (by kp) and 5..9 off it.
    kp = np.array([20, 30, 40, 50, 60, 25, 35, 45, 55, 65], float)
    ki = np.array([100, 150, 200, 250, 300, 400, 400, 400, 400, 400], float)
    mnf = np.array([10, 11, 15, 16, 30, 40, 40, 40, 40, np.nan])
    tsd = np.array([1.0, 0.5, 0.45, 0.2, 0.1, 2.0, 2.0, 2.0, 2.0, 2.0])
    p, i = fill.propose(kp, ki, mnf, tsd, 20, BOX, np.random.default_rng(1))
    assert p.shape == i.shape == (20,)
    assert np.all((p >= 10) & (p <= 100) & (i >= 10) & (i <= 500))
    # 18 fill gaps (2 go around the ends), as many in each gap as the shares say: the
    # first, third... on the segment of its two neighbours (ki = 5 kp on this front),
    # the others around it (off the line, within 5 spreads).
    on_line = np.isclose(i, 5 * p, rtol=1e-12)
    widths = fill.gap_widths(mnf[:5], tsd[:5])
    k = fill.shares(widths, 18)
    assert on_line.sum() == np.sum((k + 1) // 2)
    counts = [np.sum(on_line & (p > kp[j]) & (p < kp[j + 1])) for j in range(4)]
    assert counts == list((k + 1) // 2), (counts, k)
    # |ki - 5 kp| of a pair moved by (d kp, d ki) off the line is |d ki - 5 d kp|; the
    # gap's (not the ends') are the smallest, within 5 of their standard deviations.
    sd = fill.GAP_SPREAD * np.hypot(490, 5 * 90)
    gap_off = np.sort(np.abs(i - 5 * p)[~on_line])[: 18 - on_line.sum()]
    assert gap_off.max() < 5 * sd
    # Deterministic given the generator's state.
    again = fill.propose(kp, ki, mnf, tsd, 20, BOX, np.random.default_rng(1))
    assert np.array_equal(again[0], p) and np.array_equal(again[1], i)


def test_with_no_finite_point_the_proposals_are_uniform_in_the_box():
    nan = np.full(3, np.nan)
    p, i = fill.propose(nan, nan, nan, nan, 5, BOX, np.random.default_rng(0))
    assert np.all((p >= 10) & (p <= 100) & (i >= 10) & (i <= 500)) and len(set(p)) == 5
