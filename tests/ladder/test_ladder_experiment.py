"""The ladder's experiment files: ``vary: {rung: [...]}`` validates, refuses what cannot run
in one line, routes each rung's settings to its simulations, and a tiny run writes the
claims table and the ladder figure."""

import csv
import io
import json
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from slipmj.analysis import ladder_report as report
from slipmj.cli import main
from slipmj.core.versions import software
from slipmj.experiments import chunks
from slipmj.experiments.plan import RunPlan
from slipmj.experiments.schema import ConfigError, from_mapping, load
from slipmj.experiments.tables import read_table
from slipmj.gripper.simulate import simulate
from slipmj.ladder import rungs
from slipmj.ladder.run_tables import CLAIMS_CSV, CLAIMS_MD

FILES = Path(__file__).resolve().parents[2] / "experiments" / "ladder"
SOFT = FILES / "ladder_soft.yaml"
TINY = [
    "sweep.kp=[10]",
    "sweep.ki=[30]",
    "duration=0.3",
    "vary.rung=[L0, L1]",
    "figures=[ladder]",
]


def _raw(**changes) -> dict:
    raw = yaml.safe_load(SOFT.read_text())
    raw.update(changes)
    return raw


def test_the_soft_file_holds_every_gain_the_claims_need():
    exp = load(SOFT)
    assert set(exp.vary.values) == {"L0", "L1", "L3-jaws"}
    kp, ki = set(exp.kp.values), set(exp.ki.values)
    assert {10, 20, 30, 55, 100} <= kp and {10, 20, 30} <= ki
    assert min(kp) == 10 and max(kp) == 100 and min(ki) == 10 and max(ki) == 500
    l1 = RunPlan.of(exp).cases[1].settings
    assert (l1.contact, l1.pad_stiffness, l1.timestep) == ("soft", 1e5, 2.5e-4)
    assert RunPlan.of(exp).cases[0].settings == rungs.rung("L0").settings
    assert "ladder" in exp.figures


def test_the_full_ladder_validates_with_every_rung():
    exp = load(FILES / "ladder.yaml")
    assert [c.label for c in RunPlan.of(exp).cases] == [r.name for r in rungs.RUNGS]
    assert [c.settings for c in RunPlan.of(exp).cases] == [r.settings for r in rungs.RUNGS]


@pytest.mark.parametrize(
    "changes, message",
    [
        ({"vary": {"rung": ["L9"]}}, "vary.rung[0]: expected one of L0, L1"),
        ({"backend": "1d"}, "expected only with backend mujoco"),
        ({"gripper": {"contact": "soft"}}, "gripper: expected none beside vary.rung"),
        ({"vary": {"plant.v0": [1, 2]}, "figures": ["ladder"]}, "expected ladder only with"),
        (
            {
                "sweep": {"kp": [10, 20], "ki": [10, 30], "method": "search"},
                "ladder": {"solver_check": True},
            },
            "ladder.solver_check: expected only with sweep.method grid",
        ),
        ({"ladder": {"reference": "L2"}}, "ladder.reference: expected one of the run's rungs"),
        ({"ladder": {"solver_check": True}, "dt": 2.5e-4}, "dt: expected none beside ladder"),
        ({"ladder": {"reference": "L0", "spare": 1}}, "ladder.spare"),
        (
            {"ladder": {"reference": "L0"}, "vary": {"plant.v0": [1, 2]}, "figures": ["fronts"]},
            "ladder: expected only with vary.rung",
        ),
    ],
)
def test_refusals_are_one_line(changes, message):
    with pytest.raises(ConfigError, match=message.replace("[", r"\[").replace("]", r"\]")):
        from_mapping(_raw(**changes), "ladder_soft.yaml")


def test_the_default_reference_not_among_the_rungs_is_refused_before_anything_runs():
    # (a ladder search of one rung once ran its whole search, then failed on the claims)
    raw = _raw(vary={"rung": ["L1", "L3-jaws"]})
    del raw["ladder"]
    want = "ladder.reference: expected one of the run's rungs (L1, L3-jaws), got L0 (the default"
    with pytest.raises(ConfigError, match=re.escape(want)):
        from_mapping(raw, "ladder_soft.yaml")
    raw["ladder"] = {"reference": "L1"}
    assert from_mapping(raw, "ladder_soft.yaml").ladder.reference == "L1"


