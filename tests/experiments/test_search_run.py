"""``sweep.method: search`` in a run folder: its tables and quality figures against an
independent computation, its resumption, and its reference front."""

import json
from pathlib import Path

import numpy as np
import pytest
from helpers import EXPERIMENTS

from slipmj.core import front_quality
from slipmj.core.grids import paper_grid
from slipmj.core.pareto import pareto_front
from slipmj.errors import ConfigError
from slipmj.experiments import schema
from slipmj.experiments.plan import RunPlan
from slipmj.experiments.runner import estimate, run_experiment
from slipmj.experiments.store import RunFolder
from slipmj.onedim import closed_form

SEARCH = ["sweep.method=search", "sweep.budget=100"]


def _load(name, *overrides):
    return schema.load(EXPERIMENTS / f"{name}.yaml", [*SEARCH, *overrides])


def _points(rows, controller):
    return np.array([(r["mnf"], r["tsd"]) for r in rows if r["controller"] == controller])


@pytest.fixture(scope="module")
def pi_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("search") / "run"
    return run_experiment(_load("fig05_pi_pareto"), out, figures=True), out


def test_tables_and_quality_match_an_independent_computation(pi_run):
    outcome, out = pi_run
    folder = RunFolder(out)
    rows = folder.read_table("results.csv")
    assert len(rows) == 100 and all(10 <= r["kp"] <= 100 and 10 <= r["ki"] <= 500 for r in rows)
    # Each row is that gain pair's exact closed-form run (the batched path, nothing else).
    kp = np.array([r["kp"] for r in rows])
    ki = np.array([r["ki"] for r in rows])
    exact = closed_form.solve("pi", kp, ki)
    np.testing.assert_allclose(
        _points(rows, "pi"), np.column_stack([exact.mnf, exact.tsd]), rtol=1e-15
    )
    # pareto.csv is the front of results.csv.
    front = folder.read_table("pareto.csv")
    found = _points(rows, "pi")
    np.testing.assert_array_equal(_points(front, "pi"), found[pareto_front(found)])
    # run.json's quality is front_quality's, against the whole paper grid.
    grid = closed_form.solve("pi", *paper_grid())
    expected = front_quality.quality(found, np.column_stack([grid.mnf, grid.tsd]))
    info = folder.run_info()
    (group,) = info["search"]
    assert info["reference"] == "grid (exact 1-D)" and info["budget"] == 100
    for k in ("epsilon", "hypervolume_ratio", "front_distance"):
        assert group["tpe-fill"][k] == pytest.approx(expected[k], abs=1e-6), k
    # and the other way: the grid's points against the found front (> 1: a found pair
    # between the grid's values beats the grid's front there)
    back = front_quality.epsilon(np.column_stack([grid.mnf, grid.tsd]), found)
    assert group["tpe-fill"]["reference_epsilon"] == pytest.approx(back, abs=1e-6)
    assert group["tpe-fill"]["curve"][-1] == [
        100,
        group["tpe-fill"]["hypervolume_ratio"],
        group["tpe-fill"]["epsilon"],
    ]
    # The random sample of the same budget beside it, in its own table.
    assert len(folder.read_table("baseline.csv")) == 100 and group["random"]["evaluated"] == 100
    # batch: the batch of 50 each pair was asked in, a whole number in the file and read.
    for table in ("results.csv", "baseline.csv"):
        lines = (out / table).read_text().splitlines()
        at = lines[0].split(",").index("batch")
        assert [line.split(",")[at] for line in lines[1:]] == ["0"] * 50 + ["1"] * 50, table
    assert [r["batch"] for r in rows] == [0] * 50 + [1] * 50
    assert all(type(r["batch"]) is int for r in rows)
    assert {"figures/search.png", "figures/pareto.png"} <= set(info["figures"])


class _Stop(Exception):
    pass


def test_a_search_caption_names_the_solver_not_its_bookkeeping(pi_run):
    """A search's results carry ``search:SAMPLER:METHOD``; the caption says the solver
    as a grid run's does (it once read "Solved by method search:tpe-fill:closed-form")."""
    from slipmj.figures import captions

    outcome, _ = pi_run
    assert {g.result.method for g in outcome.groups} == {"search:tpe-fill:closed-form"}
    text = captions.solver(_load("fig05_pi_pareto"), outcome.groups)
    assert text == "Solved by the piecewise closed form (exact, no time step).", text


