"""What a snapshot and a clip tell a reader: the slip the commands print, glyphs that
stand out and are keyed, contacts visible at t = 0, a clip that shows the grasp."""

import os

import numpy as np
import pytest
from PIL import Image

from slipmj.core.plant import Plant
from slipmj.gripper import render

pytestmark = pytest.mark.skipif(
    os.environ.get("MUJOCO_GL") in (None, "disable"), reason="no headless OpenGL library"
)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """MPI K_P = 20, K_I = 30: stops at 0.24 s after 119.3 mm; 1 s, closeup and side."""
    out = tmp_path_factory.mktemp("pictures")
    result = render.render_run(
        "mpi",
        20.0,
        30.0,
        Plant(),
        1.0,
        out / "snaps",
        cameras=["side", "closeup"],
        width=320,
        height=240,
        video=out / "clip.gif",
        fps=10.0,
    )
    return out, result


def test_the_overlay_slip_is_the_tsd_the_command_prints(run):
    """`slipmj render` prints TSD to 4 digits (0.1193 m); the end picture says
    slip 119.3 mm: the trapezoid slip, not MuJoCo's Euler slip 0.5 v0 dt shorter."""
    out, result = run
    tsd = float(result.result.tsd[0])
    euler = float(result.result.extras["tsd_euler"][0])
    assert f"{1000 * tsd:.1f}" != f"{1000 * euler:.1f}", "the two differ at the shown digits"
    with Image.open(out / "snaps" / "end_closeup.png") as image:
        caption = image.text["Caption"]
    shown = float(caption.split("slip ")[1].split(" mm")[0])
    assert f"{shown:.1f}" == f"{1000 * tsd:.1f}", (caption, tsd)
    assert f"{shown / 1000:.4g}" == f"{tsd:.4g}"
    with Image.open(out / "snaps" / "start_closeup.png") as image:
        assert "slip 0.0 mm" in image.text["Caption"]


def _contact_pixels(time: float, camera="closeup"):
    """Pixels the contact display (points and arrows) changes at ``time``, and the
    picture: MPI K_P = 20, K_I = 30."""
    import mujoco

    from slipmj.gripper import model as mm
    from slipmj.gripper.simulate import simulate_single

    r = simulate_single("mpi", 20.0, 30.0, Plant(), 0.5, record=True)
    rec = render.Recording(
        t=r.t,
        qpos=r.extras["qpos"],
        slip=r.slip[0],
        normal_force=r.normal_force[0],
        stop_time=float(r.stop_time[0]),
        mark_site=mm.BAR_MARK_SITE,
        velocity=r.velocity[0],
    )
    painter = render.Painter(mm.load(), rec, 320, 240)
    try:
        shown = painter.render(time, camera).astype(float)
        for flag in (mujoco.mjtVisFlag.mjVIS_CONTACTPOINT, mujoco.mjtVisFlag.mjVIS_CONTACTFORCE):
            painter.option.flags[flag] = False
        hidden = painter.render(time, camera).astype(float)
    finally:
        painter.close()
    return np.abs(shown - hidden).max(axis=2) > 30, shown, hidden


def test_contacts_show_at_t0_in_colours_that_stand_out():
    """At t = 0 the contact display is drawn (0.48 % of the pixels measured at 0.3 s,
    tests/gripper/test_render.py), and its hue differs from what it covers: the
    chromaticity (r, g, b) / (r + g + b) moves by more than 0.1 (measured: 0.14 for the
    magenta arrows and green discs, 0.03 for MuJoCo's default pale yellow on the beige
    bar, whose brightness alone differs)."""
    changed, shown, hidden = _contact_pixels(0.0)
    assert changed.mean() > 0.0025, f"contact display changes {changed.mean():.2%} at t = 0"

    def chroma(x):
        return x / np.maximum(x.sum(axis=1, keepdims=True), 1.0)

    moved = np.linalg.norm(chroma(shown[changed]) - chroma(hidden[changed]), axis=1)
    assert np.median(moved) > 0.1, np.median(moved)


