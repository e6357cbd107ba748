"""The two grippers written here (models/parallel, models/fourbar) through the commands a
user runs: ``slipmj run`` on an experiment file, ``slipmj crossval``, and the snapshots'
contact forces (``render``).

References: ``simulate`` itself (the same numbers through the run folder), the exact 1-D
model (crossval's closed form), the recorded pad force (what the snapshots must draw).
"""

from __future__ import annotations

import json
import os
import shutil
import warnings

import numpy as np
import pytest
import yaml

from slipmj.cli import main
from slipmj.core.plant import Plant
from slipmj.experiments.tables import read_table
from slipmj.gripper import scene as sc
from slipmj.gripper.settings import GripperSettings
from slipmj.gripper.simulate import simulate

KP, KI = [20.0, 55.0], [30.0, 140.0]


def test_an_experiment_file_runs_the_fourbar_as_simulate_does(tmp_path, capsys):
    """``scene: fourbar`` in an experiment file: results.csv holds simulate's MNF and TSD
    (the pads' force through the map) to the last digit, with the pads' measured peak
    (``mnf_contact``) within 1 % beside it."""
    exp = tmp_path / "fourbar.yaml"
    exp.write_text(yaml.safe_dump({
        "name": "fourbar", "backend": "mujoco", "scene": "fourbar", "controller": "mpi",
        "duration": 0.3, "sweep": {"kp": KP, "ki": KI},
    }))  # fmt: skip
    assert main(["run", str(exp), "--out", str(tmp_path / "run"), "--quiet", "--no-figures"]) == 0
    rows = read_table(tmp_path / "run" / "results.csv")
    table = {k: np.array([float(row[k]) for row in rows]) for k in ("kp", "ki", "mnf", "tsd",
                                                                  "mnf_contact")}  # fmt: skip
    kp, ki = np.meshgrid(KP, KI, indexing="ij")
    order = np.lexsort((table["ki"], table["kp"]))
    ref = simulate("mpi", kp.ravel(), ki.ravel(), Plant(), 0.3,
                   settings=GripperSettings(scene="fourbar"))  # fmt: skip
    np.testing.assert_allclose(table["kp"][order], kp.ravel())
    np.testing.assert_allclose(table["mnf"][order], ref.mnf, rtol=1e-12)
    np.testing.assert_allclose(table["tsd"][order], ref.tsd, rtol=1e-12)
    np.testing.assert_allclose(table["mnf_contact"][order], ref.mnf, rtol=1e-2)