def test_the_solver_check_adds_each_rung_under_the_tight_solver_at_half_its_step():
    exp = load(SOFT, [*TINY, "ladder.solver_check=true"])
    cases = RunPlan.of(exp).cases
    assert [c.label for c in cases] == ["L0", "L1", "L0 (tight solver)", "L1 (tight solver)"]
    assert [c.value for c in cases] == ["L0", "L1", "L0", "L1"]
    l0, l1, t0, t1 = (c.settings for c in cases)
    assert (t0.solver, t0.timestep) == ("tight", 5e-4)  # the bar scene's 1 ms, halved
    assert (t1.solver, t1.timestep) == ("tight", 1.25e-4)  # L1's 0.25 ms, halved
    assert t1.replace(solver="shipped", timestep=2.5e-4) == l1
    keys = [c.key for c in chunks.plan(RunPlan.of(exp))]
    assert len(set(keys)) == len(keys) == 8


def test_the_tight_solver_is_ten_times_the_iterations_at_tolerance_1e_12():
    """By hand: Newton's 100 iterations -> 1000, tolerance 1e-8 -> 1e-12, the bar's one
    noslip pass -> 10 at tolerance 1e-12; a solver without noslip keeps none."""
    from slipmj.gripper import model as mm
    from slipmj.gripper.settings import GripperSettings

    shipped = mm.load_model()
    tight = mm.load_model(settings=GripperSettings(solver="tight"))
    assert (shipped.opt.iterations, shipped.opt.tolerance) == (100, 1e-8)
    assert (tight.opt.iterations, tight.opt.tolerance) == (1000, 1e-12)
    assert (shipped.opt.noslip_iterations, tight.opt.noslip_iterations) == (1, 10)
    assert tight.opt.noslip_tolerance == 1e-12
    regularised = GripperSettings(contact="soft-regularised", timestep=2.5e-4, solver="tight")
    assert mm.load_model(settings=regularised).opt.noslip_iterations == 0


def test_every_rungs_tight_solver_is_at_least_as_tight_on_every_knob():
    """The check never loosens what a scene states: against each rung's shipped model,
    more (or as many) iterations and noslip sweeps, tolerances no larger, half the step."""
    from slipmj.experiments.plan import _tightened
    from slipmj.gripper import model as mm
    from slipmj.gripper.settings import TIGHT

    for rung in rungs.RUNGS:
        shipped = mm.load_model(settings=rung.settings)
        tight = mm.load_model(settings=_tightened(rung.settings))
        s, t = shipped.opt, tight.opt
        assert t.iterations == TIGHT.iterations * s.iterations, rung.name
        assert t.noslip_iterations == TIGHT.noslip_iterations * s.noslip_iterations, rung.name
        assert t.tolerance == min(s.tolerance, TIGHT.tolerance), rung.name
        assert t.noslip_tolerance == min(s.noslip_tolerance, TIGHT.noslip_tolerance), rung.name
        assert t.timestep == TIGHT.step * s.timestep, rung.name


def test_a_mujoco_chunk_belongs_to_its_mujoco_version(monkeypatch):
    exp = load(SOFT, TINY)
    before = [c.key for c in chunks.plan(RunPlan.of(exp))]
    other = {**chunks.software(), "mujoco": "0.0.0"}
    monkeypatch.setattr(chunks, "software", lambda: other)
    assert not set(before) & {c.key for c in chunks.plan(RunPlan.of(exp))}


def test_each_rung_has_its_own_chunk_keys():
    exp = load(SOFT, TINY)
    keys = [c.key for c in chunks.plan(RunPlan.of(exp))]
    assert len(set(keys)) == len(keys) == 4  # 2 rungs x 2 controllers
    assert keys == [c.key for c in chunks.plan(RunPlan.of(load(SOFT, TINY)))]  # and stable