def test_an_interrupted_search_run_resumes_to_the_same_tables(pi_run, tmp_path):
    _, done = pi_run
    exp = _load("fig05_pi_pareto")

    def stop_after_first_batch(pairs, total):
        if pairs >= 50:
            raise _Stop

    with pytest.raises(_Stop):
        run_experiment(exp, tmp_path, progress=stop_after_first_batch, figures=False)
    outcome = run_experiment(exp, tmp_path, figures=False)
    assert outcome.reused == 1 and outcome.computed == 3  # TPE's first batch was stored
    for table in ("results.csv", "pareto.csv", "baseline.csv"):
        assert (tmp_path / table).read_bytes() == (done / table).read_bytes(), table


def test_every_sweep_experiment_takes_the_search_overrides():
    sweeps = [
        p
        for p in sorted(EXPERIMENTS.glob("*.yaml"))
        if schema.load(p).kind is schema.ExperimentKind.SWEEP
    ]
    assert len(sweeps) >= 10
    for path in sweeps:
        exp = schema.load(path, ["sweep.method=search", "sweep.budget=900"])
        est = estimate(exp)
        assert "a search of 900 simulations" in est.what, path
        # The config written reads back as the same search.
        again = schema.from_mapping(exp.to_dict(), str(path))
        assert again.sweep == exp.sweep


def test_a_grid_run_folder_is_a_reference(tmp_path):
    small = ["sweep.kp={start: 10, stop: 100, num: 10}", "sweep.ki={start: 10, stop: 500, num: 50}"]
    grid = schema.load(EXPERIMENTS / "fig05_pi_pareto.yaml", small)
    run_experiment(grid, tmp_path / "grid", figures=False)
    exp = _load(
        "fig05_pi_pareto", *small, f"sweep.reference={tmp_path / 'grid'}", "sweep.baseline=none"
    )
    run_experiment(exp, tmp_path / "search", figures=False)
    info = RunFolder(tmp_path / "search").run_info()
    found = _points(RunFolder(tmp_path / "search").read_table("results.csv"), "pi")
    ref = _points(RunFolder(tmp_path / "grid").read_table("results.csv"), "pi")
    assert info["reference"] == f"grid run {(tmp_path / 'grid').as_posix()}"
    assert info["search"][0]["tpe-fill"]["epsilon"] == pytest.approx(
        front_quality.epsilon(found, ref[pareto_front(ref)]), abs=1e-6
    )
    assert "random" not in info["search"][0]
    # A grid run of another plant is refused, naming the key.
    other = _load(
        "fig05_pi_pareto", *small, "plant.mass=2.0", f"sweep.reference={tmp_path / 'grid'}"
    )
    with pytest.raises(ConfigError, match="sweep.reference: .*plants differ"):
        run_experiment(other, tmp_path / "other", figures=False)


def test_a_search_needs_a_sweep_and_a_range():
    with pytest.raises(ConfigError, match="sweep.method: expected grid for a time_response"):
        schema.load(EXPERIMENTS / "fig03_pi_kp.yaml", ["sweep.method=search"])
    with pytest.raises(ConfigError, match="sweep.kp: expected a range"):
        _load("fig05_pi_pareto", "sweep.kp=[10]")
    text = json.dumps(_load("fig05_pi_pareto").to_dict()["sweep"])
    assert '"method": "search"' in text and '"budget": 100' in text


def test_the_search_figure_a_reader_can_trust(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(Path(__file__).resolve().parents[1] / "figures"))
    from figure_checks import legend_overlaps, missing_from_legends, unlabelled_axes

    from slipmj.figures import experiment as figures_of
    from slipmj.figures import search as search_figure
    from slipmj.figures.runs import MNF_LABEL, TSD_LABEL

    built = []
    real = search_figure.build
    monkeypatch.setattr(search_figure, "build", lambda *a: built.append(real(*a)) or built[-1])
    paretos = []
    real_pareto = figures_of.build_pareto  # what the run draws (experiments.catalog)
    monkeypatch.setattr(
        figures_of, "build_pareto", lambda *a: paretos.append(real_pareto(*a)) or paretos[-1]
    )
    run_experiment(_load("fig08_mpi_pareto", "sweep.budget=50"), tmp_path)
    (fig,) = built
    fig.canvas.draw()
    assert len([ax for ax in fig.axes if ax.get_title(loc="left").startswith("extra:")]) == 4
    assert not unlabelled_axes(fig), unlabelled_axes(fig)
    assert not missing_from_legends(fig), missing_from_legends(fig)
    assert not legend_overlaps(fig), legend_overlaps(fig)
    assert (tmp_path / "figures" / "search.png").stat().st_size > 10_000
    # the fronts on the axes of every other figure: TSD along x (log), MNF up
    fronts = [ax for ax in fig.axes if "fronts found" in ax.get_title(loc="left")]
    assert len(fronts) == 2
    for ax in fronts:
        assert (ax.get_xlabel(), ax.get_ylabel(), ax.get_xscale()) == (TSD_LABEL, MNF_LABEL, "log")
    # its pareto.png says it is a search's, and its gains are dots, not the grid's bars
    (pareto,) = paretos
    assert "found by a search" in pareto.get_suptitle(), pareto.get_suptitle()
    texts = [
        t.get_text() for ax in pareto.axes if ax.get_legend() for t in ax.get_legend().get_texts()
    ]
    assert any(t.startswith("one dot per Pareto-optimal gain pair the search found") for t in texts)
    assert not any("one bar per set" in t or "one cell per gain pair" in t for t in texts), texts


