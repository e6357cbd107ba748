"""A robust run end to end: slipmj run with uncertainty:, its tables against each
member's own run of the exact model, and slipmj feasible on it."""

from __future__ import annotations

import json

import numpy as np
import pytest
from helpers import EXPERIMENTS, small_grid

import slipmj
from slipmj.cli import main
from slipmj.core.plant import Plant
from slipmj.experiments.tables import read_table

#: A small set and grid: mu in {0.5, 0.9} x v0 in {1, 2} m/s, 10 x 8 gains, both laws.
SMALL = [
    *small_grid(10, 8, duration=None),
    "controller=[mpi, pi]",
    "uncertainty=null",
    "uncertainty.plant.mu=[0.5, 0.9]",
    "uncertainty.plant.v0=[1.0, 2.0]",
]
MEMBERS = [Plant(mu=mu, v0=v0) for mu in (0.5, 0.9) for v0 in (1.0, 2.0)]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("robust")
    assert (
        main(
            [
                "run",
                str(EXPERIMENTS / "robust_mpi.yaml"),
                "--out",
                str(out),
                "--quiet",
                *sum((["--set", s] for s in SMALL), []),
            ]
        )
        == 0
    )
    return out


@pytest.fixture(scope="module")
def per_member(run_dir):
    """Each member's own run over the grid, per controller: (mnf, tsd, stopped), each
    (members, pairs)."""
    rows = read_table(run_dir / "results.csv")
    out = {}
    for ctrl in ("mpi", "pi"):
        sel = [r for r in rows if r["controller"] == ctrl]
        kp = np.array([r["kp"] for r in sel])
        ki = np.array([r["ki"] for r in sel])
        runs = [slipmj.simulate("1d", ctrl, kp, ki, p) for p in MEMBERS]
        out[ctrl] = (
            sel,
            np.array([r.mnf for r in runs]),
            np.array([r.tsd for r in runs]),
            np.array([r.stopped for r in runs]),
        )
    return out


@pytest.mark.parametrize("ctrl", ["mpi", "pi"])
def test_results_csv_worst_columns_are_the_members_maxima(per_member, ctrl):
    sel, mnf, tsd, stopped = per_member[ctrl]
    np.testing.assert_allclose([r["mnf_worst"] for r in sel], mnf.max(axis=0), rtol=1e-15)
    np.testing.assert_allclose([r["tsd_worst"] for r in sel], tsd.max(axis=0), rtol=1e-15)
    assert [r["worst_member_mnf"] for r in sel] == mnf.argmax(axis=0).tolist()
    assert [r["worst_member_tsd"] for r in sel] == tsd.argmax(axis=0).tolist()
    assert [r["stops_all"] for r in sel] == stopped.all(axis=0).astype(int).tolist()
    # The nominal columns stay the nominal plant's.
    nominal = slipmj.simulate("1d", ctrl, [r["kp"] for r in sel], [r["ki"] for r in sel])
    np.testing.assert_array_equal([r["mnf"] for r in sel], nominal.mnf)


def test_members_csv_holds_each_members_run(run_dir, per_member):
    rows = read_table(run_dir / "members.csv")
    assert {r["member"] for r in rows} == set(range(len(MEMBERS)))
    for r in rows:
        sel, mnf, tsd, _ = per_member[r["controller"]]
        i = next(k for k, s in enumerate(sel) if (s["kp"], s["ki"]) == (r["kp"], r["ki"]))
        assert (r["plant.mu"], r["plant.v0"]) == (MEMBERS[r["member"]].mu, MEMBERS[r["member"]].v0)
        assert r["mnf"] == mnf[r["member"], i] and r["tsd"] == tsd[r["member"], i]


@pytest.mark.parametrize("max_force, max_slip, feasible", [(40.0, 0.1, False), (60.0, 0.3, True)])
def test_feasible_on_a_robust_run(run_dir, per_member, capsys, max_force, max_slip, feasible):
    args = [
        "feasible",
        str(run_dir),
        "--max-force",
        str(max_force),
        "--max-slip",
        str(max_slip),
        "--controller",
        "mpi",
    ]
    assert main([*args, "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    sel, mnf, tsd, _ = per_member["mpi"]
    every = np.all((mnf <= max_force) & (tsd <= max_slip), axis=0)  # brute force
    assert report["feasible"] is feasible is bool(every.any())
    assert report["robust_members"] == len(MEMBERS)
    for g in report["fronts"][0]["gains"]:
        i = next(k for k, s in enumerate(sel) if (s["kp"], s["ki"]) == (g["kp"], g["ki"]))
        assert every[i]
    assert main(args) == 0
    text = capsys.readouterr().out
    if feasible:
        assert "whose worst case over 4 plants lies inside" in text
    else:
        assert "slip suppression is impossible for this set (4 plants)" in text
        assert "closest point: K_P" in text


def test_a_bad_set_names_every_bad_entry(tmp_path, capsys):
    code = main(
        [
            "run",
            str(EXPERIMENTS / "robust_pi.yaml"),
            "--out",
            str(tmp_path / "r"),
            "--quiet",
            "--set",
            "uncertainty.plant.mu.max=0.3",
            "--set",
            "uncertainty.plant.mass.nm=3",
        ]
    )
    assert code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err  # one line, every bad entry in it
    entries = err.strip().split("; ")
    assert len(entries) == 2, entries
    assert all("robust_pi.yaml: uncertainty.plant." in e for e in entries)
    assert "mu.max: expected a number >= min = 0.5, got 0.3" in entries[0]
    assert "mass.nm: unknown key (expected one of: min, max, num)" in entries[1]


def test_the_run_draws_the_robust_figure(run_dir):
    from slipmj.experiments.store import RunFolder

    folder = RunFolder(run_dir)
    assert "figures/robust.png" in folder.manifest()
    assert (run_dir / "figures" / "robust.png").stat().st_size > 10_000
