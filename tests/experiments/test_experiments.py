"""Experiment files, ``slipmj run``, resume, and the tables of a run.

Every sweep runs on a 3 x 4 grid (``--set``) and the 1-D backend so the whole file
stays within a few tens of seconds on a shared 2-core machine.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import EXPERIMENTS, small_grid
from oracles import pareto_mask_brute_force

from slipmj.cli import main
from slipmj.core.plant import Plant
from slipmj.experiments import chunks as experiment_chunks
from slipmj.experiments import runner as experiment_runner
from slipmj.experiments import schema as experiment_config
from slipmj.experiments.plan import RunPlan
from slipmj.experiments.schema import ConfigError
from slipmj.experiments.tables import read_table
from slipmj.onedim import closed_form

FILES = sorted(EXPERIMENTS.glob("*.yaml"))
#: One file per paper figure (Figs. 3-15); fig16 and the noise studies go beyond the paper.
PAPER_FILES = sorted(p for p in EXPERIMENTS.glob("fig*.yaml") if int(p.name[3:5]) <= 15)
SMALL = small_grid(3, 4)
#: Time responses keep their gains; a 1.5 s run keeps their MuJoCo snapshots quick, and
#: the pictures beside the time series (tests/figures, tests/gripper) are left out here.
SHORT = ["duration=1.5", "snapshots.series=false"]


def _small(path: Path) -> list[str]:
    raw = yaml.safe_load(path.read_text())
    return SHORT if raw.get("kind") == "time_response" else SMALL


def _rows_by_group(rows):
    groups = {}
    for r in rows:
        groups.setdefault((r["case"], r["controller"]), []).append(r)
    return groups


# -- the experiment files ---------------------------------------------------------------


def test_one_file_per_paper_figure():
    numbers = sorted(int(p.name[3:5]) for p in PAPER_FILES)
    assert numbers == list(range(3, 16)), [p.name for p in PAPER_FILES]
    for p in FILES:
        exp = experiment_config.load(p)
        assert exp.name == p.stem, f"{p.name}: name {exp.name!r} differs from the file name"


@pytest.mark.parametrize(
    "path", [p for p in FILES if "time_response" not in p.read_text()], ids=lambda p: p.stem
)
def test_sweep_files_use_the_paper_grid(path):
    exp = experiment_config.load(path)
    np.testing.assert_array_equal(exp.kp.values, np.arange(10.0, 101.0))
    np.testing.assert_array_equal(exp.ki.values, np.arange(10.0, 501.0))
    noise = {k: getattr(exp.plant, k) for k in ("noise_psd", "noise_dt")}  # what studies vary
    nominal = Plant() if path in PAPER_FILES else Plant(**noise)
    assert exp.duration == 10.0 and exp.plant == nominal


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.stem)
def test_every_file_runs_on_a_small_grid(path, tmp_path):
    out = tmp_path / "run"
    assert (
        main(
            [
                "run",
                str(path),
                "--out",
                str(out),
                "--quiet",
                *sum((["--set", s] for s in _small(path)), []),
            ]
        )
        == 0
    )
    exp = experiment_config.load(out / "config.yaml")  # the resolved config validates
    want = experiment_config.load(path, _small(path))
    assert exp.replace(source="") == want.replace(source="")
    rows = read_table(out / "results.csv")
    assert len(rows) == exp.n_pairs * len(RunPlan.of(exp).controllers) * len(RunPlan.of(exp).cases)
    for key in ("kp", "ki", "mnf", "tsd", "stop_time", "finite_slip", "diverged"):
        assert key in rows[0]
    assert all(math.isfinite(r["mnf"]) and math.isfinite(r["tsd"]) for r in rows)
    assert (out / "pareto.csv").is_file()
    for fig in exp.figures:
        png = out / "figures" / f"{fig}.png"
        assert png.is_file() and png.read_bytes()[:4] == b"\x89PNG", png
    if exp.snapshots is not None and os.environ.get("MUJOCO_GL") not in (None, "disable"):
        # start, peak force, end (and stop where the body stops) for every gain pair and
        # camera; a force that peaks at t = 0 has one picture, "start = peak force"
        from slipmj.analysis.report import png_text

        snaps = out / "snapshots"
        names = {p.name for p in snaps.glob("*.png")}
        work = RunPlan.of(exp)
        assert len(work.cases) == 1  # the files with snapshots: one case, no label
        for c in work.controllers:
            for kp, ki in zip(*work.gains):
                for camera in exp.snapshots.cameras:
                    head = f"{c.name}_kp{kp:g}_ki{ki:g}_"
                    assert {f"{head}start_{camera}.png", f"{head}end_{camera}.png"} <= names
                    start = png_text(snaps / f"{head}start_{camera}.png")["Title"]
                    assert (f"{head}peak_force_{camera}.png" in names) != (
                        "start = peak force" in start
                    ), (head, camera, start)


# -- numbers against independent references ---------------------------------------------


def test_fig03_metrics_equal_the_closed_form(tmp_path):
    out = tmp_path / "fig03"
    assert (
        main(
            [
                "run",
                str(EXPERIMENTS / "fig03_pi_kp.yaml"),
                "--out",
                str(out),
                "--quiet",
                "--set",
                "snapshots=null",
            ]
        )
        == 0
    )
    rows = read_table(out / "results.csv")
    kp = np.array([r["kp"] for r in rows])
    ki = np.array([r["ki"] for r in rows])
    np.testing.assert_array_equal(kp, [10, 20, 30])
    np.testing.assert_array_equal(ki, [30, 30, 30])
    ref = closed_form.solve("pi", kp, ki, Plant(), 10.0)
    for key in ("mnf", "tsd", "stop_time"):
        got = np.array([r[key] for r in rows])
        np.testing.assert_allclose(
            got,
            getattr(ref, key),
            rtol=1e-9,
            atol=0,
            err_msg=f"{key} of the CSV vs closed_form.solve",
        )
    # The paper-checked value (FACTS.md): PI K_P=10, K_I=30 gives MNF 17.1926 N, TSD 0.48069 m.
    assert rows[0]["mnf"] == pytest.approx(17.1926, abs=1e-4)
    assert rows[0]["tsd"] == pytest.approx(0.48069, abs=1e-5)
    ts = np.load(out / "timeseries.npz")
    assert ts["velocity_0_pi"].shape == (3, ts["t_0_pi"].size)


def test_pareto_table_equals_brute_force_over_the_csv(tmp_path):
    out = tmp_path / "fig10"
    assert (
        main(
            [
                "run",
                str(EXPERIMENTS / "fig10_mpi_v0.yaml"),
                "--out",
                str(out),
                "--quiet",
                "--set",
                "sweep.kp.num=7",
                "--set",
                "sweep.ki.num=9",
                "--set",
                "controller=[mpi, pi]",
            ]
        )
        == 0
    )
    rows = _rows_by_group(read_table(out / "results.csv"))
    fronts = _rows_by_group(read_table(out / "pareto.csv"))
    assert len(rows) == 6  # 3 values of v0 x 2 controllers
    for key, group in rows.items():
        pts = np.array([[r["mnf"], r["tsd"]] for r in group])
        want = {(r["kp"], r["ki"]) for r, on in zip(group, pareto_mask_brute_force(pts)) if on}
        got = [(r["kp"], r["ki"]) for r in fronts[key]]
        assert set(got) == want and len(got) == len(want), key
        assert [r["pareto"] for r in group] == [int((r["kp"], r["ki"]) in want) for r in group]
        mnf = [r["mnf"] for r in fronts[key]]
        assert mnf == sorted(mnf), "pareto.csv is ordered by MNF"


def test_vary_applies_to_the_plant():
    exp = experiment_config.load(EXPERIMENTS / "fig13_mpi_friction.yaml")
    plants = [c.plant for c in RunPlan.of(exp).cases]
    assert [c.label.split()[0] for c in RunPlan.of(exp).cases] == ["Model-", "Model_n", "Model+"]
    np.testing.assert_allclose([p.mu for p in plants], [0.56, 0.7, 0.84], rtol=1e-12)
    np.testing.assert_allclose([p.mu_static for p in plants], [0.8, 1.0, 1.2], rtol=1e-12)
    exp = experiment_config.load(EXPERIMENTS / "fig14_mpi_noise.yaml")
    assert [c.plant.noise_psd for c in RunPlan.of(exp).cases] == [0.0, 1e-5, 1e-4]


# -- resume -------------------------------------------------------------------------------


def test_interrupted_run_resumes_without_recomputing(tmp_path, monkeypatch):
    exp = experiment_config.load(
        EXPERIMENTS / "fig12_mpi_mass.yaml", ["sweep.kp.num=5", "sweep.ki.num=6", "chunk_size=10"]
    )
    chunks = experiment_chunks.plan(RunPlan.of(exp))
    assert len(chunks) == 9  # 3 masses x ceil(30 / 10)
    calls = []
    real = experiment_chunks.simulation.simulate

    def counting(*args, **kwargs):
        calls.append(np.asarray(args[2]).copy())
        return real(*args, **kwargs)

    monkeypatch.setattr(experiment_chunks.simulation, "simulate", counting)

    def interrupt_after(n):
        seen = []

        def hook(chunk, computed):
            seen.append(chunk)
            if len(seen) == n:
                raise KeyboardInterrupt

        return hook

    out = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        experiment_runner.run_experiment(exp, out, on_chunk=interrupt_after(4), figures=False)
    assert len(calls) == 4
    assert len(list((out / "parts").glob("*.npz"))) == 4
    assert not list((out / "parts").glob(".tmp-*")), "no half-written part left behind"
    assert not (out / "results.csv").exists()

    calls.clear()
    done = []
    outcome = experiment_runner.run_experiment(
        exp, out, on_chunk=lambda c, computed: done.append(computed), figures=False
    )
    assert len(calls) == 5 and (outcome.computed, outcome.reused) == (5, 4)
    assert done == [False] * 4 + [True] * 5
    first = (out / "results.csv").read_text()

    calls.clear()
    outcome = experiment_runner.run_experiment(exp, out, figures=False)
    assert calls == [] and (outcome.computed, outcome.reused) == (0, 9)
    assert (out / "results.csv").read_text() == first

    # The resumed table equals an uninterrupted run in a fresh folder.
    monkeypatch.setattr(experiment_chunks.simulation, "simulate", real)
    experiment_runner.run_experiment(exp, tmp_path / "fresh", figures=False)
    assert (tmp_path / "fresh" / "results.csv").read_text() == first


def test_a_run_works_its_plan_out_once(tmp_path, monkeypatch):
    """The cases, controllers and gain grid are worked out once per run (estimate,
    chunk keys, computing, grouping and drawing all read that one plan)."""
    from slipmj.experiments import plan

    exp = experiment_config.load(
        EXPERIMENTS / "fig13_mpi_friction.yaml",
        ["sweep.kp.num=3", "sweep.ki.num=4", "chunk_size=5"],
    )
    calls = {"cases": 0, "grid": 0}
    cases, grid = plan._cases, plan.gain_grid

    def counted_cases(e):
        calls["cases"] += 1
        return cases(e)

    def counted_grid(*a):
        calls["grid"] += 1
        return grid(*a)

    monkeypatch.setattr(plan, "_cases", counted_cases)
    monkeypatch.setattr(plan, "gain_grid", counted_grid)
    outcome = experiment_runner.run_experiment(exp, tmp_path / "run", figures=False)
    assert outcome.computed == 3 * 3  # 3 cases x ceil(12 / 5) chunks: the plan was used
    assert calls == {"cases": 1, "grid": 1}


def test_cli_interrupt_then_resume(tmp_path, monkeypatch, capsys):
    """``slipmj run`` stopped by Ctrl-C exits 130; the rerun reports what it reused."""
    path = str(EXPERIMENTS / "fig05_pi_pareto.yaml")
    args = [
        "run",
        path,
        "--out",
        str(tmp_path),
        "--quiet",
        "--set",
        "sweep.kp.num=4",
        "--set",
        "sweep.ki.num=5",
        "--set",
        "chunk_size=7",
        "--no-figures",
    ]
    real = experiment_chunks.compute
    count = []

    def once(*a, **k):
        if count:
            raise KeyboardInterrupt
        count.append(1)
        return real(*a, **k)

    monkeypatch.setattr(experiment_chunks, "compute", once)
    assert main(args) == 130
    monkeypatch.setattr(experiment_chunks, "compute", real)
    capsys.readouterr()
    assert main(args) == 0
    assert "2 chunk(s) computed, 1 reused" in capsys.readouterr().out


def test_changed_input_is_a_new_chunk(tmp_path):
    a = experiment_config.load(EXPERIMENTS / "fig05_pi_pareto.yaml", SMALL)
    b = experiment_config.load(EXPERIMENTS / "fig05_pi_pareto.yaml", SMALL + ["plant.mass=1.1"])
    assert {c.key for c in experiment_chunks.plan(RunPlan.of(a))}.isdisjoint(
        c.key for c in experiment_chunks.plan(RunPlan.of(b))
    )


def test_a_change_of_the_exact_solvers_numerics_recomputes_its_chunks_only(monkeypatch):
    """fig11 (actuator lag 0, 0.05, 0.1 s): its lag chunks, solved by the piecewise-exact
    solver, change key with piecewise_exact.NUMERICS; its lag-free ones (closed form) and
    every chunk of fig05 (closed form) keep theirs."""
    from slipmj.onedim import piecewise_exact

    lag = experiment_config.load(EXPERIMENTS / "fig11_mpi_actuator_lag.yaml", SMALL)
    nominal = experiment_config.load(EXPERIMENTS / "fig05_pi_pareto.yaml", SMALL)
    before = [(c.case.plant.tau, c.key) for c in experiment_chunks.plan(RunPlan.of(lag))]
    before_nominal = [c.key for c in experiment_chunks.plan(RunPlan.of(nominal))]
    monkeypatch.setattr(piecewise_exact, "NUMERICS", piecewise_exact.NUMERICS + 1)
    after = [(c.case.plant.tau, c.key) for c in experiment_chunks.plan(RunPlan.of(lag))]
    assert {tau for tau, _ in before} == {0.0, 0.05, 0.1}
    for (tau, old), (_, new) in zip(before, after, strict=True):
        assert (old != new) == (tau > 0), tau
    assert [c.key for c in experiment_chunks.plan(RunPlan.of(nominal))] == before_nominal


def _key(**ident) -> str:
    text = json.dumps({"format": experiment_chunks.PART_FORMAT, **ident}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def test_shipped_files_keep_their_chunk_keys():
    """The keys of two shipped files (a range grid with a vary, a time response of listed
    gains), built here from the numbers the files state, not through the schema: a schema
    change that altered what a key hashes would make every stored run recompute."""
    common = {"backend": "1d", "duration": 10.0, "method": "auto", "dt": None, "model": None}
    kp, ki = np.meshgrid(np.linspace(10, 100, 91), np.linspace(10, 500, 491), indexing="ij")
    kp, ki = kp.ravel().tolist(), ki.ravel().tolist()  # K_P-major, as the paper's grid
    want = [
        _key(
            **common,
            controller="mpi",
            plant=dataclasses.asdict(Plant(mass=mass)),
            record=False,
            kp=kp[start : start + 5000],
            ki=ki[start : start + 5000],
        )
        for mass in (0.8, 1.0, 1.2)  # vary: {plant.mass: {values: [0.8, 1.0, 1.2]}}
        for start in range(0, len(kp), 5000)  # the default chunk_size
    ]
    exp = experiment_config.load(EXPERIMENTS / "fig12_mpi_mass.yaml")
    assert [c.key for c in experiment_chunks.plan(RunPlan.of(exp))] == want
    fig03 = dict(common, controller="pi", plant=dataclasses.asdict(Plant()), record=True)
    want = [_key(**fig03, kp=[10.0, 20.0, 30.0], ki=[30.0, 30.0, 30.0])]
    exp = experiment_config.load(EXPERIMENTS / "fig03_pi_kp.yaml")
    assert [c.key for c in experiment_chunks.plan(RunPlan.of(exp))] == want


# -- --set ----------------------------------------------------------------------------------


def test_overrides_by_dotted_path():
    exp = experiment_config.load(
        EXPERIMENTS / "fig10_mpi_v0.yaml",
        [
            "backend=mujoco",
            "sweep.kp.num=5",
            "plant.mass=1.2",
            "controller=[pi, mpi]",
            "vary.plant.tau=[0, 0.05]",
            "sweep.ki=[30, 40]",
            "plant.noise_psd=1e-5",
        ],
    )
    assert exp.backend.value == "mujoco" and exp.kp.values == (10.0, 32.5, 55.0, 77.5, 100.0)
    assert exp.plant.mass == 1.2 and exp.plant.noise_psd == 1e-5
    assert [c.name for c in RunPlan.of(exp).controllers] == ["pi", "mpi"]
    assert exp.vary.key == "plant.tau" and exp.vary.values == (0.0, 0.05)
    assert exp.ki.values == (30.0, 40.0)
    assert experiment_config.load(EXPERIMENTS / "fig10_mpi_v0.yaml", ["vary=null"]).vary is None


# -- errors -----------------------------------------------------------------------------------

GOOD = """\
name: t
backend: 1d
controller: mpi
plant: {mass: 1.0, mu: 0.7, mu_static: 1.0, v0: 1.0, tau: 0.0, noise_psd: 0.0}
duration: 10.0
sweep:
  kp: {start: 10, stop: 100, num: 3}
  ki: {start: 10, stop: 500, num: 3}
