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
    _assert_holds(r, robust.worst_case(controller, [kp], [ki], corners, 3.0))


def _assert_holds(r, w):
    """``verify``'s result ``r`` against the exact worst case ``w`` (core.robust's
    reduction over the same members): the exact side equal to round-off, and MuJoCo's
    figures within the cross-validation's tolerances."""
    np.testing.assert_allclose(r["mnf_worst_exact"], w.mnf_worst, rtol=1e-12)
    np.testing.assert_allclose(r["tsd_worst_exact"], w.tsd_worst, rtol=1e-12)
    for m in ("mnf", "tsd"):
        assert r[f"median_{m}"] <= MEDIAN_TOLERANCE, r
        assert r[f"worst_{m}"] <= WORST_TOLERANCE, r
        assert np.all(np.abs(r[f"rel_{m}_worst"]) <= WORST_TOLERANCE), r
    assert r["holds"]


def _small_set():
    # two corners (mu at both ends; the heavier, faster plant), short runs: a fast check
    return parse({"plant.mu": [0.5, 0.9], "plant.mass": [1.2], "plant.v0": [2.0]})


def test_worst_case_holds_on_ladder_rung_l2():
    """L2 (free box, patch pads, tactile slip, 1 kHz control over 0.25 ms physics) at
    two corners: per member and worst case within the cross-validation's tolerances of
    the exact model, whose side is core.robust's reduction over the same members."""
    s = _small_set()
    corners = s.corners()
    assert len(corners) == 2
    r = verify("pi", [25.0], [208.0], s, 2.0, rung="L2")
    assert r["rung"] == "L2" and r["timestep"] == pytest.approx(2.5e-4, rel=1e-12)
    _assert_holds(r, robust.worst_case("pi", [25.0], [208.0], corners, 2.0))


def test_command_line_runs_the_rung_and_reports_what_verify_does(tmp_path, capsys):
    import json

    from slipmj.analysis.robust_mujoco import summary
    from slipmj.cli import main

    out = tmp_path / "l2.json"
    sets = ["--set", "uncertainty.plant.mass=[1.2]", "--set", "uncertainty.plant.v0=[2.0]"]
    argv = ["robust", "verify", "experiments/robust_mpi.yaml", *sets, "--gains", "25", "185"]
    assert main([*argv, "--rung", "L2", "--duration", "2", "--out", str(out)]) == 0
    (got,) = json.loads(out.read_text())
    assert got["controller"] == "mpi" and got["rung"] == "L2"
    assert [p["kp"] for p in got["pairs"]] == [25.0] and len(got["pairs"][0]["members"]) == 2
    want = summary(verify("mpi", [25.0], [185.0], _small_set(), 2.0, rung="L2"))
    # The same simulations (MuJoCo is deterministic for one batch): the same figures.
    assert got["pairs"] == json.loads(json.dumps(want["pairs"]))
    assert got["holds"] is want["holds"] is True
    assert json.loads(capsys.readouterr().out) == [got]


def test_verify_takes_a_rung_or_settings_not_both():
    from slipmj.errors import InputError
    from slipmj.gripper.settings import GripperSettings

    with pytest.raises(InputError, match="not both"):
        verify("pi", [25.0], [208.0], _small_set(), 0.1, rung="L2", settings=GripperSettings())
