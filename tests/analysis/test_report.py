"""``slipmj report``: one self-contained page with figures, tables and configs."""

from __future__ import annotations

import base64
import json
import re
import shutil

from helpers import EXPERIMENTS

from slipmj.cli import main
from slipmj.experiments.store import RunFolder

PNG = b"\x89PNG\r\n\x1a\n"


def test_report_embeds_everything(tmp_path, capsys):
    one_d = tmp_path / "fig15_1d"
    assert (
        main(
            [
                "run",
                str(EXPERIMENTS / "fig15_mpi_feasible.yaml"),
                "--out",
                str(one_d),
                "--quiet",
                "--set",
                "sweep.kp.num=10",
                "--set",
                "sweep.ki.num=3",
            ]
        )
        == 0
    )
    # A stand-in for a MuJoCo run of the same experiment (same name, other backend).
    mj = tmp_path / "fig15_mujoco"
    shutil.copytree(one_d, mj)
    cfg = (mj / "config.yaml").read_text().replace("backend: 1d", "backend: mujoco")
    (mj / "config.yaml").write_text(cfg)
    (mj / "snapshots").mkdir()
    snap = (one_d / "figures" / "feasible.png").read_bytes()
    (mj / "snapshots" / "frame_000.png").write_bytes(snap)
    (mj / "crossval.json").write_text(
        json.dumps([{"kp": 20, "ki": 30, "mnf_1d": 20.0, "mnf_mujoco": 20.6, "rel_err": 0.03}])
    )
    # Files changed or added by hand are one run again only once the manifest says so
    # (without this, report refuses the changed config.yaml: test_store.py checks that).
    RunFolder(mj).write_manifest(
        [
            "config.yaml",
            "results.csv",
            "pareto.csv",
            "run.json",
            "figures/feasible.png",
            "snapshots/frame_000.png",
            "crossval.json",
        ]
    )
    other = tmp_path / "fig03"
    assert (
        main(
            [
                "run",
                str(EXPERIMENTS / "fig03_pi_kp.yaml"),
                "--out",
                str(other),
                "--quiet",
                "--set",
                "duration=1.5",
                # one gain pair, small frames: the page must embed every snapshot of a
                # run, however many (tests/gripper/test_render.py checks the pictures)
                "--set",
                "sweep.kp=[10]",
                "--set",
                "snapshots.width=160",
                "--set",
                "snapshots.height=120",
            ]
        )
        == 0
    )
    # fig03 asks for MuJoCo snapshots (closeup camera, each also beside the time series):
    # start, peak force, stop and end of K_P = 10, which stops within 1.5 s: 4 pictures,
    # twice (none without GL).
    snapshots = sorted((other / "snapshots").glob("*.png"))
    assert len(snapshots) in (0, 8)
    page_path = tmp_path / "report.html"
    capsys.readouterr()
    assert main(["report", str(mj), str(one_d), str(other), "--out", str(page_path)]) == 0
    assert "report of 3 run(s)" in capsys.readouterr().out
    page = page_path.read_text()

    images = re.findall(r'src="data:image/png;base64,([A-Za-z0-9+/=]+)"', page)
    # fig15: feasible.png twice (both backends) + 1 snapshot; fig03: time_response.png
    # and its snapshots
    assert len(images) == 4 + len(snapshots)
    assert all(base64.b64decode(i).startswith(PNG) for i in images)
    assert base64.b64encode(snap).decode() in images
    assert 'src="http' not in page and "<link" not in page, "self-contained"
    # side by side, 1-D before MuJoCo whatever the order given
    assert page.index('id="fig03_pi_kp"') < page.index('id="fig15_mpi_feasible"'), "by name"
    sec = page[page.index('id="fig15_mpi_feasible"') :]
    assert sec.index("<h3>1-D model</h3>") < sec.index("<h3>MuJoCo</h3>")
    assert "Cross-validation (crossval.json)" in page and "mnf_mujoco" in page
    assert "frame_000.png" in page
    assert "max_force: 40.0" in page, "the config is shown"
    assert "Feasible gains" in page and "best first" in page


def test_report_errors(tmp_path, capsys):
    # An empty folder has no manifest: refused as not a finished run (issue 22), in one line.
    assert main(["report", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "no manifest.json" in err and str(tmp_path) in err and err.count("\n") == 1


def test_a_heading_names_a_long_list_by_its_count_and_ends():
    """Two runs of one experiment differ in their grids: the second section's heading
    names the list of K_P by its count and ends (it once spelt out all 91 values), and
    leaves the free-text description to the line under it."""
    from slipmj.analysis import report

    base = report._settings({
        "name": "x", "description": "one", "controller": ["mpi", "pi"],
        "sweep": {"kp": {"start": 10.0, "stop": 100.0, "num": 91}}, "backend": "1d",
    })  # fmt: skip
    other = report._settings({
        "name": "x", "description": "another", "controller": ["mpi"],
        "sweep": {"kp": {"values": [float(v) for v in range(10, 101)]}}, "backend": "mujoco",
    })  # fmt: skip
    assert report._differences(base, other) == [
        "controller: [mpi]",
        "sweep.kp.values: 91 values, 10 .. 100",
        "sweep.kp.start: not set",
        "sweep.kp.stop: not set",
        "sweep.kp.num: not set",
    ]
    assert report._differences(base, base) == []
