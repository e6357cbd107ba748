"""A stored chunk is reused only for the inputs that made it: its key hashes every file
the model was compiled from (description, MJCF, includes in subfolders, assets), the
step it was stepped at and every gripper setting; a part edited by hand is recognised by
its content digest (tests/experiments/test_run_folder.py) and computed again."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import pytest
import yaml

from slipmj.experiments import chunks, runner, schema
from slipmj.experiments.plan import RunPlan
from slipmj.gripper import scene as sc

BAR = Path(str(sc.MODELS)) / "gripper"


@pytest.fixture
def user_scene(tmp_path) -> Path:
    (tmp_path / "sub").mkdir()
    shutil.copy(BAR / "gripper.xml", tmp_path / "sub" / "gripper.xml")
    xml = (BAR / "scene.xml").read_text().replace('file="gripper.xml"', 'file="sub/gripper.xml"')
    (tmp_path / "scene.xml").write_text(xml)
    (tmp_path / "scene.yaml").write_text(
        (BAR / "scene.yaml").read_text().replace("name: bar", "name: mybar")
    )
    return tmp_path / "scene.yaml"


def experiment(tmp_path: Path, **extra) -> schema.Experiment:
    raw = {
        "name": "keys",
        "backend": "mujoco",
        "controller": "mpi",
        "duration": 0.05,
        "sweep": {"kp": [20.0], "ki": [30.0]},
        "scene": "scene.yaml",
        **extra,
    }
    path = tmp_path / "exp.yaml"
    path.write_text(yaml.safe_dump(raw))
    return schema.load(path)


def keys(exp) -> list[str]:
    return [c.key for c in chunks.plan(RunPlan.of(exp))]


def test_an_edited_include_in_a_subfolder_gives_new_keys_and_a_new_result(tmp_path, user_scene):
    """The reviewer's case: a scene that includes sub/gripper.xml, edited after a run, was
    silently reused. Now the rerun computes the chunk again."""
    out = tmp_path / "run"
    exp = experiment(tmp_path)
    first = runner.run_experiment(exp, out, figures=False)
    assert (first.computed, first.reused) == (1, 0)
    again = runner.run_experiment(experiment(tmp_path), out, figures=False)
    assert (again.computed, again.reused) == (0, 1)
    sub = user_scene.parent / "sub" / "gripper.xml"
    sub.write_text(sub.read_text() + "<!-- edited -->\n")
    edited = runner.run_experiment(experiment(tmp_path), out, figures=False)
    assert (edited.computed, edited.reused) == (1, 0)


@pytest.mark.parametrize(
    "edit",
    [
        lambda d: (d / "scene.yaml").write_text((d / "scene.yaml").read_text() + "\n# edited\n"),
        lambda d: (d / "scene.xml").write_text((d / "scene.xml").read_text() + "\n"),
        lambda d: (d / "sub" / "gripper.xml").write_text(
            (d / "sub" / "gripper.xml").read_text() + "\n"
        ),
    ],
    ids=["description", "main MJCF", "include in sub/"],
)
def test_every_file_of_the_scene_is_in_the_key(tmp_path, user_scene, edit):
    before = keys(experiment(tmp_path))
    edit(user_scene.parent)
    assert set(before).isdisjoint(keys(experiment(tmp_path)))


def test_an_asset_file_is_in_the_key(tmp_path, user_scene):
    """A mesh the model names (it need not be used by a pad): its bytes are hashed."""
    mesh = user_scene.parent / "sub" / "deco.obj"
    mesh.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n")
    xml = user_scene.parent / "scene.xml"
    xml.write_text(
        xml.read_text().replace("<asset>", '<asset><mesh name="deco" file="sub/deco.obj"/>')
    )
    before = keys(experiment(tmp_path))
    mesh.write_text(mesh.read_text().replace("v 1 0 0", "v 2 0 0"))
    assert set(before).isdisjoint(keys(experiment(tmp_path)))


def test_the_step_and_every_gripper_setting_are_in_the_key(tmp_path, user_scene):
    base = keys(experiment(tmp_path))
    assert set(base).isdisjoint(keys(experiment(tmp_path, dt=5e-4)))
    assert set(base).isdisjoint(keys(experiment(tmp_path, gripper={"finger_mass": 0.04})))
    # the scene's own step written out gives the same key: the key holds the step used
    assert base == keys(experiment(tmp_path, dt=1e-3))


def test_a_module_the_user_s_controller_imports_is_in_the_key(tmp_path, monkeypatch):
    """A controller whose gain factor lives in a helper module beside it: editing the
    helper makes new keys (it once kept the old chunk's answer), editing nothing keeps
    them; numpy, imported too, is not the user's and not hashed."""
    pkg = tmp_path / "mine"
    pkg.mkdir()
    (pkg / "helper_for_keys.py").write_text("GAIN = 1.0\n")
    (pkg / "ctl_for_keys.py").write_text(
        "import numpy as np\nimport helper_for_keys\n\n\nclass C:\n"
        "    def __init__(self, kp, ki):\n"
        "        self.kp = np.asarray(kp, float) * helper_for_keys.GAIN\n"
        "    def reset(self, v):\n        return self.kp * v\n"
        "    def step(self, v, dt):\n        return self.kp * v\n"
    )
    monkeypatch.syspath_prepend(str(pkg))
    from slipmj.core import user_controllers

    def fresh_keys() -> list[str]:
        for name in [n for n in sys.modules if "for_keys" in n]:
            monkeypatch.delitem(sys.modules, name)  # a new process's import
        raw = {"name": "k", "controller": f"{pkg / 'ctl_for_keys.py'}:C", "duration": 0.05,
               "sweep": {"kp": [20.0], "ki": [30.0]}}  # fmt: skip
        return keys(schema.from_mapping(raw))

    first = fresh_keys()
    assert first == fresh_keys()
    cls = user_controllers.load_class(f"{pkg / 'ctl_for_keys.py'}:C")
    assert [p.name for p in user_controllers.source_files(cls)] == [
        "ctl_for_keys.py", "helper_for_keys.py"
    ]  # fmt: skip
    (pkg / "helper_for_keys.py").write_text("GAIN = 3.0\n")
    assert set(first).isdisjoint(fresh_keys())
