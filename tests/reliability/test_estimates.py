"""Estimates that count everything before anything is made: the scene's own step, the
load check, robust members, uncertainty axes, search budgets, each rung's step; counted
in Python integers (nothing wraps), refused in one line that names the setting."""

from __future__ import annotations

import json
import shutil
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from slipmj import simulation
from slipmj.cli import main
from slipmj.core import budget
from slipmj.core.plant import Plant
from slipmj.experiments import chunks, runner, schema
from slipmj.experiments.plan import RunPlan
from slipmj.gripper import run_cost
from slipmj.gripper import scene as sc
from slipmj.gripper.settings import GripperSettings
from slipmj.ladder import rungs

BAR = Path(str(sc.MODELS)) / "gripper"


def refused(capsys, *args) -> str:
    t0 = time.monotonic()
    assert main(list(map(str, args))) == 2
    assert time.monotonic() - t0 < 30, "refused, but not before the work"
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and ": error: " in err and "unexpected" not in err, err
    return err


@pytest.fixture
def tiny_step_scene(tmp_path) -> Path:
    for name in ("gripper.xml", "scene.xml"):
        shutil.copy(BAR / name, tmp_path / name)
    xml = tmp_path / "scene.xml"
    xml.write_text(xml.read_text().replace('timestep="1e-3"', 'timestep="1e-9"'))
    (tmp_path / "scene.yaml").write_text(
        (BAR / "scene.yaml").read_text().replace("name: bar", "name: tiny")
    )
    return tmp_path / "scene.yaml"


def test_a_scene_s_own_tiny_step_is_counted(capsys, tiny_step_scene, tmp_path):
    """timestep="1e-9" in the scene's MJCF: counted (the bar's 1 ms step was assumed
    before) and refused at once for `simulate` and `run`, by the estimate's time (1e10
    steps of PI) or memory (the loop's per-step arrays), before the model's load check
    would step 2e7 times."""
    err = refused(
        capsys, "simulate", "--backend", "mujoco", "--scene", tiny_step_scene, "--controller", "pi"
    )
    assert "1e+10 steps (MuJoCo, timestep 1e-09 s" in err and "--force runs it anyway" in err
    err = refused(capsys, "simulate", "--backend", "mujoco", "--scene", tiny_step_scene)
    assert "1e+10 steps (MuJoCo, timestep 1e-09 s" in err and "of memory" in err
    exp = tmp_path / "exp.yaml"
    exp.write_text(
        yaml.safe_dump(
            {"name": "t", "backend": "mujoco", "controller": "pi", "scene": str(tiny_step_scene),
             "sweep": {"kp": [100.0], "ki": [10.0]}}
        )
    )  # fmt: skip
    assert "timestep 1e-09 s" in refused(capsys, "run", exp, "--out", tmp_path / "run")


def test_a_tiny_dt_is_refused_before_the_load_check(capsys):
    err = refused(capsys, "simulate", "--backend", "mujoco", "--dt", "1e-9", "--controller", "pi")
    assert "1e+10 steps" in err


def test_the_load_check_refuses_a_step_it_cannot_take():
    """Where a model is loaded without an estimate first, the load check itself refuses
    a step that would make it run 10^7 steps."""
    from slipmj.gripper.model import load_model

    with pytest.raises(sc.SceneError, match="keyframe: timestep 1e-09 s: the load check would"):
        load_model(timestep=1e-9)


def test_every_rung_is_estimated_at_its_own_step():
    """The estimate of a rung's chunk steps at the rung's step (0.25 ms on six rungs):
    4 times L0's steps, not L0's (the estimate once passed no gripper)."""
    estimate = chunks.estimate_run(RunPlan.of(_ladder()), calibrate=False)
    steps = {r.name: r.settings.timestep or 1e-3 for r in rungs.RUNGS}
    for name, step in steps.items():
        assert f"timestep {step:g} s" in _chunk_what(name), name
    assert estimate.seconds > 0


def _ladder(*overrides: str):
    return schema.load(
        Path(__file__).resolve().parents[2] / "experiments" / "ladder" / "ladder.yaml",
        ["sweep.kp=[10]", "sweep.ki=[30]", "controller=[mpi]", *overrides],
    )


def _chunk_what(rung: str) -> str:
    one = _ladder(f"vary.rung=[{rung}]", f"ladder.reference={rung}")
    return chunks.estimate_run(RunPlan.of(one), calibrate=False).what


def test_the_estimate_knows_when_runs_end():
    """The 1-D model's stop times against the loop's own: MPI runs on the bar end at the
    1-D stop plus the loop's hold, within the end check's period (load-independent)."""
    kp = np.array([10.0, 20.0, 55.0, 100.0])
    ki = np.array([30.0, 30.0, 80.0, 500.0])
    from slipmj.core.controllers import MPI

    result = simulation.simulate("mujoco", MPI, kp, ki, Plant(), 2.0)
    predicted = run_cost.expected_ends(MPI, kp, ki, Plant(), 2.0)
    np.testing.assert_allclose(result.extras["ended_at"], predicted, atol=0.01)


