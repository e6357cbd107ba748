"""Grippers as they are published: the force map from the actuators to the pads, actuators
driven through it (position servos included), the checks that see linkages, the import
step, and the two grippers written here (models/parallel, models/fourbar).

References: closed forms of each transmission (a tendon of coefficient 1/2 per finger, a
parallelogram finger's 1 / (L cos theta), a spring's torque over its lever), the exact
1-D model, the pads' own contact sensors, and slipmj's loop against a plain mj_step loop.
"""

from __future__ import annotations

import math
import re
import shutil
import warnings

import mujoco
import numpy as np
import pytest
import yaml

from slipmj.core.controllers import Controller, PIController
from slipmj.core.plant import Plant
from slipmj.errors import ModelError
from slipmj.gripper import importer
from slipmj.gripper import model as mm
from slipmj.gripper import scene as sc
from slipmj.gripper.callback import ControlCallbacks
from slipmj.gripper.settings import GripperSettings
from slipmj.gripper.simulate import simulate, simulate_single
from slipmj.onedim import closed_form

MODELS = sc.MODELS
#: Link length of the four-bar's parallelogram (m), its follower springs' stiffness (N m /
#: rad) and rest angle (rad): gripper.xml.
LINK, SPRING, SPRING_REF = 0.05, 0.06, 1.0


@pytest.fixture(scope="module")
def fourbar():
    loaded = mm.load(scene="fourbar")
    return loaded.model, loaded.index


@pytest.fixture(scope="module")
def parallel():
    loaded = mm.load(scene="parallel")
    return loaded.model, loaded.index


def _joint(model, index, name) -> float:
    return float(model.key_qpos[index.keyframe, model.joint(name).qposadr[0]])


# -- the force map against closed forms --


def test_the_parallel_grippers_map_is_its_tendon(parallel):
    """A tendon of coefficient 1/2 on each finger's opening: a tendon force F puts F/2 on
    each slide, and closing is a negative force: N = -F, no offset, and the friction along
    the slip loads no slide."""
    _, index = parallel
    m = index.computed_map
    assert index.mapped  # -1 is not the identity: the actuator is driven through the map
    np.testing.assert_allclose(m.effort_gain, [-1.0], rtol=1e-9)
    assert m.offset == pytest.approx(0.0, abs=1e-9)
    assert np.abs(m.load_gain @ index.direction).max() < 1e-9
    assert m.pad_gain.shape == (6, 1) and np.all(m.pad_gain * -1 > 0)  # every pad squeezes


def test_the_fourbars_map_is_its_parallelogram(fourbar):
    """Per side a driver torque tau presses the pad with tau / (L cos theta) (the pad moves
    L cos theta per radian along its normal); the tendon splits its force in halves, so
    N = F / (L cos theta); each follower spring adds k (ref - theta) / (L cos theta)."""
    model, index = fourbar
    theta = _joint(model, index, "gripper/right_driver_joint")
    follower = _joint(model, index, "gripper/right_follower_joint")
    gain = 1.0 / (LINK * math.cos(theta))
    m = index.computed_map
    np.testing.assert_allclose(m.effort_gain, [gain], rtol=2e-4)
    spring = 2 * SPRING * (SPRING_REF - follower) / (LINK * math.cos(follower))
    assert m.offset == pytest.approx(spring, rel=2e-3)
    # its slope with the pose: d/dtheta of 1/(L cos) is tan(theta)/(L cos), tiny at 0
    assert 0 < index.map_sensitivity < 10.0  # 1/m: a mm of pad motion moves it < 1 %


def test_the_shipped_scenes_maps_are_the_identity():
    """Where the actuators' force is the pads' (tendon of 1/2 per finger, gear = lever),
    runs command the actuators as before: their results stay as they were."""
    for name in ("bar", "bar-capsule", "bar-cylinder", "jaws", "patch"):
        index = mm.load(scene=name).index
        assert not index.mapped, name
        np.testing.assert_allclose(index.computed_map.effort_gain, 1.0, rtol=1e-12)


# -- runs: the pads press what the controller asks, as their sensors measure it --