def test_the_marks_are_drawn_off_the_contacts():
    """The body's dark mark (the scene's site) sits on the contacts' height; it and the
    red marker are drawn MARK_OFFSET along the slip, clear of the pads' contacts by more
    than the mark's and the pads' half-heights (4 mm, 15 mm)."""
    from slipmj.gripper import model as mm
    from slipmj.gripper.simulate import simulate_single

    r = simulate_single("mpi", 20.0, 30.0, Plant(), 0.3, record=True)
    rec = render.Recording(
        t=r.t,
        qpos=r.extras["qpos"],
        slip=r.slip[0],
        normal_force=r.normal_force[0],
        stop_time=float(r.stop_time[0]),
        mark_site=mm.BAR_MARK_SITE,
        velocity=r.velocity[0],
    )
    painter = render.Painter(mm.load(), rec, 160, 120)
    try:
        painter.render(0.0, "closeup")
        contacts = np.array([painter.data.contact[i].pos for i in range(painter.data.ncon)])
        site = painter.data.site_xpos[painter.mark]
        assert len(contacts) >= 2
        assert np.allclose(contacts[:, 2], site[2], atol=1e-3), "the site: contacts' height"
        scene = painter.renderer.scene
        added = [scene.geoms[k] for k in range(scene.ngeom)]
        marks = [render.MARKER_RGBA, render.BODY_MARK_RGBA]
        drawn = [g.pos.copy() for g in added if tuple(np.round(g.rgba, 3)) in marks]
        assert len(drawn) == 5, "the red frame's four rods and the body's mark"
        for pos in drawn:
            assert site[2] - pos[2] == pytest.approx(render.MARK_OFFSET, abs=1e-6)  # float32
            assert np.min(np.abs(contacts[:, 2] - pos[2])) > 0.004 + 0.015
        assert painter.model.site_rgba[painter.mark, 3] == 0, "the site itself is hidden"
    finally:
        painter.close()


def test_every_picture_carries_a_key(run):
    """Each picture's key (its PNG's Key text, and a swatch per entry in the band below
    the picture) is the scene's (tests/gripper/test_render_slip.py checks its colours)."""
    out, _ = run
    for name in ("start_side.png", "stop_closeup.png"):
        with Image.open(out / "snaps" / name) as image:
            frame = np.asarray(image.convert("RGB")).astype(float)
            key = image.text["Key"]
        assert "pads" in key and "red frame" in key and "ticks: ruler on the bar" in key
        band = frame[int(0.8 * frame.shape[0]) :].reshape(-1, 3)
        for rgb in [(217, 0, 217), (0, 217, 51), render._rgb255(render.MARKER_RGBA)]:
            assert (np.linalg.norm(band - rgb, axis=1) < 12).any(), (name, rgb)


def test_the_clip_is_the_closeup_and_sped_up_at_rest(run):
    out, result = run
    stop = float(result.result.stop_time[0])  # 0.24 s: real time to 0.74 s, 8 frames
    real = int(np.floor((stop + render.CLIP_HOLD) * 10 + 1e-9)) + 1
    with Image.open(out / "clip.gif") as clip:
        assert clip.n_frames == result.clip_frames == real + 1  # + the end, at 1 s
        clip.seek(0)
        first = np.asarray(clip.convert("RGB"), dtype=float)
    # the first frame is the closeup at t = 0, not the side view (away from the captions)
    parts = {}
    for camera in ("closeup", "side"):
        with Image.open(out / "snaps" / f"start_{camera}.png") as image:
            parts[camera] = np.asarray(image.convert("RGB"), dtype=float)
    rows = slice(60, 180)
    cols = slice(160, 320)
    diff = {c: np.abs(first[rows, cols] - p[rows, cols]).mean() for c, p in parts.items()}
    assert diff["closeup"] < diff["side"] / 3, diff


def test_clip_times_slow_while_moving_fast_at_rest():
    t = np.linspace(0.0, 10.0, 10001)
    rec = render.Recording(
        t=t,
        qpos=np.zeros((t.size, 1)),
        slip=np.minimum(t, 0.9),
        normal_force=np.ones(t.size),
        stop_time=0.9,
        mark_site="m",
    )
    times = render.clip_times(rec, 30.0, 10.0)
    real = [x for x, fast in times if not fast]
    fast = [x for x, fast in times if fast]
    assert real[-1] == pytest.approx(1.4, abs=1 / 30) and np.allclose(np.diff(real), 1 / 30)
    assert np.allclose(np.diff(fast)[:-1], 10 / 30) and fast[-1] == 10.0
    assert len(times) == 43 + int(np.ceil((10.0 - real[-1]) / (10 / 30)))
    # a run that never stops: settled once within 0.5 % of its last slip
    creep = render.Recording(
        t=t,
        qpos=np.zeros((t.size, 1)),
        slip=1 - np.exp(-t),
        normal_force=np.ones(t.size),
        stop_time=float("nan"),
        mark_site="m",
    )
    expected = -np.log(1 - 0.995 * (1 - np.exp(-10.0)))  # slip = 0.995 of the end's
    assert render.settled_at(creep) == pytest.approx(expected, abs=2e-3)