def test_robust_members_times_the_grid_are_counted(capsys, tmp_path):
    """10,000 members on a 2e6-pair grid with an actuator lag: refused, naming the
    members (once it started with no refusal at all)."""
    exp = tmp_path / "exp.yaml"
    exp.write_text(
        "name: r\ncontroller: [mpi]\nplant: {tau: 0.05}\nduration: 10\n"
        "sweep: {kp: {start: 10, stop: 100, num: 2000}, ki: {start: 10, stop: 500, num: 1000}}\n"
        "uncertainty:\n  plant.mu: {min: 0.5, max: 0.9, num: 100}\n"
        "  plant.mass: {min: 0.8, max: 1.2, num: 100}\n"
    )
    err = refused(capsys, "run", exp, "--out", tmp_path / "run")
    assert "10,000 members (uncertainty) x 2,000,000 gain pairs" in err, err


def test_a_robust_study_is_estimated_before_it_starts(capsys, tmp_path):
    """`slipmj robust study` runs the file's grid on every member too: the same file as
    above is refused before any simulation, naming the members (it once ran for hours)."""
    exp = tmp_path / "exp.yaml"
    exp.write_text(
        "name: r\ncontroller: [mpi]\nplant: {tau: 0.05}\nduration: 10\n"
        "sweep: {kp: {start: 10, stop: 100, num: 2000}, ki: {start: 10, stop: 500, num: 1000}}\n"
        "uncertainty:\n  plant.mu: {min: 0.5, max: 0.9, num: 100}\n"
        "  plant.mass: {min: 0.8, max: 1.2, num: 100}\n"
    )
    err = refused(capsys, "robust", "study", exp, "--out", tmp_path / "r.png")
    assert "10,000 members (uncertainty) x 2,000,000 gain pairs" in err, err
    assert not (tmp_path / "r.png").exists()


def test_uncertainty_axes_are_counted_in_integers_before_they_are_made(capsys, tmp_path):
    exp = tmp_path / "exp.yaml"
    axes = {f"plant.{k}": {"min": 0.5, "max": 0.9, "num": 10_000} for k in ("mu", "mass")}
    axes.update({"plant.v0": {"min": 0.5, "max": 2.0, "num": 10_000}})
    body = {"name": "u", "controller": "pi", "sweep": {"kp": [10.0], "ki": [30.0]}}
    exp.write_text(yaml.safe_dump({**body, "uncertainty": axes}))
    err = refused(capsys, "run", exp, "--out", tmp_path / "run")
    assert "the full product has 1,000,000,000,000 members, expected at most 10,000" in err
    axes["plant.mu"]["num"] = 1_000_000_000  # refused before a billion values are made
    exp.write_text(yaml.safe_dump({**body, "uncertainty": axes}))
    assert "uncertainty.plant.mu.num: expected an integer <= 10000" in refused(
        capsys, "run", exp, "--out", tmp_path / "run"
    )


def test_a_huge_search_budget_is_refused_naming_it(capsys, tmp_path):
    exp = tmp_path / "exp.yaml"
    exp.write_text(
        "name: s\ncontroller: pi\nsweep: {kp: {start: 10, stop: 100, num: 10},"
        " ki: {start: 10, stop: 500, num: 10}, method: search, budget: 10000000}\n"
    )
    err = refused(capsys, "run", exp, "--out", tmp_path / "run")
    assert "a search of 10,000,000 simulations (sweep.budget)" in err


def test_a_search_is_estimated_batch_by_batch():
    """900 simulations in batches of 50 on MuJoCo: 18 batches, each paying the batch's
    per-step cost (once estimated as one batch of 900)."""
    from slipmj.experiments import search_run

    raw = {
        "name": "s", "backend": "mujoco", "controller": "mpi", "duration": 1.0,
        "sweep": {"kp": {"start": 10, "stop": 100, "num": 10},
                  "ki": {"start": 10, "stop": 500, "num": 10},
                  "method": "search", "budget": 900, "baseline": "none"},
    }  # fmt: skip
    exp = schema.from_mapping(raw)
    one_batch = simulation.estimate(
        "mujoco", 50, Plant(), 1.0, controller="mpi", calibrate=False,
        kp=search_run._spread(exp, 50)[0], ki=search_run._spread(exp, 50)[1],
    )  # fmt: skip
    total = search_run.estimate(RunPlan.of(exp), calibrate=False).seconds
    sampler = search_run._sampler_seconds("tpe", 900)
    assert total == pytest.approx(18 * one_batch.seconds + sampler, rel=1e-9)


def test_the_calibration_measures_a_and_b_here():
    cost = run_cost.step_cost(GripperSettings(), 2)
    assert cost.measured and cost.batch_step > 0 and cost.sim_step >= 0
    assert run_cost.step_cost(GripperSettings(), 2) is cost  # once per process