@pytest.fixture(scope="module")
def runs():
    """PI 10/30 and MPI 20/30, and MPI 55/140 with a 50 ms lag from zero force, 1 s, on
    both grippers; with every warning they gave."""
    out = {}
    kp, ki = np.array([10.0, 20.0, 55.0]), np.array([30.0, 30.0, 140.0])
    for scene in ("parallel", "fourbar"):
        for kind, plant in (("pi", Plant()), ("mpi", Plant()), ("mpi", Plant(tau=0.05))):
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                r = simulate(kind, kp, ki, plant, 1.0, settings=GripperSettings(scene=scene))
            out[scene, kind, plant.tau] = (r, [str(w.message) for w in caught])
    return out


@pytest.mark.parametrize("scene", ["parallel", "fourbar"])
def test_the_reported_mnf_is_the_pads_measured_force(runs, scene):
    """MNF is the pads' total normal force the actuators make (the map, at the pose); the
    pads' contact sensors measure the same within 1 % (the warning's tolerance), lag runs
    included: they start from the keyframe's pose, the pads just touching, and nothing
    slams. Without a lag or saturation it is the command."""
    for key, (r, caught) in runs.items():
        if key[0] != scene:
            continue
        np.testing.assert_allclose(r.extras["mnf_contact"], r.mnf, rtol=1e-2, err_msg=str(key))
        assert not any("measured peak normal force" in w for w in caught), caught
        assert not r.extras["stray_contact"].any()
        if key[2] == 0:
            np.testing.assert_allclose(r.mnf, r.extras["mnf_command"], rtol=1e-9)


@pytest.mark.parametrize("scene", ["parallel", "fourbar"])
def test_both_grippers_agree_with_the_exact_model(runs, scene):
    """Against the exact 1-D model (closed form, no lag): MNF within 0.1 %, TSD within
    0.1 %, stops within 3 ms (the parallelogram's transmission changes by under 0.1 % at
    the pads' motion in a run; the rest is the sampled loop's one step)."""
    kp, ki = np.array([10.0, 20.0, 55.0]), np.array([30.0, 30.0, 140.0])
    for kind in ("pi", "mpi"):
        r, _ = runs[scene, kind, 0.0]
        ref = closed_form.solve(Controller.of(kind), kp, ki, Plant(), 1.0)
        np.testing.assert_allclose(r.mnf, ref.mnf, rtol=1e-3, err_msg=kind)
        np.testing.assert_allclose(r.tsd, ref.tsd, rtol=1e-3, err_msg=kind)
        stopped = np.isfinite(ref.stop_time)
        np.testing.assert_array_equal(np.isfinite(r.stop_time), stopped, err_msg=kind)
        np.testing.assert_allclose(r.stop_time[stopped], ref.stop_time[stopped], atol=3e-3)


@pytest.mark.parametrize("scene", ["parallel", "fourbar"])
def test_the_callback_adapter_gives_the_loops_results(scene):
    """A plain mj_step loop with the mjcb callbacks against slipmj's loop, a lag run from
    zero force on a free object: the same numbers (the stuck test of both judges every
    contact's cone; the drive's ctrl is set at the same point of each step)."""
    settings, plant = GripperSettings(scene=scene), Plant(tau=0.05)
    cb = ControlCallbacks(PIController([20.0], [30.0], monotonic=True), plant, duration=0.4,
                          settings=settings)  # fmt: skip
    with cb.installed():
        for _ in range(400):
            mujoco.mj_step(cb.model, cb.data)
    got = cb.metrics()
    ref = simulate_single("mpi", 20.0, 30.0, plant, 0.4, settings=settings, end_early=False)
    assert got["mnf"] == pytest.approx(float(ref.mnf[0]), rel=1e-12)
    assert got["tsd"] == pytest.approx(float(ref.tsd[0]), rel=1e-12)
    assert got["stop_time"] == pytest.approx(float(ref.stop_time[0]), abs=1e-9)