@pytest.mark.parametrize("timestep", [1e-3, 5e-4])
def test_the_fourbars_pads_press_the_reported_force_where_the_command_falls_fastest(timestep):
    """The paper grid's worst case for the linkage: K_P = 100 drops the command from 100 N to
    45 N in 15 ms. With pins as soft as the pads (connect impedance 0.99) the linkage's
    stored deflection unwound faster than the pads' contact: a pad left the object for a
    step and slammed back (measured peak 102.45 N at 1 ms, per-step 121 N at 0.5 ms,
    chatter 0.05). With the stiffer pins the pads' contact sensors, independent of the force
    map, measure the reported MNF within 0.1 % (the warning's tolerance is 1 %) and the
    step-by-step chatter stays below 1e-3, at the scene's step and at half of it."""
    settings = GripperSettings(scene="fourbar")
    kp, ki = np.array([100.0, 100.0, 100.0]), np.array([10.0, 30.0, 500.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no "measured peak normal force" warning
        r = simulate("pi", kp, ki, Plant(), 0.05, timestep=timestep, settings=settings)
    np.testing.assert_allclose(r.mnf, 100.0, rtol=1e-9)
    np.testing.assert_allclose(r.extras["mnf_contact"], r.mnf, rtol=1e-3)
    assert np.all(r.extras["contact_force_rms_dev"] < 1e-3), r.extras["contact_force_rms_dev"]


def test_pins_as_soft_as_the_pads_bounce_and_the_warning_names_it(tmp_path):
    """The cause, kept measurable: the same four-bar with its connect pins at the pads'
    impedance (0.99, 10 times the give) loses the pads for one step at t = 15 ms as PI
    100/30's command falls, and they slam back: the measured peak is 102.45 N against
    100 N, and the one warning names the bounce (a pad off the object while pressed), not
    the force map."""
    folder = tmp_path / "fourbar"
    shutil.copytree(sc.MODELS / "fourbar", folder)
    gripper = folder / "gripper.xml"
    text = gripper.read_text()
    assert text.count('solimp="0.999 0.999 0.001"') == 2  # the two connect pins
    gripper.write_text(text.replace('solimp="0.999 0.999 0.001"', 'solimp="0.99 0.99 0.001"'))
    settings = GripperSettings(scene=str(folder / "scene.yaml"))
    with pytest.warns(
        UserWarning,
        match=r"a pad left the object on 1 step\(s\) while pressed and came back: a bounce",
    ):
        r = simulate("pi", [100.0], [30.0], Plant(), 0.05, settings=settings)
    assert r.extras["pad_off_steps"].tolist() == [1]
    assert r.extras["mnf_contact"][0] == pytest.approx(102.45, rel=1e-3)


def test_crossval_on_the_fourbar_is_within_its_stated_tolerance(tmp_path, capsys):
    """``slipmj crossval --scene fourbar`` against the exact model: MNF within 0.6 %, TSD
    within 0.8 %, every stop within 2 ms, the pads' measured peak within 0.1 % of the MNF
    reported (docs/menagerie.md's tolerance for the four-bar; the bar's own errors: the
    sampled loop's one step)."""
    out = tmp_path / "cv"
    args = ["crossval", "--scene", "fourbar", "--kp", *map(str, KP), "--ki", *map(str, KI),
            "--duration", "1", "--out", str(out)]  # fmt: skip
    assert main(args) == 0
    rows = json.loads((out / "crossval.json").read_text())["rows"]
    assert sorted(r["controller"] for r in rows) == ["mpi", "pi"]
    for row in rows:
        assert row["n"] == 4 and row["reference"] == "closed-form"
        assert row["mnf_worst_pct"] < 0.6 and row["tsd_worst_pct"] < 0.8, row
        assert row["stops_agree"] == 4 and row["stop_error_max_ms"] < 2.0, row
        assert row["pad_force_worst_pct"] < 0.1, row
        assert row["dropped"] == 0 and row["diverged"] == 0


@pytest.mark.skipif(
    os.environ.get("MUJOCO_GL") in (None, "disable"), reason="no headless OpenGL library"
)
@pytest.mark.parametrize("scene", ["parallel", "fourbar"])
def test_the_snapshots_draw_the_pads_recorded_force(tmp_path, scene):
    """A position servo's ctrl is its target, not a force: the snapshots set each
    actuator's state from the force map, so MuJoCo's contact forces they draw on the pads
    add up to the recorded pad force (within 0.1 %) at the start, the middle and the end."""
    from slipmj.gripper import model as mm
    from slipmj.gripper import render

    settings = GripperSettings(scene=scene)
    res = render.render_run("pi", 20.0, 30.0, Plant(), 0.3, tmp_path, cameras=["closeup"],
                            width=160, height=120, settings=settings)  # fmt: skip
    r = res.result
    loaded = mm.load(settings=settings)
    recording = render.Recording(
        t=r.t, qpos=r.extras["qpos"], slip=r.slip[0], normal_force=r.normal_force[0],
        stop_time=float(r.stop_time[0]), mark_site=loaded.index.scene.description.mark_site,
        velocity=r.velocity[0],
    )  # fmt: skip
    assert sorted(p.name for p in res.snapshots) == sorted(
        f"{m}_closeup.png" for m in recording.moments()
    )
    painter = render.Painter(loaded, recording, 160, 120)
    try:
        pads, objects = set(painter.index.pad_geoms), set(painter.index.object_geoms)
        samples = (0, r.t.size // 2, r.t.size - 1)
        for i in samples:
            forces = painter.contact_forces(i)
            drawn = sum(
                forces[c, 0]
                for c in range(painter.data.ncon)
                if {int(g) for g in painter.data.contact[c].geom} & pads
                and {int(g) for g in painter.data.contact[c].geom} & objects
            )
            assert drawn == pytest.approx(float(r.normal_force[0][i]), rel=1e-3), (scene, i)
        assert r.normal_force[0][samples[0]] > 1.2 * r.normal_force[0][samples[-1]]
    finally:
        painter.close()