def test_the_run_records_its_estimate_and_can_print_it(capsys, tmp_path):
    exp = tmp_path / "exp.yaml"
    exp.write_text("name: e\ncontroller: [pi]\nsweep: {kp: [10, 20], ki: [30]}\n")
    assert main(["run", str(exp), "--estimate"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("e: about ") and "2 simulations" in out
    outcome = runner.run_experiment(schema.load(exp), tmp_path / "run", figures=False)
    import json

    info = json.loads((outcome.out_dir / "run.json").read_text())
    assert info["estimated_seconds"] > 0


def test_a_batch_lasts_its_latest_run():
    """run_seconds against the cases worked by hand: sub-batches of two grouped by their
    ends, each stepped until its latest run ends (20 then 100 steps at 10 ms), every
    run counting its own steps."""
    ends = np.array([0.4, 0.1, 1.0, 0.2])  # s
    one = run_cost.StepCost(batch_step=1.0, sim_step=0.0)
    assert run_cost.run_seconds(ends, 0.01, one, 2) == (120.0, 20 + 100, 10 + 20 + 40 + 100)
    both = run_cost.StepCost(batch_step=1.0, sim_step=0.5)
    assert run_cost.run_seconds(ends, 0.01, both, 4)[0] == 100 + 0.5 * 170
    # the steps after 0.3 s at the cost the probe measured for the runs still going then
    # (3 s a simulation-step): 30 batch steps and 10 + 20 + 30 + 30 simulation-steps
    # before it, 70 and 10 + 70 after
    late = (0.3, run_cost.StepCost(batch_step=1.0, sim_step=3.0))
    assert run_cost.run_seconds(ends, 0.01, both, 4, late)[0] == 30 + 0.5 * 90 + 70 + 3 * 80


def test_the_probe_s_late_cost_keeps_the_batch_step():
    """The late cost attributes what the probe's last steps cost beyond the batch step
    to its live runs, never below the calibration's; without runs still going (all
    ended), the calibration's cost."""
    from slipmj.gripper.end_probe import Probe

    cost = run_cost.StepCost(batch_step=1e-3, sim_step=2e-5, measured=True)
    ends = np.array([0.1, np.nan])
    probe = Probe(np.ones(2), np.ones(2), ends, ends, 0.6, 2.0, 1.0, 1.4e-3, 2.0)
    assert probe.late_cost(cost) == run_cost.StepCost(1e-3, pytest.approx(2e-4), True)
    cheap = Probe(np.ones(2), np.ones(2), ends, ends, 0.6, 2.0, 1.0, 1.01e-3, 2.0)
    assert cheap.late_cost(cost).sim_step == 2e-5
    assert Probe(np.ones(2), np.ones(2), ends, ends, 0.6, 2.0, 1.0).late_cost(cost) is cost


def _counted(monkeypatch) -> dict:
    """Counts the budget check, the plan's estimate, the estimate of the grid and of each
    chunk while a command runs."""
    counts = {"check": 0, "plan": 0, "grid": 0, "chunk": 0}
    for name, owner, attr in (
        ("check", budget, "check"),
        ("plan", runner, "_estimate"),
        ("grid", runner, "estimate_run"),
        ("chunk", simulation, "estimate"),
    ):

        def counting(*args, _of=getattr(owner, attr), _name=name, **kwargs):
            counts[_name] += 1
            return _of(*args, **kwargs)

        monkeypatch.setattr(owner, attr, counting)
    return counts


def test_a_run_checks_its_budget_once(monkeypatch, tmp_path, capsys):
    """Following `slipmj run` of a 1-D grid (2 controllers in 2 chunks each): one budget
    check, one estimate of the plan, one per controller's chunks (no chunk is simulated
    through the checked entry point again: it is computed with the whole run checked)."""
    exp = tmp_path / "exp.yaml"
    exp.write_text(
        "name: e\ncontroller: [pi, mpi]\nchunk_size: 2\nsweep: {kp: [10, 20], ki: [30, 80]}\n"
    )
    counts = _counted(monkeypatch)
    assert main(["run", str(exp), "--out", str(tmp_path / "run"), "--quiet", "--no-figures"]) == 0
    assert counts == {"check": 1, "plan": 1, "grid": 1, "chunk": 2}


def test_a_mujoco_run_with_measured_costs_checks_its_budget_once(monkeypatch, tmp_path, capsys):
    """A MuJoCo run whose shipped-cost estimate passes CALIBRATE_ABOVE (here: any) is
    estimated again with its step costs measured: still one budget check and one plan
    estimate, each chunk estimated twice (shipped, then measured)."""
    exp = tmp_path / "exp.yaml"
    exp.write_text(
        "name: m\nbackend: mujoco\ncontroller: [pi, mpi]\nduration: 0.05\n"
        "sweep: {kp: [10, 20], ki: [30]}\n"
    )
    monkeypatch.setattr(simulation, "CALIBRATE_ABOVE", 0.0)
    counts = _counted(monkeypatch)
    assert main(["run", str(exp), "--out", str(tmp_path / "run"), "--quiet", "--no-figures"]) == 0
    assert counts == {"check": 1, "plan": 1, "grid": 2, "chunk": 4}
    info = json.loads((tmp_path / "run" / "run.json").read_text())
    assert info["estimated_seconds"] > 0
