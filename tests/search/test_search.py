"""The search against the exact front of the paper grid (1-D closed form), its
reproducibility and its resumption after an interruption.

The 1-D closed form costs nothing, so every number here is the sampler's own; TPE's
overhead (a few seconds per 200 evaluations) keeps the default budget at 200 and the
issue's 900 behind ``-m slow``.
"""

import json
import subprocess
import sys

import numpy as np
import pytest

from slipmj.core import front_quality as fq
from slipmj.core.grids import paper_grid
from slipmj.core.plant import Plant
from slipmj.errors import InputError
from slipmj.search import Bounds, SearchSettings, fill, samplers, search, state_file
from slipmj.search.evaluate import simulator

#: The paper grid's gain ranges as the search's box (N s/m, N/m).
PAPER_BOUNDS = Bounds(10.0, 100.0, 10.0, 500.0)


@pytest.fixture(scope="module")
def grids():
    """The exact (MNF, TSD) of every paper-grid pair, per controller: the reference."""
    kp, ki = paper_grid()
    out = {}
    for ctrl in ("pi", "mpi"):
        r = simulator("1d", ctrl, Plant(), 10.0)(kp, ki)
        out[ctrl] = np.column_stack([r["mnf"], r["tsd"]])
    return out


@pytest.fixture(scope="module")
def pi_200():
    """TPE, seed 0, 200 evaluations on PI (shared: TPE takes a few seconds)."""
    return search(simulator("1d", "pi", Plant(), 10.0), SearchSettings(PAPER_BOUNDS, 200, seed=0))


def _same(a, b):
    assert np.array_equal(a.kp, b.kp) and np.array_equal(a.ki, b.ki)
    assert a.arrays.keys() == b.arrays.keys()
    for k in a.arrays:
        assert np.array_equal(a.arrays[k], b.arrays[k], equal_nan=True), k


def test_search_beats_the_random_sample_of_its_budget(grids, pi_200):
    # Measured at seed 0, budget 200: TPE epsilon 1.0915, hypervolume 0.9922; the
    # uniform sample of 200 pairs 1.1090, 0.9810. Bounds leave ~0.5 % of slack.
    q = fq.quality(pi_200.objectives, grids["pi"])
    rnd = search(
        simulator("1d", "pi", Plant(), 10.0),
        SearchSettings(PAPER_BOUNDS, 200, seed=0, sampler="random"),
    )
    q_rnd = fq.quality(rnd.objectives, grids["pi"])
    assert pi_200.n == 200 and q["epsilon"] <= 1.095, q
    assert q["hypervolume_ratio"] >= 0.99, q
    assert q["epsilon"] < q_rnd["epsilon"] and q["hypervolume_ratio"] > q_rnd["hypervolume_ratio"]
    # Every pair lies in the box (continuous gains, not on the grid's step).
    assert np.all((pi_200.kp >= 10) & (pi_200.kp <= 100) & (pi_200.ki >= 10) & (pi_200.ki <= 500))
    assert np.any(pi_200.kp != np.round(pi_200.kp))


