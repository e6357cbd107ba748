"""Tied sets of Pareto-optimal gains as K_I intervals, against a brute-force reading."""

from __future__ import annotations

import numpy as np

from slipmj.core.controllers import MPI
from slipmj.core.grids import gain_grid
from slipmj.core.results import RunResult
from slipmj.figures.gains import intervals, shared_fraction


def _result(mnf, tsd, kp, ki):
    n = kp.size
    return RunResult(
        controller=MPI,
        kp=kp,
        ki=ki,
        mnf=np.asarray(mnf, float),
        tsd=np.asarray(tsd, float),
        stop_time=np.zeros(n),
        finite_slip=np.ones(n, bool),
        diverged=np.zeros(n, bool),
        method="test",
        duration=1.0,
    )


def test_intervals_are_the_maximal_runs_of_identical_results():
    kp, ki = gain_grid([10.0, 20.0], [10.0, 20.0, 30.0, 40.0, 50.0])
    # K_P = 10: K_I 10 alone, 20-50 one run (a tie; 1e-14 apart is round-off, still a tie).
    # K_P = 20: K_I 10 and 30 give the same run but are not neighbours; 40-50 tie.
    mnf = [1, 2, 2, 2 + 1e-14, 2, 3, 4, 3, 5, 5]
    tsd = [9, 8, 8, 8, 8, 7, 6, 7, 5, 5]
    r = _result(mnf, tsd, kp, ki)
    front = np.arange(r.n)
    iv = intervals(r, front)
    got = sorted(zip(iv.kp, iv.ki_lo, iv.ki_hi, iv.count))
    assert got == [
        (10, 10, 10, 1),
        (10, 20, 50, 4),
        (20, 10, 10, 1),
        (20, 20, 20, 1),
        (20, 30, 30, 1),
        (20, 40, 50, 2),
    ]
    assert iv.ki_step == 10


def test_intervals_cover_a_front_exactly_once():
    """Brute force: expanding the intervals gives back the front's pairs, each once, and
    every pair of an interval has that interval's MNF and TSD."""
    rng = np.random.default_rng(3)
    kp, ki = gain_grid(np.arange(10.0, 20.0), np.arange(10.0, 40.0))
    runs = rng.integers(0, 4, size=kp.size)  # few distinct runs: many ties
    r = _result(runs * 1.0, 10.0 - runs, kp, ki)
    front = np.flatnonzero(rng.random(kp.size) < 0.6)
    iv = intervals(r, front)
    covered = []
    for j in range(iv.n):
        members = [(iv.kp[j], k) for k in np.arange(iv.ki_lo[j], iv.ki_hi[j] + 1)]
        assert len(members) == iv.count[j]
        for p in members:
            i = int(np.flatnonzero((kp == p[0]) & (ki == p[1]))[0])
            assert (r.mnf[i], r.tsd[i]) == (iv.mnf[j], iv.tsd[j])
        covered += members
    want = sorted(zip(kp[front], ki[front]))
    assert sorted(covered) == want and len(covered) == len(set(covered))


def test_shared_fraction():
    a = np.array([[1, 1], [1, 2], [2, 2]])
    assert shared_fraction(a, a) == 1.0
    assert shared_fraction(a, a[:2]) == 2 / 3
    assert shared_fraction(a[:1], a[2:]) == 0.0