def test_a_tiny_ladder_runs_with_each_rungs_settings(tmp_path, capsys):
    """L0 and L1 on PI/MPI 10/30 for 0.3 s: each rung's settings reach its simulations,
    the claims table and figure are written; rerun with the solver check, claims.md says
    which rows hold (Figs. 3, 4, 7 are not testable on one gain pair) and with which
    versions, run.json and the manifest record them, and the figure shows only the
    shipped rungs."""
    out = tmp_path / "run"
    args = ["run", str(SOFT), "--out", str(out), "--quiet"]
    assert main([*args, *sum((["--set", s] for s in TINY), [])]) == 0
    rows = read_table(out / "results.csv")
    assert [(r["label"], r["controller"]) for r in rows] == [
        ("L0", "pi"),
        ("L0", "mpi"),
        ("L1", "pi"),
        ("L1", "mpi"),
    ]
    # the reference: each rung's settings run directly
    for r in rows:
        direct = simulate(
            r["controller"], [10.0], [30.0], duration=0.3, settings=rungs.rung(r["label"]).settings
        )
        assert r["mnf"] == direct.mnf[0] and r["tsd"] == direct.tsd[0], r
    # L1 is its own run (0.25 ms, soft pads), whose pads keep the squeeze (1e-4 rms)
    assert rows[2]["tsd"] != rows[0]["tsd"]
    assert rows[2]["contact_force_rms_dev"] < 1e-3
    assert (out / "figures" / "ladder.png").read_bytes()[:4] == b"\x89PNG"
    table = (out / CLAIMS_CSV).read_text().splitlines()
    assert table[0].startswith("rung,claim,paper,reference,rung_value,verdict")
    assert {line.split(",")[0] for line in table[1:]} == {"L0", "L1"}
    assert report.report_of_folder(out)[1] == (out / CLAIMS_MD).read_text()
    assert "No solver check in this run" in (out / CLAIMS_MD).read_text()
    capsys.readouterr()
    assert main(["ladder", "report", str(out)]) == 0  # the claims again, from results.csv
    assert capsys.readouterr().out == (out / CLAIMS_MD).read_text()
    assert main(["ladder", "report", str(out), "--csv"]) == 0
    assert capsys.readouterr().out == (out / CLAIMS_CSV).read_text()
    assert main(["ladder", "report", str(tmp_path / "nothing")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("slipmj ladder report: error: ") and err.count("\n") == 1
    np.testing.assert_array_equal([r["kp"] for r in rows], [10.0] * 4)
    # the same run with the solver check: the shipped chunks are reused, the tight added
    sets = sum((["--set", s] for s in [*TINY, "ladder.solver_check=true"]), [])
    assert main(["run", str(SOFT), "--out", str(out), "--quiet", *sets]) == 0
    rows = read_table(out / "results.csv")
    assert [r["label"] for r in rows] == [
        "L0",
        "L0",
        "L1",
        "L1",
        "L0 (tight solver)",
        "L0 (tight solver)",
        "L1 (tight solver)",
        "L1 (tight solver)",
    ]
    md = (out / CLAIMS_MD).read_text()
    versions = software()
    assert f"Computed with MuJoCo {versions['mujoco']}, slipmj {versions['slipmj']}" in md
    assert "## Findings: hold under the tighter solver" in md
    findings = md.split("## Solver-sensitive")[0]
    # one gain pair: the share that holds is 1 on both solvers, a finding
    assert "| L1 | MPI: share of gains that hold the object |" in findings
    untestable = md.split("## Not testable on this grid")[1]
    assert "fig4: PI K_P=10, stops for K_I in" in untestable
    assert json.loads((out / "run.json").read_text())["versions"] == versions
    assert json.loads((out / "manifest.json").read_text())["versions"] == versions
    table = list(csv.DictReader(io.StringIO((out / CLAIMS_CSV).read_text())))
    assert {r["mujoco"] for r in table} == {versions["mujoco"]}
    assert {r["solver_check"] for r in table} <= {"holds", "solver-sensitive", "-"}
    assert report.report_of_folder(out)[1] == md


def test_bench_reports_each_available_rung_and_projects_its_experiment():
    """The projection is the measured batch step times the experiment's steps (both
    controllers, 10 s at the rung's step plus the settling); rungs this build lacks say why."""
    from slipmj.ladder import bench, profile

    figures = bench.bench(duration=0.01, repeats=1)
    assert figures["ladder_pairs"] == 64
    for name in ("L0", "L1"):
        dt = figures[f"ladder_{name}_timestep_s"]
        steps = 10.0 / dt + round(0.02 / dt)
        per_step = figures[f"ladder_{name}_us_per_batch_step"] * 1e-6
        assert figures[f"ladder_{name}_projected_experiment_s"] == pytest.approx(
            2 * steps * per_step, rel=0.01, abs=1.0
        )
    assert figures["ladder_L1_timestep_s"] == 2.5e-4
    assert figures["ladder_L0_step_cost_over_L0"] == 1.0
    # the profile: the bar's one noslip pass a step (L1's too: its resolved friction rows
    # are solved by the scene's noslip recipe), more sweeps on a free object
    assert figures["ladder_L0_noslip_sweeps_per_step"] == 1.0
    assert figures["ladder_L1_noslip_sweeps_per_step"] == 1.0
    assert figures["ladder_L2_noslip_sweeps_per_step"] > 1.0
    for name in ("L0", "L2"):
        stages = [figures[f"ladder_{name}_profile_{s}_us"] for s in profile.STAGES]
        assert min(stages) >= 0.0 and sum(stages) > 0.0
        assert (
            0
            < figures[f"ladder_{name}_mujoco_us_per_simulation_step"]
            < figures[f"ladder_{name}_us_per_simulation_step"]
        )
    table = bench.profile_table(figures).splitlines()
    assert len(table) == 2 + len(rungs.RUNGS)
    for r in rungs.RUNGS:
        assert figures[f"ladder_{r.name}_projected_experiment_s"] > 0, r.name
        assert 0 < figures[f"ladder_{r.name}_mujoco_share"] <= 1, r.name
    # L1 before its friction rows were resolved, timed beside it
    assert figures["ladder_L1-regularised_timestep_s"] == 2.5e-4
    assert figures["ladder_L1-regularised_us_per_batch_step"] > 0


def test_every_rungs_scene_is_shipped_and_its_settings_are_what_it_says():
    from slipmj.gripper import scene as sc

    assert [r.name for r in rungs.RUNGS] == [
        "L0",
        "L1",
        "L2",
        "L3-block",
        "L3-block-com10mm",
        "L3-block-com15mm",
        "L3-finger",
        "L3-jaws",
    ]
    for r in rungs.RUNGS:
        assert r.settings.scene in sc.shipped(), r.name
    assert rungs.rung("L2").settings.scene == "patch"
    assert rungs.rung("L1").settings.pad() == pytest.approx((1e5, 2 * (1e5 * 0.05) ** 0.5))
    with pytest.raises(Exception, match="rung: expected one of L0, L1"):
        rungs.rung("L9")


def test_ladder_cost_times_every_configuration_against_the_bar(capsys):
    """``slipmj ladder cost``: one row per configuration, the bar's ratio 1, the Python
    loop costing at least MuJoCo's step, and a control step at 1 ms over a 0.25 ms
    physics step four physics steps."""
    import json

    from slipmj.analysis.ladder_cost import CONFIGS

    argv = ["ladder", "cost", "--nsim", "2", "--duration", "0.01", "--rounds", "1", "--json"]
    assert main(argv) == 0
    rows = json.loads(capsys.readouterr().out)
    assert list(rows) == list(CONFIGS)
    assert rows["bar (L0)"]["mujoco_vs_bar"] == rows["bar (L0)"]["total_vs_bar"] == 1.0
    for name, r in rows.items():
        assert r["total_us"] >= r["mujoco_us"] > 0, name
    held = rows["patch, state, 0.25 ms / control 1 ms"]
    assert held["per_control_step_us"] == pytest.approx(4 * held["total_us"], rel=1e-12)


def test_the_bench_projects_the_ladder_file():
    """``slipmj bench --only ladder`` carries the ladder file's grid, duration and
    controllers (a wheel has no experiments/ folder): they must stay the file's."""
    from slipmj.ladder import bench

    exp = load(FILES / "ladder.yaml")
    assert exp.kp.values == bench.LADDER_KP and exp.ki.values == bench.LADDER_KI
    assert exp.duration == bench.LADDER_DURATION
    assert exp.controller == bench.LADDER_CONTROLLERS


def test_slipmj_ladder_rungs_prints_each_rungs_settings_with_their_units(capsys):
    from slipmj.gripper.settings import GripperSettings

    text = rungs.settings_text(GripperSettings(contact="soft", pad_stiffness=2e4, timestep=5e-4))
    assert text == "contact soft, timestep 0.0005 s, pad_stiffness 20000 N/m"
    assert main(["ladder", "rungs"]) == 0
    rows = capsys.readouterr().out.splitlines()[2:]
    assert [row.split(" | ")[0].lstrip("| ") for row in rows] == [r.name for r in rungs.RUNGS]
    assert rows[1].endswith("| contact soft, timestep 0.00025 s, pad_stiffness 100000 N/m |")


def test_a_search_runs_on_every_rung_with_its_own_settings(tmp_path):
    """``sweep.method: search`` with ``vary.rung`` (ladder_search.yaml): one search per
    rung and controller, each simulated with its rung's settings (the reference:
    simulate with those settings on the gains the search asked), each with its own
    stored state; the same seed asks the same first batch on every rung."""
    from slipmj.experiments.runner import run_experiment

    exp = load(
        FILES / "ladder_search.yaml",
        [
            "duration=0.05",
            "sweep.budget=3",
            "controller=[mpi]",
            "vary.rung=[L0, L3-jaws]",
            "figures=[ladder]",
        ],
    )
    assert [c.label for c in RunPlan.of(exp).cases] == ["L0", "L3-jaws"]
    out = tmp_path / "run"
    run_experiment(exp, out, figures=False)
    rows = read_table(out / "results.csv")
    gains = {}
    for label in ("L0", "L3-jaws"):
        mine = [r for r in rows if r["label"] == label]
        kp, ki = np.array([r["kp"] for r in mine]), np.array([r["ki"] for r in mine])
        direct = simulate("mpi", kp, ki, duration=0.05, settings=rungs.rung(label).settings)
        np.testing.assert_array_equal([r["mnf"] for r in mine], direct.mnf)
        np.testing.assert_array_equal([r["tsd"] for r in mine], direct.tsd)
        gains[label] = (kp, ki)
    np.testing.assert_array_equal(gains["L0"][0], gains["L3-jaws"][0])
    assert len(list((out / "search").iterdir())) == 2  # a state per rung
