"""Feasible gains (Sec. V, Fig. 15): the rectangle test against a brute-force reference."""

from __future__ import annotations

import json

import numpy as np
import pytest
from helpers import EXPERIMENTS

from slipmj.cli import main
from slipmj.core.feasible import analyse
from slipmj.experiments.tables import read_table


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("fig15")
    assert (
        main(
            [
                "run",
                str(EXPERIMENTS / "fig15_mpi_feasible.yaml"),
                "--out",
                str(out),
                "--quiet",
                "--set",
                "sweep.kp.num=10",
                "--set",
                "sweep.ki.num=8",
            ]
        )
        == 0
    )
    return out


def test_known_answer():
    kp, ki = [1.0, 2.0, 3.0, 4.0], [5.0, 6.0, 7.0, 8.0]
    mnf, tsd = [10.0, 20.0, 30.0, 40.0], [0.4, 0.2, 0.1, 0.05]
    f = analyse(kp, ki, mnf, tsd, max_force=30.0, max_slip=0.25)
    # margins max(mnf/30, tsd/0.25): 1.6, 0.8, 1.0, 1.33 -> inside: #2 (0.8) then #3 (1.0)
    assert f.feasible and [g["kp"] for g in f.gains] == [2.0, 3.0]
    assert f.gains[0]["margin"] == pytest.approx(0.8, rel=1e-12)
    f = analyse(kp, ki, mnf, tsd, max_force=15.0, max_slip=0.1)
    # margins: 2.667, 2.0, 2.0, 2.667 -> nearest is the lower-MNF of the tie (kp 2)
    assert not f.feasible and f.gains == []
    assert f.scale == pytest.approx(2.0, rel=1e-12) and f.nearest["kp"] == 2.0
    assert f.force_needed == 30.0 and f.slip_needed == 0.4


def test_run_dir_gains_equal_brute_force_over_the_csv(run_dir, capsys):
    F, L = 40.0, 0.05
    assert (
        main(["feasible", str(run_dir), "--max-force", str(F), "--max-slip", str(L), "--json"]) == 0
    )
    out = json.loads(capsys.readouterr().out)
    assert out["feasible"] is True and len(out["fronts"]) == 1
    got = {(g["kp"], g["ki"]) for g in out["fronts"][0]["gains"]}
    # Reference straight from the definition: non-dominated rows of results.csv inside F x L.
    rows = read_table(run_dir / "results.csv")
    pts = np.array([[r["mnf"], r["tsd"]] for r in rows])
    want = set()
    for r, p in zip(rows, pts):
        dominated = np.any(np.all(pts <= p, axis=1) & np.any(pts < p, axis=1))
        if not dominated and p[0] <= F and p[1] <= L:
            want.add((r["kp"], r["ki"]))
    assert got == want and want
    margins = [g["margin"] for g in out["fronts"][0]["gains"]]
    assert margins == sorted(margins), "best (smallest margin) first"
    assert all(g["mnf"] <= F and g["tsd"] <= L for g in out["fronts"][0]["gains"])


def test_bounds_default_to_the_config(run_dir, capsys):
    assert main(["feasible", str(run_dir), "--limit", "2"]) == 0
    text = capsys.readouterr().out
    assert "inside MNF <= 40 N and TSD <= 0.05 m, best first" in text
    assert "more rows (--limit 0 lists all)" in text


def test_impossible_bounds_are_said_plainly(run_dir, capsys):
    assert main(["feasible", str(run_dir), "--max-force", "15", "--max-slip", "0.01"]) == 0
    text = capsys.readouterr().out
    assert "slip suppression is impossible for MNF <= 15 N and TSD <= 0.01 m" in text
    assert "both bounds would have to grow" in text
    assert (
        main(["feasible", str(run_dir), "--max-force", "15", "--max-slip", "0.01", "--json"]) == 0
    )
    f = json.loads(capsys.readouterr().out)["fronts"][0]
    rows = read_table(run_dir / "pareto.csv")
    scale = min(max(r["mnf"] / 15, r["tsd"] / 0.01) for r in rows)
    assert f["feasible"] is False and f["scale"] == pytest.approx(scale, rel=1e-12) and scale > 1


def test_bad_input(tmp_path, run_dir, capsys):
    assert main(["feasible", str(tmp_path), "--max-force", "1", "--max-slip", "1"]) == 2
    assert "not a finished slipmj run folder" in capsys.readouterr().err
    assert main(["feasible", str(run_dir), "--max-force", "-1", "--max-slip", "1"]) == 2
    assert "--max-force" in capsys.readouterr().err
    assert main(["feasible", str(run_dir), "--controller", "pi"]) == 2
    assert "no Pareto front" in capsys.readouterr().err


def test_listing_merges_k_i_that_give_the_same_run():
    """MPI holding K_P v0 from t = 0: K_I 10..12 give one run, listed as one row."""
    from slipmj.core.feasible import analyse, describe

    f = analyse(
        [32, 32, 32, 40],
        [10, 11, 12, 10],
        [32.0, 32.0, 32.0, 40.0],
        [0.0397, 0.0397, 0.0397, 0.03],
        max_force=50,
        max_slip=0.05,
    )
    text = describe(f, "MPI")
    assert "10-12 (3)" in text and len(f.gains) == 4
    assert text.count("\n") == 4  # verdict, header, two rows, the margin legend


def test_margin_column_is_explained_and_is_what_it_says(run_dir, capsys):
    """--help and the table both define margin; each printed margin is that formula of the
    row's own MNF and TSD (issue 24: the column was unexplained)."""
    with pytest.raises(SystemExit):
        main(["feasible", "--help"])
    assert "max(MNF / max_force, TSD / max_slip)" in " ".join(capsys.readouterr().out.split())
    F, L = 40.0, 0.05
    assert (
        main(
            ["feasible", str(run_dir), "--max-force", str(F), "--max-slip", str(L), "--limit", "0"]
        )
        == 0
    )
    text = capsys.readouterr().out
    assert "margin = max(MNF / max_force, TSD / max_slip)" in text
    rows = [
        line.split()
        for line in text.splitlines()
        if line.strip() and line.split()[0].replace(".", "").isdigit()
    ]
    assert rows
    for r in rows:  # K_P, K_I (or a range and its count), MNF, TSD, margin
        mnf, tsd, margin = float(r[-3]), float(r[-2]), float(r[-1])
        assert margin == pytest.approx(max(mnf / F, tsd / L), abs=6e-4)
        assert margin <= 1.0
