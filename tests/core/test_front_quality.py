"""Front-quality indicators against brute-force versions and hand-made fronts."""

import itertools

import numpy as np
import pytest

from slipmj.core import front_quality as fq
from slipmj.errors import InputError


def _brute_epsilon(found, ref):
    """Every reference point against every found point, dominated ones included."""
    return max(min(max(f[0] / r[0], f[1] / r[1]) for f in found) for r in ref)


def _brute_distance(found, ref):
    """Every found point on the found front (checked by definition) against every
    reference point: max over r of min(f/r), the largest over the found front."""
    front = [
        f
        for f in found
        if not any(g[0] <= f[0] and g[1] <= f[1] and (g[0] < f[0] or g[1] < f[1]) for g in found)
    ]
    return max(max(min(f[0] / r[0], f[1] / r[1]) for r in ref) for f in front)


def _brute_hypervolume(points, ref_point):
    """Area of the union of the boxes [p, ref_point] in (MNF, ln TSD): on the grid of
    every point's coordinates each cell is covered whole or not at all."""
    pts = [(p[0], np.log(p[1])) for p in points if p[0] < ref_point[0] and p[1] < ref_point[1]]
    rx, ry = ref_point[0], np.log(ref_point[1])
    xs = sorted({p[0] for p in pts} | {rx})
    ys = sorted({p[1] for p in pts} | {ry})
    area = 0.0
    for (x0, x1), (y0, y1) in itertools.product(zip(xs, xs[1:]), zip(ys, ys[1:])):
        if any(p[0] <= x0 and p[1] <= y0 for p in pts):
            area += (x1 - x0) * (y1 - y0)
    return area


def _random_cloud(rng, n):
    """Points around a convex front m s = 1, some on it and some behind, in decades of TSD."""
    m = rng.uniform(1.0, 10.0, n)
    s = np.exp(rng.uniform(0, 1, n) * 0.3) / m
    return np.column_stack([m, s])


@pytest.mark.parametrize("seed", range(8))
def test_indicators_match_brute_force_on_random_fronts(seed):
    rng = np.random.default_rng(seed)
    found, ref = _random_cloud(rng, 40), _random_cloud(rng, 30)
    ref_point = fq.worst_point(np.vstack([found, ref])) * np.array([1.1, 1.5])
    assert fq.epsilon(found, ref) == pytest.approx(_brute_epsilon(found, ref), rel=1e-12)
    assert fq.front_distance(found, ref) == pytest.approx(_brute_distance(found, ref), rel=1e-12)
    for pts in (found, ref):
        assert fq.hypervolume(pts, ref_point) == pytest.approx(
            _brute_hypervolume(pts, ref_point), rel=1e-12
        )


def test_hand_made_epsilon():
    ref = np.array([[1.0, 4.0], [2.0, 2.0], [4.0, 1.0]])
    assert fq.epsilon(ref, ref) == 1.0
    # Every point 3 % worse in MNF: e = 1.03 exactly (as floats compute 1.03 x / x).
    worse = ref * [1.03, 1.0]
    assert fq.epsilon(worse, ref) == pytest.approx(1.03, rel=1e-15)
    # The middle point missing: (2, 2) is covered by (1, 4) at e = 2 or (4, 1) at e = 2.
    assert fq.epsilon(ref[[0, 2]], ref) == pytest.approx(2.0, rel=1e-15)
    # Beating every reference point by 10 % in both objectives: e = 1/1.1 < 1.
    assert fq.epsilon(ref / 1.1, ref) == pytest.approx(1 / 1.1, rel=1e-15)
    # Dominated found points change nothing.
    assert fq.epsilon(np.vstack([ref, ref * 3]), ref) == 1.0


def test_hand_made_hypervolume_and_distance():
    ref_point = (5.0, np.e**3)  # ln TSD = 3
    one = np.array([[1.0, 1.0]])  # ln TSD = 0: box 4 N x 3
    assert fq.hypervolume(one, ref_point) == pytest.approx(12.0, rel=1e-15)
    two = np.array([[1.0, np.e], [3.0, 1.0]])  # 2 x 2 + 2 x 3
    assert fq.hypervolume(two, ref_point) == pytest.approx(10.0, rel=1e-15)
    assert fq.hypervolume_ratio(two, one, ref_point) == pytest.approx(10 / 12, rel=1e-15)
    assert fq.hypervolume(np.array([[6.0, 1.0]]), ref_point) == 0.0  # beyond the ref point
    # A found point 2 % behind (1, 1) in both objectives, another on the front.
    ref = np.array([[1.0, 1.0], [2.0, 0.5]])
    found = np.array([[1.02, 1.02], [2.0, 0.5]])
    assert fq.front_distance(found, ref) == pytest.approx(1.02, rel=1e-15)
    assert fq.front_distance(ref / 1.05, ref) == pytest.approx(1 / 1.05, rel=1e-15)


def test_quality_uses_the_grids_front_and_worst_point():
    rng = np.random.default_rng(3)
    grid = _random_cloud(rng, 200)
    q = fq.quality(grid, grid)
    assert q["epsilon"] == 1.0 and q["front_distance"] == 1.0
    assert q["hypervolume_ratio"] == pytest.approx(1.0, rel=1e-15)


def test_nan_rows_are_ignored_and_bad_input_is_refused():
    ref = np.array([[1.0, 1.0], [2.0, 0.5]])
    assert fq.epsilon(np.vstack([ref, [np.nan, 1.0]]), ref) == 1.0
    with pytest.raises(InputError, match="expected shape"):
        fq.epsilon(np.ones(3), ref)
    with pytest.raises(InputError, match="> 0"):
        fq.epsilon(np.array([[0.0, 1.0]]), ref)
    with pytest.raises(InputError, match="at least one"):
        fq.epsilon(np.array([[np.nan, 1.0]]), ref)
