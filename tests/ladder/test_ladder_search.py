"""The ladder's claims and figure from a search's fronts (``sweep.method: search`` with
``vary.rung``), against independent paths.

A tiny search on L0 and L3-block (0.15 s runs: the block drops out of the grasp in some,
so drops are an outcome here) writes claims.csv, claims.md and the ladder figure, and
``slipmj ladder report`` gives the same tables from its results.csv. The independent
path: a grid run (``ladder.yaml``'s runner, its own chunks) over the K_P x K_I grid that
contains every pair the search ran; on those pairs its results equal the search's bit for
bit, the claims computed from its rows equal the search run's, and the front measures
equal a brute-force computation over the held points (epsilon as max over the reference's
points of min over the found ones, no front needed). A second search, in batches of 6,
asks other gains on each rung after TPE's shared random start: its changes are then on
the pairs both searches ran, checked by hand.
"""

import csv
import functools
import math

import numpy as np
import pytest

from slipmj.analysis import ladder_report as report
from slipmj.cli import main
from slipmj.experiments import search_run
from slipmj.experiments.tables import read_table
from slipmj.ladder import claims
from slipmj.ladder.run_tables import CLAIMS_CSV, CLAIMS_MD
from slipmj.search import SearchSettings
from tests.helpers import REPO

FILES = REPO / "experiments" / "ladder"
SHORT = ["duration=0.15", "vary.rung=[L0, L3-block]"]
MAX_SLIP = 0.05  # (m), the files' bounds
BOTH = "held gains both searches ran"


def _sets(overrides) -> list[str]:
    return sum((["--set", s] for s in overrides), [])


def _run(file: str, out, *overrides: str, figures: bool = False) -> None:
    args = ["run", str(FILES / file), "--out", str(out), "--quiet", *_sets([*SHORT, *overrides])]
    assert main(args if figures else [*args, "--no-figures"]) == 0


def _claims_csv(out) -> dict:
    with open(out / CLAIMS_CSV, newline="") as f:
        return {(r["rung"], r["claim"]): r for r in csv.DictReader(f)}


def _groups(rows) -> dict:
    """(rung, controller) -> (kp, ki, mnf, tsd, dropped) arrays of results.csv's rows."""
    out: dict = {}
    for r in rows:
        out.setdefault((r["label"], r["controller"]), []).append(
            (r["kp"], r["ki"], r["mnf"], r["tsd"], r["dropped"])
        )
    return {k: np.array(v, float) for k, v in out.items()}


def _held(a: np.ndarray) -> np.ndarray:
    """(MNF, TSD) of the held pairs (dropped 0, finite)."""
    ok = (a[:, 4] == 0) & np.isfinite(a[:, 2]) & np.isfinite(a[:, 3])
    return a[ok][:, 2:4]


def _epsilon(found: np.ndarray, reference: np.ndarray) -> float:
    """Brute force: max over reference p of min over found q of max(q_m/p_m, q_s/p_s)
    (a dominated reference point is covered as soon as its dominator is)."""
    return max(float(np.min(np.maximum(found[:, 0] / m, found[:, 1] / s))) for m, s in reference)


def _least(a: np.ndarray) -> float:
    held = _held(a)
    inside = held[held[:, 1] <= MAX_SLIP]
    return float(inside[:, 0].min()) if inside.size else math.nan


@pytest.fixture(scope="module")
def searched(tmp_path_factory):
    """A search of 3 pairs per rung and controller (one batch: TPE's random start asks
    the same 3 pairs on both rungs and for both controllers) and the grid containing
    them."""
    base = tmp_path_factory.mktemp("ladder_search")
    out, grid = base / "search", base / "grid"
    _run("ladder_search.yaml", out, "sweep.budget=3", "figures=[ladder]", figures=True)
    rows = read_table(out / "results.csv")
    kp = sorted({r["kp"] for r in rows})
    ki = sorted({r["ki"] for r in rows})
    _run(
        "ladder.yaml",
        grid,
        f"sweep.kp=[{', '.join(map(repr, kp))}]",
        f"sweep.ki=[{', '.join(map(repr, ki))}]",
    )
    return out, rows, read_table(grid / "results.csv")


def test_a_search_run_writes_the_claims_and_the_report_reads_them_again(searched, capsys):
    out, rows, _ = searched
    assert (out / "figures" / "ladder.png").read_bytes()[:4] == b"\x89PNG"
    md = (out / CLAIMS_MD).read_text()
    assert "each rung's own search (3 simulations per controller, seed 0" in md
    assert report.report_of_folder(out)[1] == md
    capsys.readouterr()
    assert main(["ladder", "report", str(out)]) == 0
    assert capsys.readouterr().out == md
    assert main(["ladder", "report", str(out), "--csv"]) == 0
    assert capsys.readouterr().out == (out / CLAIMS_CSV).read_text()
    table = _claims_csv(out)
    assert {rung for rung, _ in table} == {"L0", "L3-block"}
    for rung in ("L0", "L3-block"):  # the rules of a search: named gains, clustering
        for fig in ("fig3", "fig4", "fig7"):
            row = next(r for (g, c), r in table.items() if g == rung and c.startswith(fig))
            assert row["verdict"] == claims.NOT_TESTABLE
            assert row["rung_value"].startswith("gains missing: ")
        gap = table[(rung, "fig8: median front gap ln D, MPI < PI (PI / MPI)")]
        assert (gap["verdict"], gap["rung_value"]) == (claims.NOT_TESTABLE, claims.SAMPLER_GAPS)
    # the block drops out of the grasp in some of these runs: an outcome the claims count
    assert any(r["dropped"] for r in rows if r["label"] == "L3-block")


