"""Scene descriptions (slipmj/gripper/scene.py): the shipped scenes, what is computed from
the compiled model, the refusals, a renamed copy of the bar scene, and the agreement of
every scene with the exact 1-D model where its physics reduce to it."""

from __future__ import annotations

import re
import shutil

import mujoco
import numpy as np
import pytest
import yaml

from slipmj.cli.scenes import summary
from slipmj.core.controllers import PIController
from slipmj.core.grids import gain_grid
from slipmj.core.plant import Plant
from slipmj.gripper import model as mm
from slipmj.gripper import scene as sc
from slipmj.gripper.callback import ControlCallbacks
from slipmj.gripper.settings import GripperSettings
from slipmj.gripper.simulate import simulate, simulate_single
from slipmj.onedim import closed_form

SCENES = ("bar", "bar-capsule", "bar-cylinder", "jaws")
BAR_FOLDER = sc.MODELS / "gripper"


def test_the_shipped_scenes_are_listed_by_short_name():
    assert set(SCENES) <= set(sc.shipped())
    for name in SCENES:
        assert sc.resolve(name).name == name
        line = summary(sc.resolve(name))
        assert "\n" not in line and line.startswith(name)
        assert ("free joint" if name == "jaws" else "slide joint") in line


@pytest.mark.parametrize(
    "name, usable",
    [
        # by hand: bar top 5.0 + 1.55 m (capsule 1.535 + 0.015), pad sphere tops 3.5 + 0.005 m
        ("bar", 3.045),
        ("bar-capsule", 3.045),
        ("bar-cylinder", 3.045),
        # the crate's trailing end 1.6 m upstream, the capsule pads' upstream end 0.015 m
        ("jaws", 1.585),
    ],
)
def test_usable_slip_is_computed_from_the_geometry(name, usable):
    index = mm.load(scene=name).index
    assert index.usable_slip == pytest.approx(usable, abs=1e-12)