"""

BAD = [
    # (what to change, expected key path, words of the message)
    (GOOD.replace("mass: 1.0", "mass: -1.0"), "plant.mass", "expected a value > 0 kg"),
    (GOOD.replace("mu: 0.7", "mu: 0.0"), "plant.mu", "expected a value > 0"),
    (GOOD.replace("v0: 1.0", "v0: fast"), "plant.v0", "expected a number"),
    (GOOD.replace("controller: mpi", "controller: pid"), "controller", "expected one of pi, mpi"),
    (GOOD.replace("controller: mpi", "controller: [mpi, lqr]"), "controller[1]", "pi, mpi"),
    (GOOD.replace("backend: 1d", "backend: gazebo"), "backend", "expected one of 1d, mujoco"),
    (GOOD + "colour: red\n", "colour", "unknown key"),
    (GOOD.replace("tau: 0.0", "tua: 0.0"), "plant.tua", "unknown key"),
    (GOOD.replace("num: 3}\n  ki", "num: 2.5}\n  ki"), "sweep.kp.num", "expected an integer"),
    (GOOD.replace("stop: 100", "stop: 5"), "sweep.kp.stop", "expected a number >= 10"),
    (GOOD.replace("duration: 10.0", "duration: -1"), "duration", "expected a number > 0"),
    (GOOD + "vary: {plant.mass: [1.0, -0.5]}\n", "vary.plant.mass[1]", "plant.mass"),
    (GOOD + "vary: {plant.colour: [1, 2]}\n", "vary.plant.colour", "unknown key"),
    (GOOD + "bounds: {max_force: 10}\n", "bounds.max_slip", "missing"),
    (GOOD.replace("name: t\n", ""), "name", "missing"),
    (GOOD.replace("num: 3", "num: 5") + "kind: time_response\n", "sweep", "at most 20 gain pairs"),
    (GOOD + "figures: [pareto, feasible]\n", "bounds", "feasible figure needs"),
    (GOOD + "snapshots: true\n", "snapshots", "only in a time_response"),
    (
        GOOD + "kind: time_response\nsnapshots: {width: 0}\n",
        "snapshots.width",
        "expected an integer >= 1",
    ),
]


@pytest.mark.parametrize("text,key,words", BAD, ids=[b[1] for b in BAD])
def test_bad_files_give_one_line_errors(tmp_path, capsys, text, key, words):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as err:
        experiment_config.load(path)
    assert err.value.key == key and words in err.value.reason, str(err.value)
    assert main(["run", str(path), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    stderr = capsys.readouterr().err
    assert stderr.count("\n") == 1 and "Traceback" not in stderr, stderr
    assert stderr.startswith(f"slipmj run: error: {path}: {key}: "), stderr
    assert not (tmp_path / "o").exists()


def test_yaml_syntax_error(tmp_path, capsys):
    path = tmp_path / "broken.yaml"
    path.write_text(GOOD.replace("kp: {start: 10,", "kp: {start: 10,,]"))
    assert main(["run", str(path), "--quiet"]) == 2
    stderr = capsys.readouterr().err
    assert stderr.startswith(f"slipmj run: error: {path}: YAML syntax error at line 7"), stderr
    assert stderr.count("\n") == 1


def test_bad_override_names_the_key(tmp_path, capsys):
    path = EXPERIMENTS / "fig08_mpi_pareto.yaml"
    assert main(["run", str(path), "--set", "plant.mass=-2", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert f"{path}: plant.mass: expected a value > 0 kg, got -2 (set with --set)" in err, err
    assert main(["run", str(path), "--set", "sweep.kp.nmu=3", "--quiet"]) == 2
    assert "sweep.kp.nmu: unknown key" in capsys.readouterr().err
    assert main(["run", str(path), "--set", "nokey", "--quiet"]) == 2
    assert "expected KEY=VALUE" in capsys.readouterr().err
    assert main(["run", str(tmp_path / "missing.yaml"), "--quiet"]) == 2
    assert "cannot read the file" in capsys.readouterr().err


def test_every_experiment_pickles_for_a_pools_workers():
    """A chunk's task carries its experiment to a Dask worker: every shipped file (vary's
    entries, a ladder's rungs, an uncertainty set, a user's params) pickles and comes back
    equal."""
    import pickle

    files = [*FILES, *sorted((EXPERIMENTS / "ladder").glob("*.yaml"))]
    for p in files:
        exp = experiment_config.load(p)
        assert pickle.loads(pickle.dumps(exp)) == exp, p.name
    labelled = experiment_config.load(FILES[0], ["vary.plant.v0={values: [1, 2], labels: [a, b]}"])
    assert pickle.loads(pickle.dumps(labelled)).vary.labels == ("a", "b")


def test_resolved_config_round_trips():
    for p in FILES:
        exp = experiment_config.load(p)
        again = experiment_config.from_mapping(yaml.safe_load(exp.to_yaml()), exp.source)
        assert again == exp, p.name


def test_the_files_gripper_block_is_the_gripper_settings():
    """``gripper:`` is read by the settings' one definition (slipmj.gripper.settings): its
    keys are the settings' but the scene (the file's own ``scene:``), each checked by its
    Quantity with the file and key path in the message."""
    from slipmj.experiments.schema.models import GRIPPER_KEYS
    from slipmj.gripper.settings import SETTINGS, GripperSettings

    assert tuple(k for k in SETTINGS if k != "scene") == GRIPPER_KEYS
    raw = yaml.safe_load(GOOD) | {"backend": "mujoco", "gripper": {"contact": "soft"}}
    exp = experiment_config.from_mapping(raw, "f.yaml")
    assert exp.gripper == GripperSettings(contact="soft")
    # finger_mass None (the model's own) is not written, as every None
    assert yaml.safe_load(exp.to_yaml())["gripper"] == {
        "contact": "soft",
        "slip_sensor": "state",
        "com_offset": 0.0,
        "solver": "shipped",
    }
    for gripper, message in (
        ({"finger_mass": -1}, "f.yaml: gripper.finger_mass: expected a value > 0 kg, got -1"),
        ({"pad_damping": 1.0}, "f.yaml: gripper.pad_damping: expected only with contact soft"),
        ({"scene": "bar"}, "f.yaml: gripper.scene: unknown key (expected one of: finger_mass"),
    ):
        with pytest.raises(experiment_config.ConfigError) as err:
            experiment_config.from_mapping(raw | {"gripper": gripper}, "f.yaml")
        assert str(err.value).startswith(message), str(err.value)


# -- MuJoCo (only once its backend exists) ------------------------------------------------------


def test_fig08_runs_on_mujoco_tiny(tmp_path):
    out = tmp_path / "mj"
    assert (
        main(
            [
                "run",
                str(EXPERIMENTS / "fig08_mpi_pareto.yaml"),
                "--out",
                str(out),
                "--quiet",
                "--set",
                "backend=mujoco",
                "--set",
                "sweep.kp=[20, 40]",
                "--set",
                "sweep.ki=[30]",
                "--set",
                "duration=0.5",
                "--set",
                "controller=mpi",
            ]
        )
        == 0
    )
    rows = read_table(out / "results.csv")
    ref = closed_form.solve("mpi", [20.0, 40.0], [30.0, 30.0], Plant(), 0.5)
    # MuJoCo against the exact 1-D model: FACTS.md measured TSD within 0.1 %, MNF 2-4 % high.
    np.testing.assert_allclose([r["tsd"] for r in rows], ref.tsd, rtol=0.05)
    np.testing.assert_allclose([r["mnf"] for r in rows], ref.mnf, rtol=0.1)


def test_progress_bar_draws_only_when_asked():
    import io

    from slipmj.cli.progress import ProgressBar

    quiet = io.StringIO()  # not a TTY: nothing drawn
    with ProgressBar(10, "x", stream=quiet) as bar:
        bar.update(10)
    assert quiet.getvalue() == ""
    loud = io.StringIO()
    with ProgressBar(10, "sweep", stream=loud, enabled=True, width=10) as bar:
        bar.update(5)
        bar.update(10)
    assert "\rsweep [#####.....]  50%  5/10 pairs" in loud.getvalue()
    assert loud.getvalue().endswith("100%  10/10 pairs  0 s\n")


def test_missing_mujoco_is_one_line(tmp_path, capsys, monkeypatch):
    """Without the mujoco package the MuJoCo backend is a one-line error, not a traceback."""
    import sys

    for name in [
        m for m in sys.modules if m == "mujoco" or m.startswith(("mujoco.", "slipmj.gripper"))
    ]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco -> ImportError
    assert (
        main(
            [
                "run",
                str(EXPERIMENTS / "fig08_mpi_pareto.yaml"),
                "--out",
                str(tmp_path),
                "--quiet",
                "--set",
                "backend=mujoco",
                "--set",
                "sweep.kp=[20]",
                "--set",
                "sweep.ki=[30]",
            ]
        )
        == 2
    )
    err = capsys.readouterr().err
    assert "the mujoco backend needs the mujoco package" in err and err.count("\n") == 1, err
