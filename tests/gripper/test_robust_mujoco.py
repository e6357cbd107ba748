"""Robust gains in MuJoCo: the 1-D worst case over a set's corners holds in the gripper."""

import numpy as np
import pytest

pytest.importorskip("mujoco")

from slipmj.analysis.robust_mujoco import MEDIAN_TOLERANCE, WORST_TOLERANCE, verify  # noqa: E402
from slipmj.experiments import robust  # noqa: E402
from slipmj.experiments.uncertainty import parse  # noqa: E402


@pytest.mark.parametrize("controller, kp, ki", [("mpi", 20.0, 150.0), ("pi", 30.0, 140.0)])
def test_worst_case_over_corners_holds_in_mujoco(controller, kp, ki):
    s = parse({"plant.mu": [0.5, 0.9], "plant.mass": [0.8, 1.2], "plant.v0": [1.0, 2.0]})
    corners = [m for m in s.corners() if m.plant.mass == 1.2]  # 4 of the 8, to keep it short
    r = verify(controller, [kp], [ki], s, 3.0, members=corners)
    # The exact side is the reduction of core.robust over the same members.
    w = robust.worst_case(controller, [kp], [ki], corners, 3.0)
    np.testing.assert_allclose(r["mnf_worst_exact"], w.mnf_worst, rtol=1e-12)
    np.testing.assert_allclose(r["tsd_worst_exact"], w.tsd_worst, rtol=1e-12)
    for m in ("mnf", "tsd"):
        assert r[f"median_{m}"] <= MEDIAN_TOLERANCE, r
        assert r[f"worst_{m}"] <= WORST_TOLERANCE, r
        assert np.all(np.abs(r[f"rel_{m}_worst"]) <= WORST_TOLERANCE), r
    assert r["holds"]
