"""The report as a reader uses it: captions, one run per row, snapshots in time order."""

from __future__ import annotations

import csv
import re
import shutil
from pathlib import Path

import numpy as np
from helpers import EXPERIMENTS

from slipmj.analysis import report
from slipmj.cli import main
from slipmj.core.pareto import quantize
from slipmj.experiments.store import RunFolder
from slipmj.gripper import media


def _run(out: Path, stem: str, *sets: str) -> Path:
    args = ["run", str(EXPERIMENTS / f"{stem}.yaml"), "--out", str(out), "--quiet"]
    for s in sets:
        args += ["--set", s]
    assert main(args) == 0
    return out


def _with_snapshots(src: Path, dst: Path) -> list[str]:
    """A copy of run ``src`` holding snapshots of one gain pair, written in the order a
    directory listing gives (alphabetical: end, peak_force, start, stop), with the time
    of each in its PNG's text as slipmj.gripper.render writes it."""
    shutil.copytree(src, dst)
    (dst / "snapshots").mkdir()
    times = {"start": 0.0, "peak_force": 0.2, "stop": 0.9, "end": 3.0}
    names = []
    for moment in sorted(times):
        name = f"snapshots/mpi_kp10_ki30_{moment}_closeup.png"
        frame = np.full((8, 8, 3), 40 * len(names), dtype=np.uint8)
        media.write_png(frame, dst / name, {"Title": f"{moment} t", "Time": str(times[moment])})
        names.append(name)
    listed = list(RunFolder(src).manifest() or {})
    RunFolder(dst).write_manifest(listed + names)
    return names


def test_the_report_reads_in_order(tmp_path, capsys):
    one = _run(tmp_path / "a", "fig08_mpi_pareto", "sweep.kp.num=6", "sweep.ki.num=8")
    _with_snapshots(one, tmp_path / "b")
    page_path = tmp_path / "r.html"
    capsys.readouterr()
    # one folder twice (spelt two ways) is one run in one section
    assert main(["report", str(one), str(one) + "/", "--out", str(page_path)]) == 0
    assert "report of 1 run(s) in 1 section(s)" in capsys.readouterr().out
    assert main(["report", str(one), str(tmp_path / "b"), "--out", str(page_path)]) == 0
    assert "report of 2 run(s) in 1 section(s)" in capsys.readouterr().out
    page = page_path.read_text()
    # figcaptions are the figure's title and caption, not its file name
    caps = re.findall(r"<figcaption>(.*?)</figcaption>", page, flags=re.S)
    assert len(caps) == 2, "pareto.png of each run, one per row"
    for cap in caps:
        assert cap != "pareto.png" and "MPI beside PI" in cap and "Gain grid" in cap, cap
        assert "$" not in cap, "mathtext is turned into plain text"
    assert 'class="row"' not in page and 'class="col"' not in page, "full width, no columns"
    # two 1-D runs of one experiment: told apart by their folder
    assert "<h3>1-D model (a)</h3>" in page and "<h3>1-D model (b)</h3>" in page
    # snapshots in time order whatever the file names' order, as thumbnails
    shots = re.findall(r"mpi_kp10_ki30_(\w+?)_closeup\.png</code>", page)
    assert shots == ["start", "peak_force", "stop", "end"], shots
    assert page.count('class="snap"') == 4
    # every section ends with a way back to the top, which exists
    assert page.count('href="#top"') == 1 and 'id="top"' in page
    # the points column: gain pairs and distinct points, as the figure counts them
    rows = list(csv.DictReader((one / "pareto.csv").open()))
    for ctrl in ("mpi", "pi"):
        mine = [r for r in rows if r["controller"] == ctrl]
        pts = np.array([[float(r["mnf"]), float(r["tsd"])] for r in mine])
        distinct = len({tuple(p) for p in quantize(pts).tolist()})
        cell = f"<td>{ctrl.upper()}</td><td>nominal</td><td>{len(mine)}</td><td>{distinct}</td>"
        assert cell in page, (cell, page[page.index("<h4>Pareto") :][:600])


def test_a_figure_without_text_is_captioned_by_its_name(tmp_path):
    path = media.write_png(np.zeros((4, 4, 3), dtype=np.uint8), tmp_path / "x.png")
    assert report.figure_caption(path) == "x.png"
    path = media.write_png(
        np.zeros((4, 4, 3), dtype=np.uint8), tmp_path / "y.png", {"Title": "T", "Description": "D"}
    )
    assert report.figure_caption(path) == "T. D"