def test_a_servo_driven_by_its_target_and_one_made_a_force_actuator_agree(tmp_path):
    """drive: target (the servo as it comes, its target set every step) and drive: force
    (replaced at load by a force actuator on the same tendon) press the pads alike; a
    command past what the pads can be made to press is clamped and marked saturated."""
    folder = tmp_path / "parallel"
    shutil.copytree(MODELS / "parallel", folder)
    raw = yaml.safe_load((folder / "scene.yaml").read_text())
    raw["name"] = "parallel-force"
    raw["grip"][0]["drive"] = "force"
    (folder / "force.yaml").write_text(yaml.safe_dump(raw))
    kp, ki = np.array([20.0, 300.0]), np.array([30.0, 30.0])
    kw = dict(duration=0.3)
    with pytest.warns(UserWarning, match="commanded more than"):
        target = simulate("mpi", kp, ki, settings=GripperSettings(scene="parallel"), **kw)
    with pytest.warns(UserWarning, match="commanded more than"):
        force = simulate(
            "mpi", kp, ki, settings=GripperSettings(scene=str(folder / "force.yaml")), **kw
        )
    np.testing.assert_allclose(force.mnf[0], target.mnf[0], rtol=1e-6)
    np.testing.assert_allclose(force.tsd[0], target.tsd[0], rtol=1e-6)
    # K_P 300 at 1 m/s asks 300 N; the servo's target reaches 160 N, its forcerange 200 N
    assert target.extras["saturated"].tolist() == [False, True]
    assert force.extras["saturated"].tolist() == [False, True]
    assert target.mnf[1] == pytest.approx(mm.load(scene="parallel").index.grip_max, rel=1e-3)
    assert force.mnf[1] == pytest.approx(200.0, rel=1e-3)


def test_a_command_at_the_top_of_the_range_is_not_saturated():
    """K_P = 100 at 1 m/s asks 100 N of a hand whose actuator ends at 100 N; its map's
    products give the top as 99.99999999999999 N (Menagerie's Franka hand, imported): that
    rounding is the top, not a saturation; a micronewton more is one."""
    from slipmj.gripper.loop import beyond_top

    top = 99.99999999999999  # 100 N less one unit in the last place
    assert top < 100.0
    assert beyond_top(np.array([100.0, 99.0]), top).tolist() == [False, False]
    assert beyond_top(np.array([100.0 + 1e-6, 100.0]), 100.0).tolist() == [True, False]


# -- the import step --


@pytest.mark.parametrize("name, width", [("parallel", None), ("fourbar", 0.03)])
def test_the_shipped_grippers_are_the_import_steps_output(tmp_path, name, width):
    """Their scene.xml and scene.yaml are what slipmj import writes for their gripper.xml,
    as published, with no hand edit (only the wrapper's path to it differs)."""
    folder = tmp_path / name
    folder.mkdir()
    plan = importer.inspect(MODELS / name / "gripper.xml", width=width)
    lines = importer.write(plan, folder, name)
    assert any(line.startswith("force map at the grasp") for line in lines)
    assert (folder / "scene.yaml").read_text() == (MODELS / name / "scene.yaml").read_text()

    def same(text):
        return re.sub(r'(file="|from )[^" ]*gripper\.xml', r"\1gripper.xml", text)

    got, shipped = (
        same((folder / "scene.xml").read_text()),
        same((MODELS / name / "scene.xml").read_text()),
    )
    assert got == shipped
    # the gripper's file is attached, not copied
    assert "<attach" in shipped and "<model " in shipped and "right_finger" not in shipped


def test_a_gripper_in_another_folder_is_read_with_its_own_meshdir(tmp_path):
    """The wrapper names the user's file in its own folder; slipmj reads that file and its
    meshes (its own meshdir, from its own folder) and MuJoCo is handed those bytes: the
    model compiles with the user's files gone afterwards, and its palm mesh is there."""
    from slipmj.gripper import model_files

    user = tmp_path / "menagerie" / "hand"
    shutil.copytree(MODELS / "parallel", user)
    for name in ("scene.xml", "scene.yaml"):
        (user / name).unlink()
    out = tmp_path / "scenes" / "hand"
    out.mkdir(parents=True)
    importer.write(importer.inspect(user / "gripper.xml"), out, "hand")
    files = model_files.read(out / "scene.xml")
    assert files.names == ("scene.xml", "../../menagerie/hand/gripper.xml",
                           "../../menagerie/hand/assets/palm.obj")  # fmt: skip
    vertices = (user / "assets" / "palm.obj").read_text().count("\nv ")
    shutil.rmtree(user)
    model = model_files.compile_spec(files.spec())
    assert model.nmesh == 1 and model.mesh_vertnum[0] == vertices == 16


