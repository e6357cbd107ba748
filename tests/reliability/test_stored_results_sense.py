"""Class 4 of issue 22: stored results are checked for sense, not only for their hash. A
chunk edited with its hash kept is computed again; tables edited with the manifest
rewritten to match, or a folder without a manifest, are refused."""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from slipmj.cli import main
from slipmj.core.plant import Plant
from slipmj.onedim import closed_form

#: PI and MPI on a 2 x 2 grid, 2 s: the closed form is the reference (exact solver).
SMALL = (
    "name: small\ncontroller: [pi, mpi]\nduration: 2\n"
    "sweep: {kp: [10, 20], ki: [10, 60]}\nbounds: {max_force: 40, max_slip: 0.5}\n"
)


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> Path:
    base = tmp_path_factory.mktemp("sense")
    (base / "exp.yaml").write_text(SMALL)
    assert (
        main(["run", str(base / "exp.yaml"), "--out", str(base / "run"), "--quiet", "--no-figures"])
        == 0
    )
    return base / "run"


@pytest.fixture
def folder(finished, tmp_path) -> Path:
    shutil.copytree(finished, tmp_path / "run")
    shutil.copy(finished.parent / "exp.yaml", tmp_path / "exp.yaml")
    return tmp_path / "run"


def pi_part(folder: Path) -> Path:
    for p in (folder / "parts").glob("*.npz"):
        with np.load(p) as d:
            if str(d["controller"]) == "pi":
                return p
    raise AssertionError("no PI chunk")


def edit_part(path: Path, **changes) -> None:
    """Rewrites a stored chunk with some arrays changed, its key kept and its content
    digest made again (as a tool that knew slipmj's format would): what is left to catch
    such a chunk are the checks for sense. (An edit that keeps the old digest is caught
    by it: tests/experiments/test_run_folder.py.)"""
    from slipmj.experiments.store import part_digest

    with np.load(path) as d:
        arrays = {k: d[k] for k in d.files if k != "part_sha256"}
    for k, f in changes.items():
        arrays[k] = f(arrays[k])
    np.savez(path, **arrays, part_sha256=np.array(part_digest(arrays)))


def rerun(folder: Path, capsys) -> tuple[int, str]:
    status = main(
        ["run", str(folder.parent / "exp.yaml"), "--out", str(folder), "--quiet", "--no-figures"]
    )
    return status, capsys.readouterr().err


def pi_mnf_from_results(folder: Path) -> dict:
    import csv

    with open(folder / "results.csv") as f:
        return {
            (float(r["kp"]), float(r["ki"])): float(r["mnf"])
            for r in csv.DictReader(f)
            if r["controller"] == "pi"
        }


EDITS = {
    "MNF below K_P v0": (dict(mnf=lambda a: np.ones_like(a)), "below the first command"),
    "negative TSD": (dict(tsd=lambda a: -a), "TSD"),
    "MNF truncated to integers": (
        dict(mnf=lambda a: a.astype(np.int64)),
        "expected floating-point",
    ),
    "all diverged": (dict(diverged=lambda a: np.ones_like(a)), "an exact solver never"),
    "stop time past the duration": (
        dict(stop_time=lambda a: np.full_like(a, 5.0)),
        "outside the run's [0, 2] s",
    ),
}


@pytest.mark.parametrize("case", EDITS, ids=list(EDITS))
def test_a_chunk_edited_with_its_hash_kept_is_computed_again(folder, capsys, case):
    changes, words = EDITS[case]
    part = pi_part(folder)
    edit_part(part, **changes)
    status, err = rerun(folder, capsys)
    assert status == 0 and f"{part}: " in err and words in err and "computing it again" in err
    # the answer is the exact one again (the closed form, independent of the store)
    got = pi_mnf_from_results(folder)
    for (kp, ki), mnf in got.items():
        exact = float(closed_form.solve("pi", kp, ki, Plant(), 2.0).mnf[0])
        assert mnf == pytest.approx(exact, rel=1e-9), (kp, ki)


def rewrite_manifest(folder: Path, *names: str) -> None:
    """What a careful forger does: the manifest made to match the edited files."""
    m = json.loads((folder / "manifest.json").read_text())
    for name in names:
        data = (folder / name).read_bytes()
        m["files"][name] = {"bytes": len(data), "sha256": hashlib.sha256(data).hexdigest()}
    (folder / "manifest.json").write_text(json.dumps(m))


