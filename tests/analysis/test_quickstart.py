"""``slipmj quickstart``, the main job: Fig. 8 in both models, a snapshot, one report."""

from __future__ import annotations

import base64
import os
import re

import numpy as np
import pytest
import yaml
from helpers import EXPERIMENTS

from slipmj.analysis import quickstart
from slipmj.cli import main
from slipmj.core.controllers import MPI
from slipmj.core.results import RunResult
from slipmj.experiments import schema

GL = os.environ.get("MUJOCO_GL") not in (None, "disable")


def test_the_built_in_fig08_is_the_experiment_file():
    """The main job runs on built-in defaults; they must not drift from the paper's file."""
    built_in, _ = quickstart.experiments()
    on_disk = schema.load(EXPERIMENTS / "fig08_mpi_pareto.yaml")
    assert built_in.replace(source="") == on_disk.replace(source="")
    assert yaml.safe_load(built_in.to_yaml()) == yaml.safe_load(on_disk.to_yaml())


def test_the_sample_is_on_the_paper_grid():
    kp, ki = quickstart.sample(5, 98)
    assert kp == list(range(10, 101, 5)) and ki == [10, 108, 206, 304, 402, 500]
    kp, ki = quickstart.sample()  # the default: the whole grid
    assert kp == list(range(10, 101)) and ki == list(range(10, 501))
    with pytest.raises(quickstart.InputError, match="kp_step: expected an integer >= 1"):
        quickstart.sample(0, 1)


def test_balanced_pair_is_the_front_knee():
    # A front MNF = 10 / TSD from 10 to 1000 N and one dominated point; on log axes scaled
    # to [0, 1] the point nearest the ideal corner is the middle one in log: 100 N.
    mnf = np.array([10.0, 100.0, np.sqrt(1000.0), 1000.0, 200.0])
    tsd = 10.0 / mnf
    tsd[4] = 1.0  # dominated
    r = RunResult(
        controller=MPI,
        kp=np.arange(5.0),
        ki=np.ones(5),
        mnf=mnf,
        tsd=tsd,
        stop_time=np.zeros(5),
        finite_slip=np.ones(5, bool),
        diverged=np.zeros(5, bool),
        method="test",
        duration=1.0,
    )
    assert quickstart.balanced_pair(r) == 1


def test_main_job_writes_the_report_and_says_where(tmp_path, capsys):
    out = tmp_path / "qs"
    argv = ["quickstart", "--out", str(out), "--kp-step", "45", "--ki-step", "245", "--quiet"]
    assert main(argv + ([] if GL else ["--no-snapshot"])) == 0
    printed = capsys.readouterr().out
    assert f"report: {out / 'report.html'}" in printed.splitlines()[-1]
    assert "MuJoCo gripper, sample: 9 gain pairs" in printed  # K_P 10, 55, 100 x K_I 10, 255, 500
    page = (out / "report.html").read_text()
    images = re.findall(r'src="data:image/png;base64,([A-Za-z0-9+/=]+)"', page)
    assert base64.b64encode((out / "two_models.png").read_bytes()).decode() in images
    assert page.index("Paper Fig. 8 in the exact model and in MuJoCo") < page.index(
        'id="fig08_mpi_pareto"'
    ), "the two-model figure comes first"
    assert "Cross-validation (crossval.json)" in page, "sealed into the MuJoCo run"
    # The MuJoCo sample against the 1-D model on the same pairs: the README's agreement
    rows = {
        r["metric"]: r
        for r in yaml.safe_load((out / "fig08_mujoco" / "crossval.json").read_text())["rows"]
    }
    assert rows["MNF"]["pairs"] == 9 and rows["MNF"]["median_rel_pct"] < 1.0
    assert rows["TSD"]["worst_rel_pct"] < 3.0
    if GL:
        series = sorted((out / "fig08_mujoco" / "snapshots").glob("*_closeup_series.png"))
        assert len(series) >= 3
        assert any(base64.b64encode(p.read_bytes()).decode() in images for p in series)