def test_rerun_is_identical_bit_for_bit_in_a_fresh_process(pi_200, tmp_path):
    code = (
        "import json, sys; from slipmj.search import *; from slipmj.core.plant import Plant;"
        "from slipmj.search.evaluate import simulator;"
        "r = search(simulator('1d', 'pi', Plant(), 10.0),"
        " SearchSettings(Bounds(10.0, 100.0, 10.0, 500.0), 200, seed=0));"
        "json.dump([r.kp.tolist(), r.ki.tolist(), r.arrays['tsd'].tolist()], sys.stdout)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    kp, ki, tsd = json.loads(out)
    assert kp == pi_200.kp.tolist() and ki == pi_200.ki.tolist()
    assert tsd == pi_200.arrays["tsd"].tolist()


class _Interrupt(Exception):
    pass


def _interrupted_after(batches: int):
    """An evaluate that works for ``batches`` batches, then stops the search."""
    inner = simulator("1d", "pi", Plant(), 10.0)
    calls = []

    def evaluate(kp, ki):
        if len(calls) == batches:
            raise _Interrupt
        calls.append(kp.size)
        return inner(kp, ki)

    return evaluate


def test_resume_after_an_interruption_gives_the_same_result(pi_200, tmp_path):
    settings = SearchSettings(PAPER_BOUNDS, 200, seed=0)
    path = state_file(tmp_path, settings)
    with pytest.raises(_Interrupt):
        search(_interrupted_after(2), settings, state_path=path)
    resumed = search(simulator("1d", "pi", Plant(), 10.0), settings, state_path=path)
    assert (resumed.reused, resumed.evaluated, resumed.rejected) == (2, 2, None)
    _same(resumed, pi_200)
    again = search(_interrupted_after(0), settings, state_path=path)  # nothing left to do
    assert (again.reused, again.evaluated) == (4, 0)
    _same(again, pi_200)


def test_a_damaged_or_foreign_state_is_not_trusted(pi_200, tmp_path):
    settings = SearchSettings(PAPER_BOUNDS, 200, seed=0)
    path = state_file(tmp_path, settings)
    with pytest.raises(_Interrupt):
        search(_interrupted_after(3), settings, state_path=path)
    raw = json.loads(path.read_text())
    # A changed value without its checksum: the file is refused as a whole.
    raw["batches"][1]["arrays"]["tsd"]["values"][0] *= 2
    path.write_text(json.dumps(raw))
    with pytest.warns(UserWarning, match="checksum"):
        r = search(simulator("1d", "pi", Plant(), 10.0), settings, state_path=path)
    assert (r.reused, r.evaluated) == (0, 4)
    _same(r, pi_200)
    # A changed gain with a valid checksum (as another Optuna might have asked): the
    # replay stops at that batch and evaluates it and the rest again.
    from slipmj.search import state

    batches, _ = state.load(path, settings.key())
    batches[2] = state.Batch(batches[2].kp + 1e-9, batches[2].ki, batches[2].arrays)
    state.save(path, settings.key(), batches)
    with pytest.warns(UserWarning, match="batch 2 of the stored state"):
        r = search(simulator("1d", "pi", Plant(), 10.0), settings, state_path=path)
    assert (r.reused, r.evaluated) == (2, 2)
    _same(r, pi_200)


def test_a_larger_budget_reuses_a_smaller_ones_batches(pi_200, tmp_path):
    small = SearchSettings(PAPER_BOUNDS, 100, seed=0)
    path = state_file(tmp_path, small)
    first = search(simulator("1d", "pi", Plant(), 10.0), small, state_path=path)
    assert state_file(tmp_path, SearchSettings(PAPER_BOUNDS, 200, seed=0)) == path
    more = search(
        simulator("1d", "pi", Plant(), 10.0),
        SearchSettings(PAPER_BOUNDS, 200, seed=0),
        state_path=path,
    )
    assert (more.reused, more.evaluated) == (2, 2)
    _same(more, pi_200)
    assert np.array_equal(first.kp, pi_200.kp[:100])


def test_bad_settings_are_refused():
    with pytest.raises(InputError, match="budget"):
        SearchSettings(PAPER_BOUNDS, 0)
    with pytest.raises(InputError, match="sampler"):
        SearchSettings(PAPER_BOUNDS, 10, sampler="grid")
    with pytest.raises(InputError, match="bounds.kp"):
        Bounds(10.0, 10.0, 1.0, 2.0)
    with pytest.raises(InputError, match="no 'tsd'"):
        search(lambda kp, ki: {"mnf": kp}, SearchSettings(PAPER_BOUNDS, 5))


@pytest.fixture(scope="module")
def mpi_fill_500():
    """The kept sampler, seed 0, 500 evaluations on MPI: 7 batches of TPE, then
    filling, TPE, filling (batches 7, 8, 9)."""
    settings = SearchSettings(PAPER_BOUNDS, 500, seed=0)
    assert settings.sampler == "tpe-fill"
    assert (samplers.FILL_WARMUP_BATCHES, samplers.FILL_EVERY_BATCHES) == (7, 2)
    return search(simulator("1d", "mpi", Plant(), 10.0), settings)


def test_the_gap_filling_batch_is_asked_of_the_front_found(mpi_fill_500):
    r = mpi_fill_500
    tpe = search(
        simulator("1d", "mpi", Plant(), 10.0),
        SearchSettings(PAPER_BOUNDS, 350, seed=0, sampler="tpe"),
    )
    # Its first 7 batches are plain TPE's (the fill's draws do not touch TPE's stream).
    assert np.array_equal(r.kp[:350], tpe.kp) and np.array_equal(r.ki[:350], tpe.ki)
    # Batch 7 is what slipmj.search.fill proposes from those 350 pairs, bit for bit.
    kp, ki = fill.propose(
        tpe.kp,
        tpe.ki,
        tpe.arrays["mnf"],
        tpe.arrays["tsd"],
        50,
        PAPER_BOUNDS,
        np.random.default_rng([0, 1]),
    )
    assert np.array_equal(r.kp[350:400], kp) and np.array_equal(r.ki[350:400], ki)
    # It narrows the front's widest gap (the bound on epsilon between neighbours).
    # Measured: from ln(1.0491) to ln(1.0225) (the widest gap, as a factor).

    def widest(points):
        f = fq._front(points[np.all(np.isfinite(points), axis=1)])  # by increasing MNF
        return float(np.exp(fill.gap_widths(f[:, 0], f[:, 1]).max()))

    before, after = widest(r.objectives[:350]), widest(r.objectives[:400])
    assert after < before, (before, after)


def test_the_filling_brings_mpi_closer_to_the_exact_front_than_tpe_alone(grids, mpi_fill_500):
    # Measured at seed 0, 500 evaluations (two filling batches of the ten): epsilon
    # 1.01285, hypervolume ratio 1.00127; plain TPE 1.01496, 1.00085. Bounds leave
    # about 0.05 % of slack; the filling must beat TPE alone at the same budget.
    q = fq.quality(mpi_fill_500.objectives, grids["mpi"])
    tpe = search(
        simulator("1d", "mpi", Plant(), 10.0),
        SearchSettings(PAPER_BOUNDS, 500, seed=0, sampler="tpe"),
    )
    q_tpe = fq.quality(tpe.objectives, grids["mpi"])
    assert q["epsilon"] <= 1.0135, q
    assert q["hypervolume_ratio"] >= 1.0010, q
    assert q["epsilon"] < q_tpe["epsilon"], (q, q_tpe)
    assert q["hypervolume_ratio"] > q_tpe["hypervolume_ratio"], (q, q_tpe)


def test_a_search_interrupted_after_a_gap_filling_batch_resumes(mpi_fill_500, tmp_path):
    settings = SearchSettings(PAPER_BOUNDS, 500, seed=0)
    path = state_file(tmp_path, settings)
    inner = simulator("1d", "mpi", Plant(), 10.0)
    calls = []

    def stop_in_the_last_batch(kp, ki):
        calls.append(kp.size)
        if len(calls) == 10:  # the TPE batch after the fill
            raise _Interrupt
        return inner(kp, ki)

    with pytest.raises(_Interrupt):
        search(stop_in_the_last_batch, settings, state_path=path)
    resumed = search(inner, settings, state_path=path)
    assert (resumed.reused, resumed.evaluated, resumed.rejected) == (9, 1, None)
    _same(resumed, mpi_fill_500)


@pytest.mark.slow
@pytest.mark.parametrize(("ctrl", "bound"), [("pi", 1.0100), ("mpi", 1.0100)])
def test_900_evaluations_reach_the_issues_goal(grids, ctrl, bound):
    # Measured at seed 0 (docs/search.md), the kept sampler (TPE with gap filling):
    # PI epsilon 1.0084, MPI 1.0072 (plain TPE: 1.0085, 1.0108); the uniform sample of
    # 900 pairs: 1.048 and 1.044. Hypervolume ratios >= 0.9998 (MPI's beat the grid's).
    r = search(simulator("1d", ctrl, Plant(), 10.0), SearchSettings(PAPER_BOUNDS, 900, seed=0))
    q = fq.quality(r.objectives, grids[ctrl])
    assert q["epsilon"] <= bound, q
    assert q["hypervolume_ratio"] >= 0.9995, q
