"""The slip made visible: a ruler on the held object whose tick in the red frame reads the
slip, a side view where the gripper is readable, a key made of the scene's own colours
and words, no picture twice, and captions and key beside the picture, not over it.

Most checks need no GL: they read the compiled scenes (the ruler's geometry, the
cameras' projection, the key's colours); the last one renders a frame."""

from __future__ import annotations

import os

import mujoco
import numpy as np
import pytest

from slipmj.core.plant import Plant
from slipmj.gripper import model as mm
from slipmj.gripper import render
from slipmj.gripper.settings import GripperSettings

SCENES = ["bar", "bar-capsule", "bar-cylinder", "jaws", "patch"]


def _posed(scene: str):
    loaded = mm.load(settings=GripperSettings(scene=scene))
    model, index = loaded.model, loaded.index
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, index.keyframe)
    mujoco.mj_forward(model, data)
    return model, index, data


@pytest.mark.parametrize(
    "slip, step, major",
    [
        (0.1193, 0.01, 0.05),
        (0.48, 0.05, 0.1),
        (0.02, 0.002, 0.01),
        (1e-4, 0.001, 0.005),
        (2.5, 0.5, 1.0),
    ],
)
def test_the_ruler_step_is_a_1_2_5_step_of_about_a_dozen_ticks(slip, step, major):
    got = render.ruler_step(slip)
    assert got == pytest.approx((step, major), rel=1e-12)
    assert 5 <= max(slip, 1e-3) / got[0] <= render.RULER_TICKS or got[0] == 0.001


@pytest.mark.parametrize("scene", ["bar", "jaws", "patch"])
def test_the_tick_in_the_red_frame_reads_the_slip(scene):
    """Tick k of the ruler is at the red frame's centre (where the mark was at t = 0)
    once the object has slipped k steps, whatever the slip direction (the bar slips
    down on a slide joint, the jaws' box along +x on a free joint)."""
    model, index, data = _posed(scene)
    site = model.site(index.scene.description.mark_site).id
    mark = data.site_xpos[site] + render.MARK_OFFSET * np.asarray(index.direction)
    ruler = render._ruler(model, data, index, mark, max_slip=0.12)
    (rod, centre, rot), *_ = render._marker_frame(data, ruler)
    frame_centre = data.xpos[ruler.body] + data.xmat[ruler.body].reshape(3, 3) @ ruler.pos[0]
    assert np.allclose(rot[:, 2], index.direction, atol=1e-12), "the frame lies across the slip"
    assert ruler.labels[0] == "0 mm" and ruler.labels[5] == "50 mm" and ruler.labels[1] == ""
    q0 = data.qpos.copy()
    for k in (0, 3, 7, 12):
        slip = k * ruler.step
        data.qpos[:] = q0
        if index.free:
            data.qpos[index.obj_qpos : index.obj_qpos + 3] += slip * np.asarray(index.direction)
        else:
            data.qpos[index.obj_qpos] += index.slide_sign * slip
        mujoco.mj_forward(model, data)
        tick = data.xpos[ruler.body] + data.xmat[ruler.body].reshape(3, 3) @ ruler.pos[k]
        assert np.allclose(tick, frame_centre, atol=1e-9), (k, tick, frame_centre)
    # and the frame's centre is the mark's place at t = 0, along the slip
    assert float((frame_centre - mark) @ index.direction) == pytest.approx(0.0, abs=1e-9)


def _pixel_width(model, data, index, camera: str, width: int = 640, height: int = 480) -> float:
    """How wide the gripper (every visible geom but the object's and the world's) is in
    ``camera``'s picture, px (a pinhole projection of its geoms' boxes)."""
    c = model.camera(camera).id
    pos, rot = data.cam_xpos[c], data.cam_xmat[c].reshape(3, 3)
    f = (height / 2) / np.tan(np.radians(model.cam_fovy[c]) / 2)
    xs = []
    for g in range(model.ngeom):
        if model.geom_bodyid[g] in (0, index.object_body) or model.geom_group[g] > 2:
            continue
        centre, half = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
        for s in np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T:
            p = rot.T @ (
                data.geom_xpos[g] + data.geom_xmat[g].reshape(3, 3) @ (centre + s * half) - pos
            )
            assert p[2] < 0, "the gripper is in front of the camera"
            xs.append(width / 2 + f * p[0] / -p[2])
    return max(xs) - min(xs)


@pytest.mark.parametrize("scene", SCENES)
def test_the_side_view_shows_the_gripper_at_a_readable_size(scene):
    """At 640 x 480 the gripper spans at least 120 px of the side view (it was some 70 px
    of the bar scene's and 25 px of the jaws', the 3 m object framed instead)."""
    model, index, data = _posed(scene)
    assert _pixel_width(model, data, index, "side") >= 120