def test_local_workers_compute_the_batches_to_the_same_bit(tmp_path, monkeypatch):
    # --workers 2 splits each batch of 50 in two parts on two processes; --workers 1
    # computes it whole on one; neither may change a bit of what a serial run writes.
    pytest.importorskip("distributed")
    from slipmj.cli import main
    from slipmj.experiments.pool import DaskPool

    parts = []  # the parts of each batch sent to the workers, and their sizes
    real_run = DaskPool.run

    def counted(pool, fn, tasks):
        parts.append([t[3].size for t in tasks])
        return real_run(pool, fn, tasks)

    monkeypatch.setattr(DaskPool, "run", counted)

    small = ["sweep.budget=60", "duration=3"]  # a last batch of 10 too
    args = sum((["--set", s] for s in [*SEARCH[:1], *small]), [])
    fig08 = str(EXPERIMENTS / "fig08_mpi_pareto.yaml")
    for name, extra in (("serial", []), ("one", ["--workers", "1"]), ("two", ["--workers", "2"])):
        code = main(
            ["run", fig08, "--out", str(tmp_path / name), "--quiet", "--no-figures", *args, *extra]
        )
        assert code == 0, name
        if extra:  # 2 controllers x 2 samplers x batches of 50 and 10, split per worker
            expected = [[50], [10]] if extra[1] == "1" else [[25, 25], [5, 5]]
            assert parts == expected * 4, (name, parts)
            parts.clear()
    for table in ("results.csv", "pareto.csv", "baseline.csv"):
        serial = (tmp_path / "serial" / table).read_bytes()
        assert (tmp_path / "one" / table).read_bytes() == serial, table
        assert (tmp_path / "two" / table).read_bytes() == serial, table
    rows = RunFolder(tmp_path / "two").read_table("results.csv")
    assert len(rows) == 120 and {r["controller"] for r in rows} == {"mpi", "pi"}


@pytest.mark.parametrize(
    ("backend", "ctrl", "tau", "options"),
    [
        ("1d", "pi", 0.0, {}),  # closed form
        ("1d", "mpi", 0.05, {}),  # piecewise-exact (actuator lag)
        ("1d", "pi", 0.0, {"method": "integrator", "dt": 1e-3}),
        ("mujoco", "mpi", 0.0, {}),
    ],
)
def test_a_batch_split_in_parts_gives_each_pair_the_same_bits(backend, ctrl, tau, options):
    # What lets a pool split a search's batch: a pair's result does not depend on the
    # other pairs of its simulate call (nor, in MuJoCo, on the batch's threads).
    import dataclasses

    from slipmj.core.plant import Plant
    from slipmj.search.evaluate import simulator

    rng = np.random.default_rng(1)
    kp, ki = 10 + 90 * rng.random(12), 10 + 490 * rng.random(12)
    # RK4's cost is its step count: in 3 s the three pairs that stop have stopped (by
    # 0.27 s, closed form) and the others creep on, the same mix as in 10 s runs
    duration = {"mujoco": 0.5, "integrator": 3.0}.get(options.get("method", backend), 10.0)
    plant = dataclasses.replace(Plant(), tau=tau)
    evaluate = simulator(backend, ctrl, plant, duration, **options)
    whole = evaluate(kp, ki)
    if backend == "mujoco":
        split = [
            simulator(backend, ctrl, plant, duration, nthread=1)(kp[s], ki[s])
            for s in (slice(0, 5), slice(5, 12))
        ]
    else:
        split = [evaluate(kp[s], ki[s]) for s in (slice(0, 5), slice(5, 12))]
    assert whole.keys() == split[0].keys()
    for k in whole:
        joined = np.concatenate([p[k] for p in split])
        assert np.array_equal(whole[k], joined, equal_nan=True), k


