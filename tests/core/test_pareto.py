"""Pareto fronts against brute force."""

import numpy as np
import pytest
from oracles import pareto_mask_brute_force

from slipmj.core.pareto import pareto_front, pareto_mask


@pytest.mark.parametrize("seed", range(40))
def test_matches_brute_force_on_random_sets(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 200))
    if seed % 2:  # small integer grid: many duplicates and ties in either objective
        points = rng.integers(0, 8, size=(n, 2)).astype(float)
    else:
        points = rng.random((n, 2))
    if seed % 5 == 0:
        points[rng.integers(0, n, size=3)] = np.nan
    np.testing.assert_array_equal(pareto_mask(points), pareto_mask_brute_force(points))


def test_duplicates_and_ties():
    points = np.array([[1, 5], [1, 5], [1, 6], [2, 4], [3, 4], [0, 9], [np.nan, 0.0]])
    assert list(pareto_mask(points)) == [True, True, False, True, False, True, False]
    assert list(pareto_front(points)) == [5, 0, 1, 3]


def test_front_of_the_mnf_tsd_trade_off_is_monotone():
    """Sorted by MNF, the front's TSD strictly falls (otherwise a point is dominated)."""
    rng = np.random.default_rng(7)
    points = rng.random((5000, 2))
    front = pareto_front(points)
    assert np.all(np.diff(points[front, 0]) >= 0)
    assert np.all(np.diff(points[front, 1]) < 0)


def test_rejects_wrong_shape():
    with pytest.raises(ValueError, match=r"\(n, 2\)"):
        pareto_mask(np.zeros((4, 3)))


def test_round_off_does_not_decide_dominance():
    """Values equal to 12 significant digits tie; exactly compared, round-off would rank them."""
    a = np.array([[20.0, 0.119332], [20.0 * (1 + 1e-15), 0.119332], [30.0, 0.05]])
    assert list(pareto_mask(a)) == [True, True, True]  # a tie: both kept
    assert list(pareto_mask(a, digits=None)) == [True, False, True]


def test_mpi_holding_from_the_start_ties_across_ki():
    """MPI whose PI output peaks at t = 0 holds K_P v0: MNF and TSD do not depend on K_I."""
    from slipmj.onedim import closed_form

    r = closed_form.solve("mpi", 60.0, [10.0, 100.0, 300.0, 500.0])
    assert np.all(r.mnf == 60.0) and np.all(r.tsd == r.tsd[0])


def test_distinct_points_counts_each_objective_pair_once():
    from slipmj.core.pareto import distinct_points

    points = np.array([[1.0, 5.0], [1.0, 5.0], [2.0, 4.0], [1.0, 5.0 * (1 + 1e-15)]])
    assert distinct_points(points, pareto_front(points)) == 2


@pytest.mark.parametrize("seed", range(6))
def test_a_groups_front_leaves_out_the_runs_that_dropped_the_object(seed):
    """A dropped run ends where the object left the grasp, so its TSD is no stop's: the
    group's front is the brute-force front of the runs that kept the object, and a drop
    with the lowest MNF and TSD of all is not on it."""
    from slipmj.core.controllers import Controller
    from slipmj.core.groups import Case, Group
    from slipmj.core.plant import Plant
    from slipmj.core.results import RunResult

    rng = np.random.default_rng(seed)
    n = 60
    mnf, tsd = rng.random(n) + 0.1, rng.random(n) + 0.1
    dropped = rng.random(n) < 0.3
    mnf[0], tsd[0], dropped[0] = 0.01, 0.01, True  # it would dominate every other run
    result = RunResult(
        controller=Controller.of("pi"),
        kp=rng.random(n),
        ki=rng.random(n),
        mnf=mnf,
        tsd=tsd,
        stop_time=np.full(n, np.nan),
        finite_slip=~dropped,
        diverged=np.zeros(n, bool),
        method="test",
        duration=1.0,
        extras={"dropped": dropped},
    )
    group = Group.of(Case(0, "", None, Plant()), Controller.of("pi"), result)
    kept = np.column_stack([mnf, tsd])
    kept[dropped] = np.nan
    want = np.flatnonzero(pareto_mask_brute_force(kept))
    assert sorted(group.front) == list(want) and 0 not in group.front
    assert not dropped[group.front].any()
