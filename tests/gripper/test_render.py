"""Offscreen snapshots and clips of a MuJoCo run (skipped where no GL context exists)."""

import json
import os
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from slipmj.cli import main
from slipmj.core.plant import Plant
from slipmj.gripper import gl

pytestmark = pytest.mark.skipif(
    os.environ.get("MUJOCO_GL") in (None, "disable"), reason="no headless OpenGL library"
)


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    """PI K_P = 10, K_I = 30: slips 0.48 m and stops at 0.91 s; 2 s rendered."""
    from slipmj.gripper.render import render_run

    out = tmp_path_factory.mktemp("render")
    result = render_run(
        "pi",
        10.0,
        30.0,
        Plant(),
        2.0,
        out / "snapshots",
        width=320,
        height=240,
        video=out / "clip.gif",
        fps=10.0,
    )
    return out, result


def load(path):
    return np.asarray(Image.open(path).convert("RGB"), dtype=float)


def test_snapshots_at_the_moments_that_matter(rendered):
    out, result = rendered
    names = sorted(p.name for p in result.snapshots)
    expected = sorted(
        f"{m}_{c}.png"
        for m in ("start", "peak_force", "stop", "end")
        for c in ("side", "front", "closeup")
    )
    assert names == expected


def test_images_have_the_size_asked_for_and_are_not_blank(rendered):
    out, result = rendered
    for path in result.snapshots:
        image = load(path)
        assert image.shape == (240, 320, 3)
        assert image.std() > 10.0, f"{path.name} is (nearly) uniform"


def test_the_slip_shows_between_start_and_end(rendered):
    """The bar moved 0.48 m: the pictures at t = 0 and at the end differ visibly."""
    out, result = rendered
    start, end = (load(out / "snapshots" / f"{m}_side.png") for m in ("start", "end"))
    changed = np.abs(start - end).max(axis=2) > 30
    assert changed.mean() > 0.005, f"only {changed.mean():.4%} of the pixels changed"
    assert result.result.tsd[0] == pytest.approx(0.4807, rel=2e-3)


def test_clip_has_one_frame_per_period_while_it_moves(rendered):
    """2 s at 10 fps: a frame at t = 0 and one every 0.1 s until 0.5 s after the stop
    (0.91 s): 15 frames to t = 1.4 s; then 10 times faster, so one more frame, at 2 s."""
    out, result = rendered
    stop = float(result.result.stop_time[0])
    real = int(np.floor((stop + 0.5) * 10 + 1e-9)) + 1
    assert real == 15
    with Image.open(out / "clip.gif") as clip:
        assert clip.n_frames == result.clip_frames == real + 1
        assert clip.size == (320, 240)