def test_geom_extent_against_brute_force_points():
    """The closed-form extents of a turned box, capsule, cylinder, ellipsoid and a mesh
    along a skew direction, against the extremes of many points on each surface."""
    spec = mujoco.MjSpec()
    rng = np.random.default_rng(3)
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * [
        0.02,
        0.03,
        0.05,
    ]
    spec.add_mesh(name="brick", uservert=corners.ravel().tolist())
    kinds = [
        ("box", [0.02, 0.03, 0.05]),
        ("capsule", [0.02, 0.05, 0]),
        ("cylinder", [0.02, 0.05, 0]),
        ("ellipsoid", [0.02, 0.03, 0.05]),
        ("mesh", None),
    ]
    for i, (kind, size) in enumerate(kinds):
        quat = rng.normal(size=4)
        body = spec.worldbody.add_body(
            pos=[i * 0.3, 0.1, -0.2], quat=(quat / np.linalg.norm(quat)).tolist()
        )
        g = body.add_geom(name=kind, type=getattr(mujoco.mjtGeom, f"mjGEOM_{kind.upper()}"))
        if size is None:
            g.meshname = "brick"
        else:
            g.size = size
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    d = np.array([0.3, -0.5, 0.8])
    d /= np.linalg.norm(d)
    u = rng.normal(size=(200_000, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)  # directions for surface points
    for kind, _ in kinds:
        gid = model.geom(kind).id
        lo, hi = sc.geom_extent(model, data, gid, d)
        local = _surface_points(kind, model.geom_size[gid], u, corners)
        world = data.geom_xpos[gid] + local @ data.geom_xmat[gid].reshape(3, 3).T
        proj = world @ d
        # the sampled points reach within 1e-4 m of the true extremes, never beyond them
        # (1e-9 m: MuJoCo re-centres a mesh on its own frame, in floating point)
        assert proj.min() >= lo - 1e-9 and proj.min() - lo < 1e-4, kind
        assert proj.max() <= hi + 1e-9 and hi - proj.max() < 1e-4, kind


def _surface_points(kind, s, u, corners):
    """Points on (or in) each shape, in its own frame."""
    if kind == "box":
        return np.sign(u) * s
    if kind == "ellipsoid":
        return u * s
    if kind == "mesh":
        return corners
    r, h = s[0], s[1]
    ring = u[:, :2] / np.linalg.norm(u[:, :2], axis=1, keepdims=True) * r
    ends = np.where(u[:, 2:] > 0, h, -h)
    if kind == "cylinder":
        return np.column_stack([ring, ends[:, 0]])
    return np.column_stack([u[:, :2] * r, ends[:, 0] + u[:, 2] * r])  # capsule: end spheres


def test_index_reads_the_bar_scene_as_the_old_constants_did():
    """What was hard-coded (pad normal world x, slip world z down, friction index 1, two
    contacts) now comes out of the compiled model."""
    index = mm.load().index
    np.testing.assert_array_equal(index.direction, [0.0, 0.0, -1.0])
    np.testing.assert_array_equal(index.pad_normals, [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
    assert index.slip_index == 1 and index.contact_points == (1, 1) and not index.free
    jaws = mm.load(scene="jaws").index
    np.testing.assert_array_equal(jaws.direction, [1.0, 0.0, 0.0])
    np.testing.assert_array_equal(jaws.pad_normals, [[0.0, 0.0, -1.0], [0.0, 0.0, 1.0]])
    assert jaws.free and jaws.contact_points == (2, 2) and not jaws.pads_move_along_slip
    assert jaws.grip_max == 5000.0  # 2500 N per jaw at share 0.5


# -- agreement with the exact 1-D model: rigid pads, centred load --

#: Worst |MuJoCo / exact - 1| measured on K_P {10, 55, 100} x K_I {10, 140, 500}, 2 s runs,
#: 1 ms step: MNF 0.52 %, TSD 0.72 % (PI 55/500) for every scene, as the bar's crossval at
#: this step (the sampled loop's error); stop times within 1.6 ms.
AGREE_REL = 0.01
AGREE_STOP = 2e-3  # (s)


@pytest.mark.parametrize("name", SCENES)
@pytest.mark.parametrize("kind", ["pi", "mpi"])
def test_every_scene_agrees_with_the_exact_model(name, kind):
    kp, ki = gain_grid([10.0, 55.0, 100.0], [10.0, 140.0, 500.0])
    r = simulate(kind, kp, ki, duration=2.0, settings=GripperSettings(scene=name))
    e = closed_form.solve(kind, kp, ki, Plant(), 2.0)
    np.testing.assert_allclose(r.mnf, e.mnf, rtol=AGREE_REL)
    np.testing.assert_allclose(r.tsd, e.tsd, rtol=AGREE_REL)
    np.testing.assert_array_equal(np.isfinite(r.stop_time), np.isfinite(e.stop_time))
    assert np.nanmax(np.abs(r.stop_time - e.stop_time)) < AGREE_STOP
    assert not r.extras["dropped"].any() and not r.diverged.any()


# -- refusals: one line naming the description file and the entry --


def _copy_bar(tmp_path):
    for name in ("scene.xml", "gripper.xml", "scene.yaml"):
        shutil.copy(BAR_FOLDER / name, tmp_path / name)
    return tmp_path / "scene.yaml"


def _edit_yaml(path, change):
    raw = yaml.safe_load(path.read_text())
    change(raw)
    path.write_text(yaml.safe_dump(raw))


def _edit_xml(path, old, new):
    text = path.read_text()
    assert old in text, old
    path.write_text(text.replace(old, new))


def _refused(path, entry, words):
    with pytest.raises(sc.SceneError) as err:
        mm.load_model(scene=str(path))
    message = str(err.value)
    assert "\n" not in message
    assert re.match(rf"{re.escape(str(path))}: {entry}: ", message), message
    assert re.search(words, message), message


def test_missing_body_geom_actuator_and_unknown_keys_are_refused(tmp_path):
    desc = _copy_bar(tmp_path)
    original = desc.read_text()
    for change, entry, words in [
        (lambda r: r["object"].update(body="rod"), "object.body", "no body named 'rod'"),
        (
            lambda r: r["pads"][1].update(geom="pad_middle"),
            "pads.1.geom|pads\\[1\\].geom",
            "no geom named 'pad_middle'",
        ),
        (
            lambda r: r["grip"][0].update(actuator="squeeze"),
            r"grip\[0\].actuator",
            "no actuator named 'squeeze'",
        ),
        (
            lambda r: r["pads"][0].update(pairs=["nope"]),
            r"pads\[0\].pairs\[0\]",
            "no pair named 'nope'",
        ),
        (lambda r: r.update(colour="red"), "colour", "unknown key"),
        (lambda r: r["grip"][0].update(share=0.5), "grip", "sum to 1"),
    ]:
        desc.write_text(original)
        _edit_yaml(desc, change)
        with pytest.raises(sc.SceneError) as err:
            mm.load_model(scene=str(desc))
        message = str(err.value)
        assert "\n" not in message and message.startswith(f"{desc}: "), message
        assert re.match(entry, message[len(f"{desc}: ") :]), message
        assert words in message, message


def test_pads_that_do_not_touch_at_the_keyframe_are_refused(tmp_path):
    desc = _copy_bar(tmp_path)
    # the right finger 2 mm open at the home keyframe
    _edit_xml(tmp_path / "scene.xml", 'qpos="8.4e-8 8.4e-8 0"', 'qpos="8.4e-8 -0.002 0"')
    _refused(desc, r"pads\[1\]\.geom", "does not touch 'bar' at keyframe 'home'")


def test_a_slip_direction_not_tangent_to_the_contacts_is_refused(tmp_path):
    for name in ("scene.xml", "gripper.xml", "scene.yaml"):
        shutil.copy(sc.MODELS / "jaws" / name, tmp_path / name)
    desc = tmp_path / "scene.yaml"
    # the crate's slip along world z, the jaws' normal (gravity along it too)
    _edit_yaml(desc, lambda r: r.update(slip=[0, 0, 1]))
    _edit_xml(tmp_path / "scene.xml", 'gravity="9.81 0 0"', 'gravity="0 0 9.81"')
    _refused(desc, "slip", "is not tangent to pad 'jaw_upper_pad'")
    # and with gravity left along x, the load would not be along the slip
    _edit_xml(tmp_path / "scene.xml", 'gravity="0 0 9.81"', 'gravity="9.81 0 0"')
    _refused(desc, "slip", "gravity")
    _edit_yaml(desc, lambda r: r.update(slip=[0, 0.6, 0.6]))
    _refused(desc, "slip", "expected a unit vector")


def test_an_actuator_that_cannot_squeeze_is_refused(tmp_path):
    """Negative tendon coefficients: a positive force opens the fingers."""
    desc = _copy_bar(tmp_path)
    for side in ("left", "right"):
        _edit_xml(
            tmp_path / "gripper.xml",
            f'joint="finger_{side}_slide" coef="0.5"',
            f'joint="finger_{side}_slide" coef="-0.5"',
        )
    _refused(desc, r"grip\[0\]\.actuator", "actuator 'grip' does not squeeze within its range")


def test_condim_1_contacts_are_refused(tmp_path):
    desc = _copy_bar(tmp_path)
    _edit_xml(
        tmp_path / "scene.xml",
        '<pair name="pad_right_bar" geom1="pad_right" geom2="bar" condim="3"',
        '<pair name="pad_right_bar" geom1="pad_right" geom2="bar" condim="1"',
    )
    _refused(desc, r"pads\[1\]\.pairs\[0\]", "condim 1: its contacts carry no friction")


def test_a_tendon_of_other_coefficients_is_driven_through_its_force_map(tmp_path):
    """A tendon of coefficient 1 per finger puts its force on each pad: 2 N of pad force
    per N (by hand: 1 + 1). The force map says so, and runs driven through it press the
    pads as the bar's do: the same results as the bar scene."""
    desc = _copy_bar(tmp_path)
    for side in ("left", "right"):
        _edit_xml(
            tmp_path / "gripper.xml",
            f'joint="finger_{side}_slide" coef="0.5"',
            f'joint="finger_{side}_slide" coef="1"',
        )
    index = mm.load(scene=str(desc)).index
    assert index.mapped
    np.testing.assert_allclose(index.force_map.effort_gain, [2.0], rtol=1e-12)
    assert index.force_map.offset == pytest.approx(0.0, abs=1e-12)
    assert index.grip_max == pytest.approx(10000.0)  # 5000 N of tendon force
    kp, ki = gain_grid([10.0, 100.0], [30.0, 500.0])
    for kind in ("pi", "mpi"):
        ref = simulate(kind, kp, ki, duration=1.0)
        got = simulate(kind, kp, ki, duration=1.0, settings=GripperSettings(scene=str(desc)))
        np.testing.assert_allclose(got.mnf, ref.mnf, rtol=1e-12, err_msg=kind)
        np.testing.assert_allclose(got.tsd, ref.tsd, rtol=1e-12, err_msg=kind)
        np.testing.assert_array_equal(got.stop_time, ref.stop_time, err_msg=kind)


def test_joint_friction_that_takes_the_squeeze_is_refused(tmp_path):
    """frictionloss on the finger slides holds part of the actuator's force: the pads
    press less than the balance says, and the load check names the joints."""
    desc = _copy_bar(tmp_path)
    _edit_xml(
        tmp_path / "gripper.xml",
        '<joint type="slide" range="-0.01 0.014" damping="0" armature="0"/>',
        '<joint type="slide" range="-0.01 0.014" damping="0" armature="0" frictionloss="2"/>',
    )
    _refused(desc, "grip", "'finger_left_slide', 'finger_right_slide' have frictionloss")


# -- a renamed copy gives the same results --


def _renamed_copy(tmp_path):
    """The bar scene with every identifier (elements, classes, files) renamed."""
    texts = {n: (BAR_FOLDER / n).read_text() for n in ("scene.xml", "gripper.xml")}
    names = set()
    for text in texts.values():
        names |= set(re.findall(r'\b(?:name|class|childclass)="([^"]+)"', text))
    mapping = {n: f"q{i}_{n[::-1]}" for i, n in enumerate(sorted(names))}
    attrs = (
        "name",
        "class",
        "childclass",
        "joint",
        "geom1",
        "geom2",
        "body",
        "tendon",
        "actuator",
        "target",
        "material",
        "texture",
        "site",
    )

    def rename(match):
        return f'{match.group(1)}="{" ".join(mapping.get(t, t) for t in match.group(2).split())}"'

    pattern = re.compile(rf'\b({"|".join(attrs)})="([^"]*)"')
    hand = pattern.sub(rename, texts["gripper.xml"])
    world = pattern.sub(rename, texts["scene.xml"]).replace('file="gripper.xml"', 'file="hand.xml"')
    (tmp_path / "hand.xml").write_text(hand)
    (tmp_path / "world.xml").write_text(world)
    raw = yaml.safe_load((BAR_FOLDER / "scene.yaml").read_text())
    raw.update(
        name="renamed",
        model="world.xml",
        keyframe=mapping[raw["keyframe"]],
        cameras=[mapping[c] for c in raw["cameras"]],
        mark_site=mapping[raw["mark_site"]],
    )
    raw["object"] = {k: mapping[v] for k, v in raw["object"].items()}
    raw["pads"] = [
        {"geom": mapping[p["geom"]], "pairs": [mapping[q] for q in p["pairs"]]} for p in raw["pads"]
    ]
    raw["grip"] = [{**g, "actuator": mapping[g["actuator"]]} for g in raw["grip"]]
    path = tmp_path / "world.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path, mapping


def test_a_renamed_copy_of_the_bar_scene_gives_the_same_results(tmp_path):
    path, mapping = _renamed_copy(tmp_path)
    model = mm.load_model(scene=str(path))
    assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "bar") < 0  # renamed indeed
    kp, ki = gain_grid([10.0, 100.0], [30.0, 500.0])
    for kind in ("pi", "mpi"):
        ref = simulate(kind, kp, ki, Plant(tau=0.05), duration=1.0)
        got = simulate(
            kind, kp, ki, Plant(tau=0.05), duration=1.0, settings=GripperSettings(scene=str(path))
        )
        for field in ("mnf", "tsd", "stop_time"):
            np.testing.assert_array_equal(getattr(got, field), getattr(ref, field), field)
        np.testing.assert_array_equal(got.extras["mnf_contact"], ref.extras["mnf_contact"])
    # its MJCF path finds the description beside it
    assert sc.resolve(tmp_path / "world.xml").name == "renamed"


# -- your own loop: the mjcb adapter --


@pytest.mark.parametrize("name", ["bar", "jaws"])
@pytest.mark.parametrize("kind, kp, ki", [("pi", 10.0, 30.0), ("mpi", 20.0, 30.0)])
def test_mjcb_callbacks_give_the_loops_results(name, kind, kp, ki):
    """Plain mj_step with the callbacks installed against slipmj's own loop on the same
    scene: the same operations in the same order, so the same numbers (to 1e-12)."""
    settings = GripperSettings(scene=name)
    cb = ControlCallbacks(
        PIController([kp], [ki], monotonic=kind == "mpi"), Plant(), duration=1.0, settings=settings
    )
    with cb.installed():
        for _ in range(1000):
            mujoco.mj_step(cb.model, cb.data)
    got = cb.metrics()
    ref = simulate_single(kind, kp, ki, Plant(), 1.0, settings=settings, end_early=False)
    assert got["time"] == pytest.approx(1.0) and cb.k == 1000
    assert got["mnf"] == pytest.approx(float(ref.mnf[0]), rel=1e-12)
    assert got["tsd"] == pytest.approx(float(ref.tsd[0]), rel=1e-12)
    assert got["stop_time"] == pytest.approx(float(ref.stop_time[0]), abs=1e-9)


# -- scenes against the bar: where the physics are the same, the numbers are --

#: Measured on K_P {10, 55, 100} x K_I {10, 140, 500}, 2 s: capsule and cylinder bars equal
#: the box bar to 1e-14 (the pad contacts are the same points); the free crate in the jaws
#: within 8.2e-7 (MNF) and 3.5e-6 (TSD) of it, the same stop times.
VS_BAR = {"bar-capsule": 1e-12, "bar-cylinder": 1e-12, "jaws": 1e-5}


@pytest.mark.parametrize("kind", ["pi", "mpi"])
def test_scenes_agree_with_the_bar_where_their_physics_are_the_same(kind):
    kp, ki = gain_grid([10.0, 55.0, 100.0], [10.0, 140.0, 500.0])
    ref = simulate(kind, kp, ki, duration=1.0)
    for name, rel in VS_BAR.items():
        r = simulate(kind, kp, ki, duration=1.0, settings=GripperSettings(scene=name))
        np.testing.assert_allclose(r.mnf, ref.mnf, rtol=rel, err_msg=name)
        np.testing.assert_allclose(r.tsd, ref.tsd, rtol=rel, err_msg=name)
        np.testing.assert_array_equal(r.stop_time, ref.stop_time, err_msg=name)


# -- choosing a scene: experiment files and the command line --


def test_experiment_files_take_scene_and_gripper_keys_into_the_chunk_keys(tmp_path):
    from slipmj.errors import ConfigError
    from slipmj.experiments import runner, schema
    from slipmj.experiments.plan import RunPlan

    base = {
        "name": "s",
        "backend": "mujoco",
        "controller": "pi",
        "duration": 0.01,
        "sweep": {"kp": [10.0], "ki": [30.0]},
    }
    plain = schema.from_mapping(base)
    jaws = schema.from_mapping({**base, "scene": "jaws"})
    light = schema.from_mapping({**base, "gripper": {"finger_mass": 0.01}})
    assert RunPlan.of(plain).gripper is None
    assert RunPlan.of(jaws).gripper.scene == "jaws"
    assert RunPlan.of(light).gripper.finger_mass == 0.01
    keys = {e.name: runner.plan(RunPlan.of(e))[0].key for e in (plain,)}
    keys["jaws"] = runner.plan(RunPlan.of(jaws))[0].key
    keys["light"] = runner.plan(RunPlan.of(light))[0].key
    assert len(set(keys.values())) == 3
    for bad, key in [
        ({**base, "backend": "1d", "scene": "jaws"}, "scene"),
        ({**base, "gripper": {"finger_mas": 0.01}}, "gripper.finger_mas"),
        ({**base, "scene": "nowhere"}, "scene"),
    ]:
        with pytest.raises(ConfigError) as err:
            _ = RunPlan.of(schema.from_mapping(bad)).gripper
        assert f": {key}" in str(err.value) and "\n" not in str(err.value)


def test_command_line_lists_and_takes_scenes(capsys):
    import json

    from slipmj.cli import main

    assert main(["scenes"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert [line.split()[0] for line in lines] == list(sc.shipped())
    assert (
        main(
            [
                "simulate",
                "--backend",
                "mujoco",
                "--scene",
                "jaws",
                "--controller",
                "mpi",
                "--kp",
                "20",
                "--ki",
                "30",
                "--duration",
                "0.5",
                "--json",
            ]
        )
        == 0
    )
    out = json.loads(capsys.readouterr().out)
    assert out["gripper"]["scene"] == "jaws"
    assert out["tsd"] == pytest.approx(0.119332, rel=1e-4)  # the exact model's 0.119332 m
    assert main(["simulate", "--backend", "mujoco", "--scene", "nowhere"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "nowhere: no such scene description" in err


def test_the_worked_example_of_the_docs_runs_as_printed(tmp_path):
    """docs/scenes.md's lab gripper: its scene.xml and scene.yaml as printed there, with
    the gripper file from tests/gripper/data."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    doc = (root / "docs" / "scenes.md").read_text()
    blocks = re.findall(r"\n((?:    .*\n|\n)+)", doc)

    def printed(marker):
        block = next(b for b in blocks if marker in b)
        return "\n".join(line[4:] for line in block.splitlines()) + "\n"

    (tmp_path / "scene.xml").write_text(printed('<mujoco model="lab scene">'))
    (tmp_path / "scene.yaml").write_text(printed("name: lab-cup"))
    shutil.copy(Path(__file__).parent / "data" / "lab_gripper.xml", tmp_path / "gripper.xml")
    settings = GripperSettings(scene=str(tmp_path / "scene.yaml"))
    index = mm.load(settings=settings).index
    assert index.usable_slip == pytest.approx(0.19)  # the cup's top 0.2 m, the pads' 0.01 m
    mpi = simulate("mpi", 20.0, 30.0, duration=1.0, settings=settings)
    exact = closed_form.solve("mpi", 20.0, 30.0, Plant(), 1.0)
    assert mpi.tsd[0] == pytest.approx(exact.tsd[0], rel=1e-3)
    assert mpi.stop_time[0] == pytest.approx(exact.stop_time[0], abs=2e-3)
    pi = simulate("pi", 10.0, 30.0, duration=1.0, settings=settings)
    assert pi.extras["dropped"][0]  # it needs 0.48 m of slip


@pytest.mark.parametrize("name", sorted(sc.shipped()))
def test_each_scenes_solvers_are_its_descriptions_and_its_mjcf_holds_the_default(name):
    """A scene's contact solvers are written once, in its description (the capsule and
    cylinder take the bar's and say so in their digest's files); load_model writes the
    chosen one, and the MJCF's own <option> is the noslip row, so that MuJoCo alone opens
    it as slipmj runs it by default."""
    scene = sc.resolve(name)
    solvers = scene.description.solvers
    if "solvers" not in scene.description.model_fields_set:
        assert solvers == sc.bar_solvers()
        assert sc.resolve("bar").path in scene.model_files()
    raw = mujoco.MjModel.from_xml_path(str(scene.model_path))
    assert raw.opt.impratio == solvers["noslip"].impratio
    assert raw.opt.noslip_iterations == solvers["noslip"].noslip_iterations
    if solvers["noslip"].noslip_tolerance is not None:
        assert raw.opt.noslip_tolerance == solvers["noslip"].noslip_tolerance
    for contact, solver in solvers.items():
        step = 2.5e-4 if contact.startswith("soft") else None  # a soft pad's step (rung L1's)
        built = mm.load_model(settings=GripperSettings(scene=name, contact=contact, timestep=step))
        assert built.opt.impratio == solver.impratio, contact
        assert built.opt.noslip_iterations == solver.noslip_iterations, contact
