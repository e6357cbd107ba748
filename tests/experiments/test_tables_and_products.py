"""The tables module writes and reads results.csv / pareto.csv (one place for both), and
a run's products (figures) come after its numbers: a figure that fails to draw leaves a
finished, readable run.

The reference for the tables is the closed form itself: every number read back equals
the solver's float bit for bit (written with repr), NaN stop times included.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from slipmj.core.controllers import MPI, PI
from slipmj.core.groups import Case, Group
from slipmj.core.plant import Plant
from slipmj.experiments import products, schema
from slipmj.experiments.runner import run_experiment
from slipmj.experiments.store import RESULTS, RunFolder
from slipmj.experiments.tables import (
    PARETO_COLUMNS,
    RESULTS_COLUMNS,
    pareto_table,
    parse_table,
    results_table,
)
from slipmj.onedim import closed_form

FIG08 = Path(__file__).resolve().parents[2] / "experiments" / "fig08_mpi_pareto.yaml"
KP = np.array([10.0, 20.0, 55.0, 100.0, 10.0])
KI = np.array([30.0, 30.0, 140.0, 500.0, 1e-3])  # the last one never stops in 2 s


def _groups() -> list[Group]:
    plants = [Case(0, "m = 1 kg", 1.0, Plant()), Case(1, "m = 1.2 kg", 1.2, Plant(mass=1.2))]
    return [
        Group.of(case, c, closed_form.solve(c, KP, KI, case.plant, 2.0))
        for case in plants
        for c in (MPI, PI)
    ]


def test_results_table_reads_back_bit_for_bit():
    groups = _groups()
    rows = parse_table(Path("results.csv"), results_table(groups, "plant.mass"))
    assert list(rows[0])[: len(RESULTS_COLUMNS)] == list(RESULTS_COLUMNS)
    assert len(rows) == sum(g.result.n for g in groups)
    for g, block in zip(groups, np.split(np.arange(len(rows)), len(groups))):
        got = [rows[i] for i in block]
        assert {
            (r["case"], r["label"], r["controller"], r["vary_key"], r["vary_value"]) for r in got
        } == {(g.case.index, g.label, g.controller.name, "plant.mass", g.case.value)}
        for key in ("kp", "ki", "mnf", "tsd", "stop_time"):
            np.testing.assert_array_equal([r[key] for r in got], getattr(g.result, key))
        assert [r["stopped"] for r in got] == g.result.stopped.astype(int).tolist()
        assert np.flatnonzero([r["pareto"] for r in got]).tolist() == sorted(g.front)
    assert np.isnan(rows[4]["stop_time"]) and rows[4]["stopped"] == 0


def test_pareto_table_is_each_front_by_rank():
    groups = _groups()
    rows = parse_table(Path("pareto.csv"), pareto_table(groups))
    assert list(rows[0]) == list(PARETO_COLUMNS)
    for g in groups:
        mine = [
            r for r in rows if (r["case"], r["controller"]) == (g.case.index, g.controller.name)
        ]
        assert [r["rank"] for r in mine] == list(range(len(g.front)))
        np.testing.assert_array_equal([r["mnf"] for r in mine], g.result.mnf[g.front])
        assert all(r["vary_key"] == "" for r in mine)


def test_a_figure_that_fails_leaves_a_finished_run(tmp_path, monkeypatch):
    exp = schema.load(FIG08, ["sweep.kp=[10, 20]", "sweep.ki=[30]", "duration=2"])

    def broken(*args, **kwargs):
        raise RuntimeError("the figure broke")

    monkeypatch.setattr(products, "figures", broken)
    with pytest.raises(RuntimeError, match="the figure broke"):
        run_experiment(exp, tmp_path)
    folder = RunFolder(tmp_path)
    rows = folder.read_table(RESULTS)  # checked against the manifest: one finished run
    exact = closed_form.solve(MPI, [10.0, 20.0], [30.0, 30.0], Plant(), 2.0)
    np.testing.assert_array_equal([r["tsd"] for r in rows if r["controller"] == "mpi"], exact.tsd)
    assert folder.run_info()["figures"] == [] and folder.figures() == []
    monkeypatch.undo()
    outcome = run_experiment(exp, tmp_path)  # drawn now, and sealed into the manifest
    assert outcome.reused == 2 and outcome.computed == 0
    assert [p.name for p in RunFolder(tmp_path).figures()] == ["pareto.png"]
    assert RunFolder(tmp_path).run_info()["figures"] == ["figures/pareto.png"]


def test_csv_lines_are_what_the_csv_module_writes():
    """The bulk writer joins cells in C; the csv module (minimal quoting) is the reference,
    text cells that need quoting included."""
    import csv
    import io

    from slipmj.experiments.tables import column_texts, csv_lines

    values = np.array([0.1, np.nan, -np.inf, 1e-300, 3.0, 2.5e17])
    flags = np.array([True, False, True, False, True, False])
    big = np.array([0, 7, 4095, 4096, -3, 2**40])
    names = np.array(["stribeck", "a,b", 'say "hi"', "two\nlines", "", "plain"], dtype=object)
    cells = [3, 'label, with "quotes"', "", "mpi"]
    cols = [column_texts(a) for a in (values, flags, big, names)]
    out = io.StringIO()
    csv.writer(out, lineterminator="\n").writerows(
        [[*cells, v, int(f), int(b), n] for v, f, b, n in zip(values, flags, big, names)]
    )
    assert csv_lines(cells, cols) == out.getvalue()
    assert csv_lines([], cols[:1]) == "".join(f"{v!r}\n" for v in values.tolist())