def edit_table(path: Path, column: str, f, controller: str = "pi") -> None:
    import csv
    import io

    rows = list(csv.DictReader(io.StringIO(path.read_text())))
    for r in rows:
        if r["controller"] == controller:
            r[column] = f(r[column])
    out = io.StringIO()
    w = csv.DictWriter(out, fieldnames=list(rows[0]), lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    path.write_text(out.getvalue())


def feasible(folder: Path, capsys) -> tuple[int, str]:
    status = main(["feasible", str(folder)])
    return status, capsys.readouterr().err


def test_an_edited_pareto_csv_with_a_matching_manifest_is_refused(folder, capsys):
    # Halving TSD on the front keeps every sign right: only results.csv can tell.
    edit_table(folder / "pareto.csv", "tsd", lambda v: repr(float(v) / 2))
    rewrite_manifest(folder, "pareto.csv")
    status, err = feasible(folder, capsys)
    assert status == 2 and err.count("\n") == 1, err
    assert (
        f"{folder / 'pareto.csv'}: the front of case 0, controller pi is not the Pareto "
        "front of results.csv" in err
    )


def test_both_tables_edited_below_the_first_command_are_refused(folder, capsys):
    for name in ("results.csv", "pareto.csv"):
        edit_table(folder / name, "mnf", lambda v: "1.0")
    rewrite_manifest(folder, "results.csv", "pareto.csv")
    status, err = feasible(folder, capsys)
    assert (
        status == 2 and "MNF 1 N for K_P = 10 N s/m, below the first command K_P v0 = 10 N" in err
    ), err


@pytest.mark.parametrize(
    ("column", "value", "words"),
    [
        ("mnf", "-5.0", "MNF -5 N < 0"),
        ("tsd", "-0.1", "TSD -0.1 m < 0"),
        ("stop_time", "7.0", "stop time 7 s outside the run's [0, 2] s"),
    ],
)
def test_impossible_values_in_the_tables_are_refused(folder, capsys, column, value, words):
    for name in ("results.csv", "pareto.csv"):
        edit_table(folder / name, column, lambda v: value, controller="mpi")
    rewrite_manifest(folder, "results.csv", "pareto.csv")
    status, err = feasible(folder, capsys)
    assert status == 2 and words in err, err
    page = folder.parent / "page.html"
    assert main(["report", str(folder), "--out", str(page)]) == 2 and not page.exists()
    assert words in capsys.readouterr().err


def test_a_hand_made_folder_without_manifest_is_not_listed_as_feasible(folder, capsys):
    hand = folder.parent / "hand"
    hand.mkdir()
    for name in ("results.csv", "pareto.csv", "config.yaml"):
        shutil.copy(folder / name, hand / name)
    edit_table(hand / "pareto.csv", "mnf", lambda v: "-5.0")
    status = main(["feasible", str(hand), "--json"])
    out, err = capsys.readouterr()
    assert status == 2 and out == "" and err.count("\n") == 1, (out, err)
    assert f"{hand}: no manifest.json: not a finished slipmj run folder" in err


def test_runs_where_the_law_does_not_fix_the_first_command_still_read(tmp_path, capsys):
    # With lag the applied force starts at 0 (lag_start: zero): MNF may be below K_P v0
    # and must not be taken for damage; with noise the first command moves too.
    f = tmp_path / "lag.yaml"
    f.write_text(
        "name: lag\ncontroller: [pi, mpi]\nduration: 1\nplant: {tau: 0.05}\n"
        "sweep: {kp: [10, 80], ki: [10, 400]}\n"
        "bounds: {max_force: 40, max_slip: 0.5}\n"
    )
    assert main(["run", str(f), "--out", str(tmp_path / "run"), "--quiet", "--no-figures"]) == 0
    assert main(["run", str(f), "--out", str(tmp_path / "run"), "--quiet", "--no-figures"]) == 0
    err = capsys.readouterr().err
    assert "computing it again" not in err, err  # every chunk verified and was reused
    assert main(["feasible", str(tmp_path / "run")]) == 0