@pytest.mark.parametrize(
    "scene, pads, thing, where",
    [("bar", ["pad_left_visual"], "bar", "height"), ("jaws", ["jaw_upper_pad"], "crate", "place")],
)
def test_the_key_is_made_of_the_scenes_own_colours_and_slip(scene, pads, thing, where):
    model, index, data = _posed(scene)
    geom = render.object_geom(model, index)
    key = dict((text, rgb) for rgb, text in render.scene_key(model, index, geom, 0.01, "side"))
    pad_rgb = {render._rgb255(render.shown_rgba(model, model.geom(p).id)) for p in pads}
    assert {rgb for text, rgb in key.items() if text == "pads"} == pad_rgb
    assert key[thing] == render._rgb255(render.shown_rgba(model, geom))
    assert f"red frame: the mark's {where} at t = 0" in key
    assert key["arrow: contact force"] == render._rgb255(model.vis.rgba.contactforce)
    assert any(t.startswith(f"ticks: ruler on the {thing} every 10 mm") for t in key)
    closeup = [t for _, t in render.scene_key(model, index, geom, 0.01, "closeup")]
    assert f"{thing} (see-through here)" in closeup


def _recording(force):
    t = np.linspace(0.0, 1.0, force.size)
    return render.Recording(t, np.zeros((t.size, 1)), t / 10, force, 0.5, "m")


def test_a_peak_force_at_the_start_is_one_picture_not_two():
    held = _recording(np.full(11, 20.0))  # MPI whose output peaks at t = 0: K_P v0 held
    assert list(held.moments()) == ["start", "stop", "end"]
    assert held.names()["start"] == "start = peak force"
    rising = _recording(np.linspace(10.0, 20.0, 11))
    assert list(rising.moments()) == ["start", "peak_force", "stop", "end"]
    assert rising.names() == {
        "start": "start",
        "peak_force": "peak force",
        "stop": "stop",
        "end": "end",
    }


@pytest.mark.skipif(
    os.environ.get("MUJOCO_GL") in (None, "disable"), reason="no headless OpenGL library"
)
def test_caption_and_key_sit_beside_the_picture_not_over_it():
    """The frame is the size asked for; the picture in it is the rendering itself,
    uncovered; the caption and key bands take under a quarter of the height, and the
    key band shows every swatch of the scene's key."""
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
    painter = render.Painter(mm.load(), rec, 640, 480)
    try:
        frame = painter.frame(0.2, "closeup", label="stop")
        picture = painter.render(0.2, "closeup")
        assert frame.shape == (480, 640, 3)
        assert painter.top + painter.bottom <= 0.25 * 480, (painter.top, painter.bottom)
        assert np.array_equal(frame[painter.top : painter.top + picture.shape[0]], picture)
        band = frame[480 - painter.bottom :].reshape(-1, 3).astype(float)
        for rgb, text in painter.key("closeup"):
            assert (np.linalg.norm(band - rgb, axis=1) < 12).any(), f"no swatch for {text!r}"
    finally:
        painter.close()


def _slipped(model, index, data, slip: float):
    """A copy of ``data`` with the object moved ``slip`` (m) along the slip."""
    out = mujoco.MjData(model)
    out.qpos[:] = data.qpos
    if index.free:
        out.qpos[index.obj_qpos : index.obj_qpos + 3] += slip * np.asarray(index.direction)
    else:
        out.qpos[index.obj_qpos] += index.slide_sign * slip
    mujoco.mj_forward(model, out)
    return out


@pytest.mark.parametrize("scene", SCENES)
@pytest.mark.parametrize("size", [(640, 377), (320, 160)])
def test_the_ruler_labels_never_overlap(scene, size):
    """In every camera, at the start and 0.12 m of slip later, the labels a camera keeps
    (every n-th, :func:`render.label_stride`) lie at least LABEL_GAP_PX apart in its
    picture, the 0 tick keeps its label, and a stride is only taken where the labels
    would overlap without it (the jaws' oblique side view put "50 mm" over "0 mm")."""
    model, index, data = _posed(scene)
    site = model.site(index.scene.description.mark_site).id
    mark = data.site_xpos[site] + render.MARK_OFFSET * np.asarray(index.direction)
    ruler = render._ruler(model, data, index, mark, max_slip=0.12)
    poses = [data, _slipped(model, index, data, 0.12)]
    strides = {}
    for camera in [model.camera(i).name for i in range(model.ncam)]:
        c = model.camera(camera).id
        stride = render.label_stride(model, poses, ruler, index, mark, c, size)
        strides[camera] = stride

        def gap(pose, n, c=c):  # the least distance between two kept labels' boxes (px)
            shown = render.shown_labels(model, pose, ruler, index, mark, c, size, n)
            boxes = [b for _, b in shown]
            return min(
                (
                    max(b[0] - a[1], a[0] - b[1], b[2] - a[3], a[2] - b[3])
                    for i, a in enumerate(boxes)
                    for b in boxes[i + 1 :]
                ),
                default=np.inf,
            )

        assert all(gap(pose, stride) >= render.LABEL_GAP_PX for pose in poses), camera
        if stride > 1:  # the next smaller stride would have put two labels together
            smaller = render.LABEL_STRIDES[render.LABEL_STRIDES.index(stride) - 1]
            assert any(gap(pose, smaller) < render.LABEL_GAP_PX for pose in poses), camera
        start = [t for t, _ in render.shown_labels(model, data, ruler, index, mark, c, size, 1)]
        kept = [t for t, _ in render.shown_labels(model, data, ruler, index, mark, c, size, stride)]
        assert ("0 mm" in kept) == ("0 mm" in start), camera
    if scene == "jaws" and size == (640, 377):
        assert strides["side"] > 1, strides