def test_a_grid_run_containing_the_same_pairs_gives_the_same_results_and_claims(searched):
    out, rows, grid_rows = searched
    mine = {(r["label"], r["controller"], r["kp"], r["ki"]) for r in rows}
    same = [r for r in grid_rows if (r["label"], r["controller"], r["kp"], r["ki"]) in mine]
    assert len(same) == len(rows) == 12
    by = {(r["label"], r["controller"], r["kp"], r["ki"]): r for r in same}
    for r in rows:  # the grid's chunks and the search's batch: the same bits
        g = by[(r["label"], r["controller"], r["kp"], r["ki"])]
        for k in ("mnf", "tsd", "stopped", "dropped", "stop_time", "tsd_euler"):
            assert g[k] == r[k] or (math.isnan(g[k]) and math.isnan(r[k])), (k, r, g)
    # the claims from the grid's rows of those pairs, as a search's: the search run's
    steps = {"L0": 1e-3, "L3-block": 2.5e-4}
    runs = claims.runs_of_rows(same, {"L0": "L0", "L3-block": "L3-block"}, steps, 1.0, 0.15)
    grid = claims.ladder_rows(runs, "L0", claims.Bounds(40.0, MAX_SLIP), searched=True)
    got = [c.row for c in report.claims_of_folder(out)]
    assert [(r.rung, r.claim, r.reference, r.value, r.verdict) for r in grid] == [
        (r.rung, r.claim, r.reference, r.value, r.verdict) for r in got
    ]


def test_the_front_measures_equal_a_brute_force_computation(searched):
    out, _, grid_rows = searched
    table = _claims_csv(out)
    mine = _groups(read_table(out / "results.csv"))
    grid = _groups(grid_rows)
    search_pairs = {k: {(a, b) for a, b in v[:, :2]} for k, v in mine.items()}
    # the grid's rows of the search's pairs (the independent path's numbers)
    g = {k: np.array([x for x in v if (x[0], x[1]) in search_pairs[k]]) for k, v in grid.items()}
    for rung in ("L0", "L3-block"):
        pi, mpi = g[(rung, "pi")], g[(rung, "mpi")]
        dom = table[(rung, "fig8: MPI front dominates PI's (epsilon of MPI vs PI front)")]
        assert float(dom["rung_value"]) == pytest.approx(_epsilon(_held(mpi), _held(pi)), rel=1e-5)
        for name, ctrl in (("PI", "pi"), ("MPI", "mpi")):
            a, ref = g[(rung, ctrl)], g[("L0", ctrl)]
            eps = table[(rung, f"{name}: epsilon of the front against L0's / of L0's against it")]
            ahead, behind = (float(x) for x in eps["rung_value"].split(" / "))
            assert ahead == pytest.approx(_epsilon(_held(a), _held(ref)), rel=1e-5), rung
            assert behind == pytest.approx(_epsilon(_held(ref), _held(a)), rel=1e-5), rung
            least = table[(rung, f"{name}: least MNF with TSD <= 5 cm")]["rung_value"]
            by_hand = _least(a)
            if math.isnan(by_hand):
                assert least.startswith("nan")
            else:
                assert float(least.split(" ")[0]) == pytest.approx(by_hand, rel=5e-4)
            held = table[(rung, f"{name}: share of gains that hold the object")]["rung_value"]
            drops = int(np.sum(a[:, 4] != 0))
            assert held.endswith(f"({drops} of 3 dropped)"), held
            assert float(held.split(" ")[0]) == pytest.approx(1 - drops / 3, abs=5e-4)


def test_searches_that_ask_other_gains_on_each_rung_compare_on_the_pairs_both_ran(tmp_path):
    """In batches of 6, 14 simulations: TPE's random start asks the same pairs on both
    rungs, its later pairs depend on what each rung's runs gave. The changes are then
    on the pairs both ran (counted and computed here by hand), the fronts compared both
    ways; the report reads the same tables again."""
    out = tmp_path / "search"
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(search_run, "SearchSettings", functools.partial(SearchSettings, batch_size=6))
        _run("ladder_search.yaml", out, "sweep.budget=14")
    rows = read_table(out / "results.csv")
    a = _groups(rows)
    assert report.report_of_folder(out)[1] == (out / CLAIMS_MD).read_text()
    table = _claims_csv(out)
    for ctrl, name in (("pi", "PI"), ("mpi", "MPI")):
        ref, rung = a[("L0", ctrl)], a[("L3-block", ctrl)]
        at = {(k, i): n for n, (k, i) in enumerate(ref[:, :2])}
        pairs = [(n, at[(k, i)]) for n, (k, i) in enumerate(rung[:, :2]) if (k, i) in at]
        assert 0 < len(pairs) < 14  # some pairs shared, not all: other gains asked
        held = [(n, m) for n, m in pairs if rung[n, 4] == 0 and ref[m, 4] == 0]
        change = [rung[n, 3] / ref[m, 3] - 1 for n, m in held]
        row = table[("L3-block", f"{name}: TSD change vs L0 ({BOTH}), median")]
        assert row["rung_value"].endswith(f"({len(held)} pairs)"), row
        assert float(row["rung_value"].split(" ")[0]) == pytest.approx(
            100 * float(np.median(change)), rel=1e-2, abs=1e-3
        )
        eps = table[("L3-block", f"{name}: epsilon of the front against L0's / of L0's against it")]
        ahead, behind = (float(x) for x in eps["rung_value"].split(" / "))
        assert ahead == pytest.approx(_epsilon(_held(rung), _held(ref)), rel=1e-5)
        assert behind == pytest.approx(_epsilon(_held(ref), _held(rung)), rel=1e-5)
