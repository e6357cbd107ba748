"""Captions that state what decides a figure's result, from the run's own config.

Two runs whose figures differ must have captions that differ: Fig. 11 with the lag
starting from zero force and charged with the first command, noise held 0.1 s and 1 ms,
Coulomb and Stribeck friction. And the paper's claim that PI's TSD approaches zero is
checked against the closed-form floor ``m g / (mu K_I,max)`` the caption states.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from figure_checks import duplicated_panels, solid_blocks
from helpers import EXPERIMENTS, small_grid

from slipmj.experiments import catalog, schema
from slipmj.experiments.catalog import view_of
from slipmj.experiments.plan import RunPlan
from slipmj.experiments.runner import run_experiment
from slipmj.figures import captions
from slipmj.figures import experiment as figures
from slipmj.figures.canvas import new_figure, panel_title

#: A few gains and short runs: the captions read the config, not the numbers.
TINY = small_grid(4, 5)


def _run(tmp_path, stem: str, extra=()):
    exp = schema.load(EXPERIMENTS / f"{stem}.yaml", [*TINY, *extra])
    outcome = run_experiment(exp, tmp_path / "-".join([stem, *extra]), figures=False)
    return exp, outcome.groups


def _caption(fig) -> str:
    label = fig._supxlabel  # slipmj.figures.canvas.caption puts it there
    return " ".join(label.get_text().split()) if label is not None else ""


def test_fig11_caption_says_where_the_lag_starts(tmp_path):
    """Zero start vs charged start changes Fig. 11 by a factor of three: the title is the
    same, so the caption must tell them apart."""
    texts, titles = {}, {}
    for start in ("zero", "command"):
        exp, groups = _run(tmp_path, "fig11_mpi_actuator_lag", [f"plant.lag_start={start}"])
        fig = figures.build_fronts(view_of(exp), groups)
        texts[start] = captions.plain(_caption(fig))
        titles[start] = fig.get_suptitle()
        assert "T_act = 0, 0.05, 0.1 s" in texts[start], texts[start]
        assert f"lag_start: {start}" in texts[start]
    assert "f_n(0) = 0" in texts["zero"] and "f_n(0) = 0" not in texts["command"]
    assert "u(0) = K_P v_0" in texts["command"]
    assert texts["zero"] != texts["command"]
    assert titles["zero"].endswith("lag from zero force]"), titles
    assert titles["command"].endswith("lag from the first command]"), titles


def test_noise_captions_state_each_hold_and_never_simulink(tmp_path):
    exp, groups = _run(tmp_path, "noise_dt_mpi")
    text = captions.plain(_caption(figures.build_fronts(view_of(exp), groups)))
    assert "Simulink" not in text
    # every hold of the run, in the legend's order, and what the paper leaves open
    holds = ", ".join(f"{c.plant.noise_dt:g}" for c in RunPlan.of(exp).cases)
    assert holds == "0.1, 0.01, 0.001"
    assert f"T_s = {holds} s" in text, text
    assert "no sample time and no seed" in text and "zero mean" in text
    exp, groups = _run(tmp_path, "noise_seed_mpi")
    text = captions.plain(_caption(figures.build_fronts(view_of(exp), groups)))
    assert "T_s = 0.001 s" in text and "seeds 0, 1, 2, 3, 4" in text, text
    exp, groups = _run(tmp_path, "fig14_mpi_noise")
    text = captions.plain(_caption(figures.build_fronts(view_of(exp), groups)))
    assert "PSD = 0, 1e-05, 0.0001" in text and "T_s = 0.1 s (slipmj's default" in text


def test_the_caption_names_the_friction_law_and_the_solver(tmp_path):
    exp, groups = _run(tmp_path, "fig16_mpi_friction_laws")
    text = captions.plain(_caption(figures.build_fronts(view_of(exp), groups)))
    assert "Coulomb friction (the paper's) / Stribeck friction (v_s = 0.01 m/s)" in text, text
    # Stribeck is not linear between events: it runs on the integrator, whose step is said
    methods = {g.result.method for g in groups}
    assert any(m.startswith("rk4") for m in methods), methods
    step = re.search(r"RK4 integrator with step (\S+) s \(exact events\) \(Stribeck", text)
    assert step is not None, text
    assert any(f"dt={step.group(1)}s" in m for m in methods)
    assert "closed form (exact, no time step) (Coulomb)" in text, "which front is exact"


def test_a_mujoco_caption_names_the_scene_and_its_timestep(tmp_path):
    pytest.importorskip("mujoco")
    from slipmj.simulation import mujoco_timestep

    exp, groups = _run(
        tmp_path, "fig08_mpi_pareto", ["backend=mujoco", "sweep.kp.num=2", "sweep.ki.num=2"]
    )
    text = captions.solver(view_of(exp), groups)
    assert f"timestep {mujoco_timestep(None):g} s (the scene's)" in text, text
    assert "scene bar (the default)" in text and "contact mode noslip" in text
    exp = schema.load(EXPERIMENTS / "fig08_mpi_pareto.yaml", ["backend=mujoco", "dt=0.0005"])
    assert "timestep 0.0005 s" in captions.solver(view_of(exp))


def test_the_pi_front_ends_at_its_closed_form_floor(tmp_path):
    """The paper: PI's TSD approaches zero as MNF grows. On a grid with K_I <= 500 N/m it
    cannot go below m g / (mu K_I,max) = 9.81 / (0.7 * 500) m = 28.03 mm (captions.pi_floor_text
    derives it); the simulated front gets there to 0.1 % and no closer than 1e-6 below."""
    exp, groups = _run(tmp_path, "fig05_pi_pareto", ["sweep.kp.num=10", "sweep.ki.num=50"])
    (group,) = groups
    floor = 9.81 * 1.0 / (0.7 * 500.0)  # m, by hand from the plant and the grid
    (f,) = captions.pi_floors(groups)
    assert f.floor == pytest.approx(floor, rel=1e-12)
    tsd = group.result.tsd[group.front]
    assert tsd.min() >= floor * (1 - 1e-6), "a PI run slipped less than the floor"
    assert tsd.min() <= floor * (1 + captions.FLOOR_TOLERANCE), "the front reaches it"
    # MNF where it gets there: the least MNF among front points at the floor
    at = np.abs(tsd - floor) <= captions.FLOOR_TOLERANCE * floor
    assert f.mnf == pytest.approx(group.result.mnf[group.front][at].min())
    for build in (figures.build_pareto, figures.build_gains_vs_objectives):
        fig = build(view_of(exp), groups)
        text = captions.plain(_caption(fig))
        assert "= 28.03 mm" in text and "approaches zero" in text, text
        lines = [ln for ax in fig.axes for ln in ax.lines if "floor" in ln.get_label()]
        assert lines and all(ln.get_xdata()[0] == pytest.approx(floor) for ln in lines)


def test_mpi_has_no_pi_floor(tmp_path):
    exp, groups = _run(tmp_path, "fig09_mpi_pareto_gains")
    floors = captions.pi_floors(groups)
    assert [f.controller for f in floors] == ["PI"]  # the PI beside MPI only
    exp, groups = _run(tmp_path, "fig11_mpi_actuator_lag")
    assert captions.pi_floors(groups) == []


# -- the checks catch what they are meant to catch ----------------------------------------


def test_checks_fail_on_a_solid_panel():
    fig, (solid, bars) = new_figure(1, 2, figsize=(8, 3))
    x = np.geomspace(8e-3, 2.4e-2, 300)  # Fig. 9 b) once: 300 tied sets as vertical bars
    solid.vlines(x, 10, 500, lw=1.2, color="C0")
    solid.set_xscale("log")
    solid.set_xlim(7e-3, 1.5)
    bars.bar(np.arange(10, 101, 10), 500, width=7.5, color="C0")  # one K_P step apart
    fig.canvas.draw()
    found = solid_blocks(fig)
    assert len(found) == 1 and "fills a square" in found[0], found


def test_checks_fail_on_a_duplicated_panel_letter():
    fig, axes = new_figure(1, 3, figsize=(6, 2))
    for ax, letter in zip(axes, ("a", "b", "b")):
        ax.plot([0, 1], [0, 1])
        panel_title(ax, letter, "t")
    assert duplicated_panels(fig) == ["b"]
    panel_title(axes[2], "b2", "t")
    panel_title(axes[1], "b1", "t")
    assert duplicated_panels(fig) == []


def test_the_robust_caption_states_the_set_and_the_nominal_run(tmp_path):
    from PIL import Image

    exp = schema.load(EXPERIMENTS / "robust_mpi.yaml", TINY)
    out = tmp_path / "robust"
    run_experiment(exp, out, figures=True)
    with Image.open(out / "figures" / "robust.png") as image:
        text = image.text["Description"]
    for key, spec in exp.uncertainty.spec.to_dict().items():
        assert f"{key} {spec['min']:g} to {spec['max']:g} ({spec['num']} values)" in text, text
    assert "Nominal run: Solved by" in text and "Ideal actuator" in text


def _hand_built_groups(exp):
    """Groups of ``exp``'s cases and controllers with made-up metrics (no simulation)."""
    from slipmj.core.controllers import Controller
    from slipmj.core.groups import Group
    from slipmj.core.results import RunResult
    from slipmj.experiments.plan import RunPlan

    kp, ki = RunPlan.of(exp).gains
    out = []
    for case in RunPlan.of(exp).cases:
        for k, ctrl in enumerate(RunPlan.of(exp).controllers):
            mnf = kp + ki / 10.0 + case.index
            n = kp.size
            result = RunResult(
                Controller.of(ctrl), kp, ki, mnf, (1.0 + k) / mnf, np.full(n, np.nan),
                np.ones(n, bool), np.zeros(n, bool), "hand-built", exp.duration,
            )  # fmt: skip
            out.append(Group.of(case, ctrl, result))
    return out