def test_the_import_lists_the_geoms_and_actuators_it_read():
    """The pad boxes are found, the finger's own box 3 mm behind them is a candidate that
    is watched, and the position servo is read with its gains and limits."""
    plan = importer.inspect(MODELS / "parallel" / "gripper.xml")
    pads = sorted(c.name for c in plan.pads)
    assert pads == sorted(f"{s}_pad_{k}" for s in ("left", "right") for k in (1, 2, 3))
    behind = [c for c in plan.candidates if not c.pad and c.body == "left_finger"]
    assert [c.name for c in behind] == ["left_finger_collision"]
    assert behind[0].gap == pytest.approx(0.003, abs=2e-4)
    law = plan.actuators[0].law
    assert law.servo and law.bias[1] == -8000.0 and law.force_range == (-200.0, 200.0)
    np.testing.assert_array_equal(plan.slip, [1.0, 0.0, 0.0])


def test_unnamed_pads_are_found_by_their_body_and_place(tmp_path):
    """As Menagerie publishes them: the parallel gripper with its geoms' names taken out
    imports with its pads given by body and place, runs, and its scene names the watched
    unnamed geom by its place (the file itself is neither copied nor changed)."""
    folder = tmp_path / "hand"
    shutil.copytree(MODELS / "parallel", folder)
    gripper = folder / "gripper.xml"
    geoms = r' name="(palm|left|right)_(visual|collision|finger_visual|finger_collision|pad_\d)"'
    text = re.sub(geoms, "", gripper.read_text())
    gripper.write_text(text)
    before = gripper.read_bytes()
    for name in ("scene.xml", "scene.yaml"):
        (folder / name).unlink()
    importer.write(importer.inspect(gripper), folder, "hand")
    assert gripper.read_bytes() == before
    raw = yaml.safe_load((folder / "scene.yaml").read_text())
    assert {"body": "gripper/left_finger", "index": 2} in raw["pads"] and len(raw["pads"]) == 6
    index = mm.load(scene=str(folder / "scene.yaml")).index
    labels = [label for _, label in index.strays]
    assert "geom 1 of body 'gripper/left_finger' (unnamed)" in labels
    r = simulate(
        "mpi", 20.0, 30.0, duration=0.3, settings=GripperSettings(scene=str(folder / "scene.yaml"))
    )
    ref = simulate("mpi", 20.0, 30.0, duration=0.3, settings=GripperSettings(scene="parallel"))
    np.testing.assert_allclose(r.tsd, ref.tsd, rtol=1e-9)


