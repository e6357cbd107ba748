"""The whole paper grid in MuJoCo (MPI, 44,681 runs of 10 s), against the closed form.

This is the sweep path at scale: sorted sub-batches, each run ending when it is done. It
takes about 16 s on the project's 2-core machine (``-m slow``; the default suite runs the
same checks on a sample of the grid). Measured (``slipmj run
experiments/fig08_mpi_pareto.yaml --set backend=mujoco``): MNF median / worst 0.00 /
0.52 %, TSD 0.02 / 0.50 %, every stop / no-stop answer the same, stop times within
1.1 ms, 37,588 of the 37,592 Pareto-optimal pairs and no other.
"""

import numpy as np
import pytest

from slipmj.core.grids import paper_grid
from slipmj.core.pareto import pareto_mask
from slipmj.gripper.simulate import simulate
from slipmj.onedim import closed_form

#: The whole grid (``-m slow``) and, in the default suite, every 61st pair (733 pairs over
#: every K_P row; 61 is prime to the 491 K_I values of a row).
GRIDS = [
    pytest.param(1, marks=pytest.mark.slow, id="whole grid"),
    pytest.param(61, id="every 61st pair"),
]


@pytest.fixture(scope="module", params=GRIDS)
def grid(request):
    kp, ki = (g[:: request.param] for g in paper_grid())
    return simulate("mpi", kp, ki, duration=10.0), closed_form.solve("mpi", kp, ki)


def test_metrics_agree_on_every_pair(grid):
    mj, exact = grid
    for m in ("mnf", "tsd"):
        rel = np.abs(getattr(mj, m) / getattr(exact, m) - 1)
        assert np.median(rel) <= 0.002 and rel.max() <= 0.01, (m, np.median(rel), rel.max())


def test_every_run_stops_when_the_exact_one_does(grid):
    mj, exact = grid
    assert np.all(np.isfinite(mj.stop_time)) and np.all(np.isfinite(exact.stop_time))
    assert np.max(np.abs(mj.stop_time - exact.stop_time)) < 2e-3
    assert np.max(mj.extras["ended_at"]) < 2.0  # every run ended early, settled


def test_the_pareto_optimal_gains_are_the_exact_models(grid):
    mj, exact = grid
    ours = pareto_mask(np.column_stack([mj.mnf, mj.tsd]))
    theirs = pareto_mask(np.column_stack([exact.mnf, exact.tsd]))
    assert not np.any(ours & ~theirs)
    # measured on the whole grid: 4 of 37,592 missed; on a sample one borderline pair (two
    # neighbours within MuJoCo's 0.5 % of each other) may be the sample's whole miss
    assert ours.sum() >= 0.999 * theirs.sum() - 1