def test_a_camera_s_pixels_are_where_mujoco_projects():
    """:func:`render.pixel_of` against MuJoCo's own projection: ``mjv_*`` has none, so
    against the pinhole of the camera's frame computed from its position and the point
    it looks at (a targetbody camera looks at its body: that body lands at the centre)."""
    model, index, data = _posed("jaws")
    c = model.camera("side").id
    target = data.xpos[model.cam_targetbodyid[c]]
    assert render.pixel_of(model, data, c, target, 640, 480) == pytest.approx([320, 240], abs=1e-6)
    behind = data.cam_xpos[c] + data.cam_xmat[c].reshape(3, 3)[:, 2]  # along +z: behind
    assert render.pixel_of(model, data, c, behind, 640, 480) is None


@pytest.mark.skipif(
    os.environ.get("MUJOCO_GL") in (None, "disable"), reason="no headless OpenGL library"
)
def test_the_label_box_holds_what_mujoco_draws():
    """Each ruler label, rendered alone (the picture with it against the picture without
    it), lies inside :func:`render.label_box` at its tick's projected pixel, and fills
    most of it (the box is the measured one, not a wide guess)."""
    import dataclasses

    from slipmj.gripper.simulate import simulate_single

    settings = GripperSettings(scene="jaws")
    r = simulate_single("mpi", 20.0, 30.0, Plant(), 0.3, record=True, settings=settings)
    loaded = mm.load(settings=settings)
    model = loaded.model
    rec = render.Recording(
        t=r.t,
        qpos=r.extras["qpos"],
        slip=r.slip[0],
        normal_force=r.normal_force[0],
        stop_time=float(r.stop_time[0]),
        mark_site=loaded.index.scene.description.mark_site,
        velocity=r.velocity[0],
    )
    painter = render.Painter(loaded, rec, 640, 480)
    try:
        labels = painter.ruler.labels
        size = (painter.width, painter.height - painter.top - painter.bottom)
        checked = 0
        for camera in ("side", "closeup"):
            c = model.camera(camera).id
            painter._strides[camera] = 1  # every label, one at a time
            painter.ruler = dataclasses.replace(painter.ruler, labels=("",) * len(labels))
            blank = painter.render(0.0, camera).astype(int)
            for k, text in enumerate(labels):
                if not text:
                    continue
                alone = tuple(t if j == k else "" for j, t in enumerate(labels))
                painter.ruler = dataclasses.replace(painter.ruler, labels=alone)
                drawn = np.abs(painter.render(0.0, camera).astype(int) - blank).sum(axis=2) > 30
                ys, xs = np.nonzero(drawn)
                painter._pose(0)
                world = (
                    painter.data.xpos[painter.ruler.body]
                    + painter.data.xmat[painter.ruler.body].reshape(3, 3) @ painter.ruler.pos[k]
                )
                pixel = render.pixel_of(model, painter.data, c, world, *size)
                x0, x1, y0, y1 = render.label_box(text, pixel)
                if not xs.size or not (x0 >= 0 and x1 < size[0] and y0 >= 0 and y1 < size[1]):
                    continue  # off the picture, or between the pads (not drawn)
                assert x0 - 1 <= xs.min() and xs.max() <= x1 + 1, (camera, text, xs.min(), xs.max())
                assert y0 - 1 <= ys.min() and ys.max() <= y1 + 1, (camera, text, ys.min(), ys.max())
                ink = (xs.max() - xs.min() + 1) * (ys.max() - ys.min() + 1)
                assert ink >= 0.7 * (x1 - x0) * (y1 - y0), (camera, text)
                checked += 1
        assert checked >= 4
    finally:
        painter.close()