def test_the_scenes_command_shows_the_models_own_finger_masses(capsys):
    from slipmj.cli import main

    assert main(["scenes", "parallel", "fourbar"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert "fingers 20 g (the model's own)" in out[0] and "drive target" in out[0]
    assert "fingers 10 g (the model's own)" in out[1]
    assert "pads press 20 N per unit of force + 2.4 N" in out[1]


# -- what cannot work, one line each --


def _edited(tmp_path, name, old, new):
    folder = tmp_path / name
    shutil.copytree(MODELS / name, folder)
    text = (folder / "gripper.xml").read_text()
    assert old in text
    (folder / "gripper.xml").write_text(text.replace(old, new))
    return folder / "scene.yaml"


def _refusal(path) -> str:
    with pytest.raises(ModelError) as err:
        mm.load_model(scene=str(path))
    message = str(err.value)
    assert "\n" not in message and message.startswith(f"{path}: "), message
    return message


def test_a_linkage_that_cannot_squeeze_is_refused(tmp_path):
    """Without the connect constraints each coupler turns freely on its driver: the
    actuator moves the drivers, and nothing holds the couplers."""
    desc = _edited(
        tmp_path, "fourbar", "<equality>\n    <!-- The parallelograms", "<equality>\n    <!--"
    )
    text = (desc.parent / "gripper.xml").read_text()
    text = re.sub(r"<connect [^>]*/>", "", text)
    (desc.parent / "gripper.xml").write_text(text)
    message = _refusal(desc)
    assert "a linkage that cannot squeeze" in message and "coupler_joint" in message


def test_a_servo_that_cannot_press_the_pads_is_refused(tmp_path):
    """A servo whose targets all lie open of the grasp can only pull the fingers apart."""
    desc = _edited(tmp_path, "parallel", 'gainprm="1.254902 0 0" biasprm="0 -8000 -4"',
                   'gainprm="1.254902 0 0" biasprm="320 -8000 -4"')  # fmt: skip
    message = _refusal(desc)
    assert "does not squeeze within its range" in message and "position servo (kp 8000" in message


def test_a_geom_other_than_the_pads_touching_the_object_is_named(tmp_path):
    """The finger's own box brought level with the pads touches the object at the grasp:
    refused, named."""
    box = 'name="left_finger_collision" size="0.008 0.005 0.03" pos="0 {} 0.03"/>'
    desc = _edited(tmp_path, "parallel", box.format("0.008"), box.format("0.005"))
    message = _refusal(desc)
    label = "geom 'gripper/left_finger_collision' (body 'gripper/left_finger')"
    assert f"{label} touches 'object' at keyframe 'grasp' but is not a listed pad" in message


def test_a_geom_that_touches_during_a_run_is_reported(tmp_path):
    """A stop placed 50 mm past the crate's leading end: the MPI 20/30 run slips 0.12 m,
    runs into it, and the warning names it (its friction is the model's own)."""
    folder = tmp_path / "jaws"
    shutil.copytree(MODELS / "jaws", folder)
    text = (folder / "scene.xml").read_text()
    stop = '<geom name="stopper" type="box" size="0.01 0.05 0.05" pos="1.66 0 0"/>'
    stop += '\n    <body name="crate"'
    (folder / "scene.xml").write_text(text.replace('<body name="crate"', stop, 1))
    with pytest.warns(
        UserWarning, match=r"geom 'stopper' \(body 'world'\) touched the held object"
    ):
        r = simulate(
            "mpi",
            20.0,
            30.0,
            duration=0.4,
            settings=GripperSettings(scene=str(folder / "scene.yaml")),
        )
    assert r.extras["stray_contact"].tolist() == [True]


def test_a_users_finger_masses_are_kept_and_a_negative_one_refused(tmp_path):
    """Fingers of 0.5 kg stay 0.5 kg (and the runs say so); -0.05 kg is MuJoCo's own
    refusal, one line."""
    desc = _edited(tmp_path, "parallel", 'mass="0.02"', 'mass="0.5"')
    index = mm.load(scene=str(desc)).index
    assert set(index.finger_masses) == {0.5}
    r = simulate("mpi", 20.0, 30.0, duration=0.05, settings=GripperSettings(scene=str(desc)))
    assert r.extras["finger_mass"] == 0.5
    # given, the setting wins
    index = mm.load(settings=GripperSettings(scene=str(desc), finger_mass=0.03)).index
    assert set(index.finger_masses) == {0.03}
    desc = _edited(tmp_path / "neg", "parallel", 'mass="0.02"', 'mass="-0.05"')
    with pytest.raises(ModelError) as err:
        mm.load_model(scene=str(desc))
    message = str(err.value)
    # the first compile (a bounded child's) refuses it, naming the description and the MJCF
    assert "\n" not in message
    assert message.startswith(f"{desc}: model: {desc.parent / 'scene.xml'}: ")
    assert "cannot compile" in message and "mass and inertia" in message


def test_the_import_does_not_write_over_a_users_scene(tmp_path, capsys):
    """A scene.xml of the user's own in --out is refused (one line, exit 2) before any
    work; a bad --name likewise; a gripper that is not MJCF is MuJoCo's one line."""
    from slipmj.cli import main

    (tmp_path / "scene.xml").write_text("<mujoco/>")
    gripper = str(MODELS / "parallel" / "gripper.xml")
    assert main(["import", gripper, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "scene.xml: exists and was not written by slipmj import" in err
    assert (tmp_path / "scene.xml").read_text() == "<mujoco/>"
    assert main(["import", gripper, "--out", str(tmp_path / "a"), "--name", "Bad Name"]) == 2
    assert "--name: expected lower case" in capsys.readouterr().err
    (tmp_path / "junk.xml").write_text("not xml")
    assert main(["import", str(tmp_path / "junk.xml"), "--out", str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "cannot load the gripper" in err
