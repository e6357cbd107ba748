"""``slipmj bench --only grid`` through the command line's entry point, on a tiny grid
(every 5,000th pair of the paper's grid: 9 pairs, PI and MPI, 10 s runs): the command
runs (it once crashed on the scene it loads), prints one JSON object, and its figures
agree with one another and with counts made here (the steps of the runs stepped to
their end, the full-length steps of the grid). Not its speed: the times are only checked
to be positive and to give the rates printed beside them."""

import contextlib
import json

import pytest

from slipmj.cli import main
from slipmj.core.grids import paper_grid
from slipmj.gripper import bench as grid_bench
from slipmj.gripper.loop import SETTLE_TIME

STRIDE = 5000  # every 5,000th pair of the paper's 44,681
DT = 1e-3  # (s), the bar scene's step
DURATION = 10.0  # (s), the paper's runs


def test_the_printed_figures_agree_with_one_another_and_with_counts_made_here(tmp_path):
    path = tmp_path / "out.json"  # what the command prints
    with pytest.MonkeyPatch.context() as mp, open(path, "w") as out:
        mp.setattr(grid_bench, "GRID_QUICK_STRIDE", STRIDE)
        with contextlib.redirect_stdout(out):
            assert main(["bench", "--only", "grid", "--quick", "--json"]) == 0
    f = json.loads(path.read_text())
    n = paper_grid()[0][::STRIDE].size
    settle = round(SETTLE_TIME / DT)
    assert (f["grid_pairs"], f["grid_stride"], f["timestep"]) == (n, STRIDE, DT)
    assert f["grid_rollout_steps_per_s"] > 0
    for kind in ("pi", "mpi"):
        g = {k[len(f"grid_{kind}_") :]: v for k, v in f.items() if k.startswith(f"grid_{kind}_")}
        # every run steps its settling, then up to its end: the mean simulated time
        assert g["steps_stepped"] == pytest.approx(
            n * settle + n * g["mean_simulated_s"] / DT, abs=0.5
        )
        assert g["steps_full_length"] == n * (settle + round(DURATION / DT))
        assert g["steps_needed"] <= g["steps_stepped"] <= g["steps_full_length"]
        assert g["stepped_over_needed"] == pytest.approx(g["steps_stepped"] / g["steps_needed"])
        assert g["full_length_over_stepped"] == pytest.approx(
            g["steps_full_length"] / g["steps_stepped"]
        )
        assert 0 <= g["runs_stopped"] <= n and 0 <= g["runs_continued"] <= n
        assert 0 <= g["runs_to_the_end"] <= n
        assert 0 < g["mean_simulated_s"] <= DURATION
        assert g["seconds"] > 0 and g["cpu_seconds"] > 0
        assert 0 <= g["python_share"] < 1
        assert g["us_per_sim_step"] == pytest.approx(1e6 * g["seconds"] / g["steps_stepped"])
        assert g["over_rollout"] == pytest.approx(
            g["seconds"] * f["grid_rollout_steps_per_s"] / g["steps_stepped"]
        )
    assert f["grid_seconds"] == pytest.approx(f["grid_pi_seconds"] + f["grid_mpi_seconds"])
    assert f["grid_projected_grid_s"] == pytest.approx(f["grid_seconds"] * STRIDE)