@pytest.mark.parametrize("figure", ["ladder", "fronts"])
def test_a_ladder_caption_names_each_rungs_own_scene_contact_and_step(figure):
    """The ladder's rungs differ in scene, contact and step: the caption says each rung's,
    from its settings (slipmj.ladder.rungs), never the experiment's bar and noslip."""
    from slipmj.ladder.rungs import BY_NAME

    exp = schema.load(
        EXPERIMENTS / "ladder" / "ladder.yaml",
        ["vary.rung=[L0, L1, L2, L3-jaws]", "sweep.kp=[10, 55, 100]", "sweep.ki=[10, 30, 500]"],
    )
    text = _caption(catalog.BY_NAME[figure].build(exp, _hand_built_groups(exp)))
    said = re.search(r"MuJoCo, per rung: (.*?)\.(?: |$)", text)
    assert said, text
    per_rung = {}
    for part in said.group(1).split("; "):
        names, _, what = part.partition(": ")
        for name in names.split(", "):
            per_rung[name] = what
    assert sorted(per_rung) == ["L0", "L1", "L2", "L3-jaws"], per_rung
    for name, what in per_rung.items():
        s = BY_NAME[name].settings
        assert what.startswith(f"scene {s.scene}, contact mode {s.contact}, "), (name, what)
        step = f"timestep {s.timestep:g} s" if s.timestep else "the scene's timestep"
        assert what.endswith(step), (name, what)
    assert per_rung["L1"].startswith("scene bar, contact mode soft")
    assert per_rung["L2"].startswith("scene patch")
    assert "scene bar (the default)" not in text and "models/gripper" not in text