def test_cli_writes_an_mp4(tmp_path, capsys):
    pytest.importorskip("imageio_ffmpeg")
    import imageio.v2 as imageio

    video = tmp_path / "run.mp4"
    code = main(
        [
            "render",
            "--controller",
            "mpi",
            "--kp",
            "20",
            "--ki",
            "30",
            "--duration",
            "0.5",
            "--out",
            str(tmp_path / "snaps"),
            "--camera",
            "side",
            "--width",
            "160",
            "--height",
            "120",
            "--video",
            str(video),
            "--fps",
            "20",
            "--json",
        ]
    )
    assert code == 0
    report = json.loads(capsys.readouterr().out)
    # MPI 20/30 holds K_P v0 from t = 0: its peak force is its start, one picture
    assert report["video_frames"] == 11 and len(report["snapshots"]) == 3
    reader = imageio.get_reader(str(video))
    assert reader.count_frames() == 11
    assert reader.get_data(0).shape == (120, 160, 3)


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["--video", "x.avi"], "argument --video: expected a .mp4 or .gif"),
        (["--camera", "top"], "camera 'top' is not in the scene"),
        (["--mass", "-1"], "argument --mass: expected a value > 0 kg"),
    ],
)
def test_bad_render_arguments(tmp_path, capsys, argv, fragment):
    assert main(["render", "--duration", "0.05", "--out", str(tmp_path), *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and fragment in err


def test_no_gl_is_a_clear_error(monkeypatch):
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    monkeypatch.setattr(gl, "gl_library_works", lambda name, timeout=60.0: False)
    monkeypatch.delitem(sys.modules, "mujoco")
    with pytest.raises(gl.GLUnavailable, match="libegl1 and libgl1-mesa-dri"):
        gl.select_gl_library()


# -- the close-up, MuJoCo's contact display, the frame beside the series ------------------


def _grasp_fraction(camera: str, width=480, height=360) -> float:
    """Share of the frame's pixels that show the pads, fingers or bar (segmentation)."""
    import mujoco

    from slipmj.gripper import model as mm

    model = mm.load_model()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    option = mujoco.MjvOption()
    option.geomgroup[3] = True  # the pads are collision geoms
    with mujoco.Renderer(model, height, width) as r:
        r.enable_segmentation_rendering()
        r.update_scene(data, camera=camera, scene_option=option)
        ids = r.render()[..., 0]
    grasp = [
        model.geom(n).id
        for n in (
            "pad_left",
            "pad_right",
            "bar",
            "bar_visual",
            "palm_visual",
            "finger_left_visual",
            "finger_right_visual",
        )
    ]
    return float(np.isin(ids, grasp).mean())


def test_the_closeup_is_filled_by_pads_and_bar():
    """The side camera shows the grasp and the bar below it (the grasp a readable part of
    the frame, tests/gripper/test_render_slip.py measures its width); the close-up is
    mostly grasp."""
    assert 0.03 < _grasp_fraction("side") < 0.3
    assert _grasp_fraction("closeup") > 0.4


def _painter(result, camera_size=(160, 120)):
    from slipmj.gripper import model as mm
    from slipmj.gripper.render import Painter, Recording

    rec = Recording(
        t=result.t,
        qpos=result.extras["qpos"],
        slip=result.slip[0],
        normal_force=result.normal_force[0],
        stop_time=float(result.stop_time[0]),
        mark_site=mm.BAR_MARK_SITE,
        velocity=result.velocity[0],
    )
    return Painter(mm.load(), rec, *camera_size)


def test_contact_forces_drawn_are_the_applied_grip(rendered):
    """The contacts the pictures draw carry the recorded normal force f_n in total (the
    friction convention: f_n / 2 per pad), at the start, the peak and the end."""
    out, rendered_run = rendered
    result = rendered_run.result
    painter = _painter(result)
    try:
        for i in (0, int(np.argmax(result.normal_force[0])), result.t.size - 1):
            forces = painter.contact_forces(i)
            assert forces.shape[0] >= 2, "both pads touch the bar"
            assert forces[:, 0].sum() == pytest.approx(result.normal_force[0, i], rel=0.01)
    finally:
        painter.close()


def test_contact_points_and_forces_are_drawn(rendered):
    import mujoco

    out, rendered_run = rendered
    painter = _painter(rendered_run.result, (320, 240))
    try:
        shown = painter.render(0.3, "closeup").astype(float)
        for flag in (mujoco.mjtVisFlag.mjVIS_CONTACTPOINT, mujoco.mjtVisFlag.mjVIS_CONTACTFORCE):
            painter.option.flags[flag] = False
        hidden = painter.render(0.3, "closeup").astype(float)
    finally:
        painter.close()
    changed = np.abs(shown - hidden).max(axis=2) > 30
    # two contacts (one per sphere pad), each a disc and an arrow: measured 0.48 %
    assert changed.mean() > 0.0025, f"contact display changes {changed.mean():.2%} of the pixels"


def test_run_writes_snapshots_without_mujoco_gl(tmp_path):
    """``slipmj run`` on the MuJoCo backend imports mujoco for the sweep; the GL library
    must be chosen before that, with nothing set by the user."""
    import subprocess

    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM")}
    out = tmp_path / "run"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "slipmj",
            "run",
            "experiments/fig03_pi_kp.yaml",
            "--quiet",
            "--out",
            str(out),
            "--set",
            "backend=mujoco",
            "--set",
            "duration=0.5",
            "--set",
            "sweep.kp=[10]",
        ],
        cwd=Path(__file__).resolve().parents[2],
        env=env,
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr
    assert "warning" not in proc.stderr, proc.stderr
    names = sorted(p.name for p in (out / "snapshots").glob("*.png"))
    assert names == [
        f"pi_kp10_ki30_{m}_closeup{s}.png"
        for m in ("end", "peak_force", "start")
        for s in ("", "_series")
    ]  # fig03's file asks for the series beside


def test_the_jaws_scene_renders_through_its_description(tmp_path):
    """The second gripper: the description's cameras and mark site, a free box slipping
    along world x."""
    from slipmj.gripper.render import render_run
    from slipmj.gripper.settings import GripperSettings

    out = render_run(
        "mpi",
        20.0,
        30.0,
        Plant(),
        0.5,
        tmp_path,
        width=160,
        height=120,
        settings=GripperSettings(scene="jaws"),
    )
    names = sorted(p.name for p in out.snapshots)
    # MPI 20/30: its force peaks at t = 0, so the start is the peak force's picture
    assert names == sorted(
        f"{m}_{c}.png" for m in ("start", "stop", "end") for c in ("side", "closeup")
    )
    assert all(load(p).std() > 10.0 for p in out.snapshots)  # not blank
    assert out.result.tsd[0] == pytest.approx(0.119332, rel=1e-4)