def test_a_mujoco_search_runs_the_scene_it_names(tmp_path):
    # A search on --scene jaws simulates the jaws (checked against simulate with the
    # experiment's gripper settings), and its stored state is not the bar scene's.
    from slipmj import simulation
    from slipmj.experiments.search_run import STATE_DIR

    short = ["backend=mujoco", "duration=0.3", "sweep.budget=4", "sweep.baseline=none"]
    runs = {}
    for scene in ("bar", "jaws"):
        exp = _load("fig05_pi_pareto", *short, "sweep.reference=none", f"scene={scene}")
        run_experiment(exp, tmp_path / scene, figures=False)
        rows = RunFolder(tmp_path / scene).read_table("results.csv")
        kp, ki = np.array([r["kp"] for r in rows]), np.array([r["ki"] for r in rows])
        (case,) = RunPlan.of(exp).cases
        direct = simulation.simulate(
            "mujoco", "pi", kp, ki, case.plant, 0.3, gripper=RunPlan.of(exp).gripper
        )
        np.testing.assert_array_equal(
            _points(rows, "pi"), np.column_stack([direct.mnf, direct.tsd])
        )
        runs[scene] = (kp, _points(rows, "pi"), sorted((tmp_path / scene / STATE_DIR).iterdir()))
    assert np.array_equal(runs["bar"][0], runs["jaws"][0])  # the same seed asks the same gains
    assert not np.array_equal(runs["bar"][1], runs["jaws"][1])  # of another gripper
    assert runs["bar"][2][0].name != runs["jaws"][2][0].name


def test_a_grid_of_another_gripper_is_refused_as_reference(tmp_path):
    # A MuJoCo grid on the bar scene is not the reference of a search on the jaws, nor of
    # one with another physics step: the refusal names the key.
    short = ["backend=mujoco", "duration=0.05", "sweep.kp=[10, 100]", "sweep.ki=[10, 500]"]
    grid = schema.load(EXPERIMENTS / "fig05_pi_pareto.yaml", short)
    run_experiment(grid, tmp_path / "grid", figures=False)
    ref = f"sweep.reference={tmp_path / 'grid'}"
    base = ["sweep.budget=4", "sweep.baseline=none", ref]
    for other in ("scene=jaws", "gripper.timestep=0.0005"):
        exp = _load("fig05_pi_pareto", *short, *base, other)
        with pytest.raises(ConfigError, match="sweep.reference: .*gripper or plants differ"):
            run_experiment(exp, tmp_path / other.split("=")[0], figures=False)
    # The same gripper is accepted: the search's epsilon is against that grid's front.
    run_experiment(_load("fig05_pi_pareto", *short, *base), tmp_path / "same", figures=False)
    info = RunFolder(tmp_path / "same").run_info()
    assert info["reference"] == f"grid run {(tmp_path / 'grid').as_posix()}"


def test_a_search_rerun_with_another_ladder_setting_simulates_again(tmp_path):
    # The stored batches are keyed by every gripper setting (as a grid chunk's): a rerun
    # in the same folder with the box's centre of mass moved must not reuse the batches
    # of the centred box, and its results are those of simulate with the new settings.
    from slipmj import simulation

    short = ["backend=mujoco", "duration=0.05", "sweep.budget=3", "sweep.baseline=none"]
    short += ["sweep.reference=none", "scene=patch"]
    out = tmp_path / "run"
    for offset, computed in ((0.0, 1), (0.0, 0), (0.04, 1)):
        exp = _load("fig05_pi_pareto", *short, f"gripper.com_offset={offset}")
        run_experiment(exp, out, figures=False)
        info = RunFolder(out).run_info()["search"][0]["tpe-fill"]
        assert info["computed_batches"] == computed, (offset, info)
    rows = RunFolder(out).read_table("results.csv")
    kp, ki = np.array([r["kp"] for r in rows]), np.array([r["ki"] for r in rows])
    work = RunPlan.of(exp)
    (case,) = work.cases
    direct = simulation.simulate("mujoco", "pi", kp, ki, case.plant, 0.05, gripper=work.gripper)
    np.testing.assert_array_equal(_points(rows, "pi"), np.column_stack([direct.mnf, direct.tsd]))
