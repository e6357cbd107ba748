"""Offscreen pictures of the grasp: snapshots at the moments that matter, and clips.

Rendering only reads a recorded MuJoCo trajectory (times, ``qpos``, slip velocity and
applied force); it never steps the simulation. Call
:func:`slipmj.gripper.gl.select_gl_library` (the ``slipmj render`` command does) before
``mujoco`` is imported so that a headless GL library is used.

What makes the slip and the grasp visible in every picture:

* a red bar fixed in the world at the height the body's mark had at t = 0, and the
  mark on the body, both drawn :data:`MARK_OFFSET` below the scene's mark site (which
  sits on the contacts' height, where a dark band hid them), so the slip is the gap
  between the two;
* a caption with the time, the slip distance and the normal force at that instant, and
  a key of the glyphs (:data:`KEY`). The slip shown is the trapezoid rule of the slip
  velocity, as MuJoCo's TSD is computed (:mod:`slipmj.gripper.loop`): at the end it is
  the TSD the commands print, not MuJoCo's Euler slip, 0.5 v0 dt shorter;
* the pads: their box-shaped visual geoms (``pad_*_visual``, group 2); the 5 mm contact
  spheres inside them are collision geoms, hidden, and touch the bar at the boxes' faces;
* MuJoCo's own contact points (green discs) and contact forces (magenta arrows;
  ``mjVIS_CONTACTPOINT``, ``mjVIS_CONTACTFORCE``). A recording holds positions, not the
  solver's state, so at each frame the contact forces are recomputed by ``mj_forward``
  from the recorded positions, slip velocity and applied actuator force (finger
  velocities taken as 0: the fingers barely move). The arrows share one scale over the
  run: the largest contact force of the run, at its peak grip force, is
  :data:`ARROW_LENGTH` long.
* the ``closeup`` camera sees the bar translucent, so the contacts between the pads
  and the bar show through it.

:func:`snapshots` can also hand each frame to a ``beside`` function that puts it next to
the run's time series (``slipmj.figures.grasp.frame_beside_series``); this module does
not draw plots itself.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from slipmj.core.results import RunResult
from slipmj.errors import InputError, UnavailableError
from slipmj.gripper import media

#: Colour of the initial-contact-height marker (RGBA).
MARKER_RGBA = (0.9, 0.1, 0.1, 1.0)
#: Contact-force arrows and contact-point discs: colours that stand out against the
#: beige bar and the blue pads (MuJoCo's default pale yellow arrows vanished on the bar).
CONTACT_FORCE_RGBA = (0.85, 0.0, 0.85, 1.0)  # magenta
CONTACT_POINT_RGBA = (0.0, 0.85, 0.2, 1.0)  # green
#: The mark on the body and the red marker are drawn this far along the slip from the
#: scene's mark site (m): at the site, on the contacts' height, the dark band hid the
#: contacts at t = 0. Both move by the same amount, so the gap (the slip) is unchanged.
MARK_OFFSET = 0.025  # (m): beyond the 15 mm half-height of the pads
#: Colour of the mark on the body (RGBA): the scene's site, drawn shifted.
BODY_MARK_RGBA = (0.1, 0.1, 0.1, 1.0)
#: The key each picture carries: what the glyphs are (RGB 0-255, text).
KEY = (
    ((217, 0, 217), "arrow: contact force"),
    ((0, 217, 51), "disc: contact point"),
    ((26, 115, 217), "blue: pads"),
    ((230, 26, 26), "red line: mark height at t = 0"),
    ((26, 26, 26), "dark band: mark on the body"),
    ((217, 153, 77), "beige: the body (see-through in close-up)"),
)
#: Length of the arrow of the run's largest contact force (m): the pad face is 30 mm.
ARROW_LENGTH = 0.025  # (m)
#: Arrow shaft width and contact-point disc size drawn in the pictures (m).
ARROW_WIDTH = 0.0015  # (m)
CONTACT_SIZE = 0.003  # (m)
#: Cameras that see the bar translucent (its alpha), so the pad contacts show.
TRANSLUCENT_CAMERAS = {"closeup": 0.35}
#: Half-sizes of the initial-height marker (m): wide enough to see in the distant
#: cameras, a thin line in the close-up (where a slab would hide the contacts).
MARKER_SIZE = {"closeup": (0.045, 0.0008, 0.0008)}
MARKER_SIZE_DEFAULT = (0.06, 0.035, 0.002)
#: Geoms drawn although their group is hidden by default (none: the pads have visual
#: geoms of their own).
SHOWN_GEOMS: tuple[str, ...] = ()
#: The geom whose colour the translucent cameras change.
BAR_VISUAL = "bar_visual"


@dataclass(frozen=True)
class Recording:
    """A recorded trajectory of one simulation.

    Attributes:
      t: times, s, ``(nt,)``.
      qpos: joint positions at those times, ``(nt, nq)``.
      slip: slip distance, m, ``(nt,)``.
      normal_force: applied normal force, N, ``(nt,)``.
      stop_time: when the body stopped, s, or NaN.
      mark_site: name of the site on the body marking the initial contact.
      velocity: slip velocity, m/s, ``(nt,)``, or None (then taken as 0 for the contact
        forces, and not plotted beside a frame).
    """

    t: np.ndarray
    qpos: np.ndarray
    slip: np.ndarray
    normal_force: np.ndarray
    stop_time: float
    mark_site: str
    velocity: np.ndarray | None = None

    def index_at(self, time: float) -> int:
        return int(np.clip(np.searchsorted(self.t, time - 1e-12), 0, self.t.size - 1))

    def moments(self) -> dict[str, float]:
        """The times worth a picture, s: start, peak force, stop (if any), end."""
        peak = int(np.argmax(self.normal_force))
        out = {"start": float(self.t[0]), "peak_force": float(self.t[peak])}
        if np.isfinite(self.stop_time):
            out["stop"] = float(self.stop_time)
        out["end"] = float(self.t[-1])
        return out


class Painter:
    """Renders frames of one model with the initial-height marker, contacts and captions.

    Args:
      loaded: the compiled scene and its index (:func:`slipmj.gripper.model.load`); the
        painter shows its pads (``SHOWN_GEOMS``) and sets its force-arrow scale, so give
        it a model of its own (``render_run`` does).
      recording: the trajectory to draw.
      width, height: image size in pixels (at most the model's offscreen buffer).
    """

    def __init__(self, loaded, recording: Recording, width: int, height: int):
        import mujoco  # after slipmj.gripper.gl.select_gl_library() has set MUJOCO_GL

        model = loaded.model

        from slipmj.gripper.gl import check_gl_value

        check_gl_value()  # MUJOCO_GL=bogus: say so, not "cannot render with 'disable'"
        if width > model.vis.global_.offwidth or height > model.vis.global_.offheight:
            raise InputError(
                f"image {width}x{height} exceeds the model's offscreen buffer "
                f"{model.vis.global_.offwidth}x{model.vis.global_.offheight} (<visual><global>)"
            )
        self.model = model
        self.rec = recording
        self.data = mujoco.MjData(model)
        try:
            self.renderer = mujoco.Renderer(model, height, width)
        except (mujoco.FatalError, RuntimeError, OSError, ImportError, AttributeError) as err:
            # A GL library that loads but cannot make a context (no EGL device, a broken
            # Mesa): what the user can fix is the library, so say which one was used.
            raise UnavailableError(
                f"cannot render with MUJOCO_GL={os.environ.get('MUJOCO_GL', '')!r}: {err}"
            ) from None
        self.index = ix = loaded.index  # the scene's object, actuators and slip
        self.mark = model.site(recording.mark_site).id
        # the geom the translucent cameras change: the bar's visual copy, else the
        # object's first geom that touches the pads
        visual = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, BAR_VISUAL)
        self.bar_geom = visual if visual >= 0 else ix.object_geoms[0]
        self.bar_rgba = model.geom_rgba[self.bar_geom].copy()
        matid = int(model.geom_matid[self.bar_geom])
        # a geom's rgba overrides its material's only when it is not MuJoCo's default, so
        # the translucent bar takes its material's colour with a lower alpha
        self.bar_seen = (model.mat_rgba[matid] if matid >= 0 else self.bar_rgba).copy()
        for name in SHOWN_GEOMS:
            model.geom_group[model.geom(name).id] = 2
        self.option = mujoco.MjvOption()
        self.option.flags[mujoco.mjtVisFlag.mjVIS_CONTACTPOINT] = True
        self.option.flags[mujoco.mjtVisFlag.mjVIS_CONTACTFORCE] = True
        model.vis.rgba.contactforce[:] = CONTACT_FORCE_RGBA
        model.vis.rgba.contactpoint[:] = CONTACT_POINT_RGBA
        # the site is hidden and drawn shifted off the contacts (MARK_OFFSET)
        self.mark_size = model.site_size[self.mark].copy()
        model.site_rgba[self.mark, 3] = 0.0
        self.shift = MARK_OFFSET * np.asarray(ix.direction, float)
        self._scale_arrows()
        self._pose(0)
        self.mark_start = self.data.site_xpos[self.mark].copy() + self.shift

    def close(self):
        self.renderer.close()

    def _pose(self, i: int):
        """The recorded state at sample ``i``, with MuJoCo's contact forces for it."""
        import mujoco

        d = self.data
        d.qpos[:] = self.rec.qpos[i]
        d.qvel[:] = 0.0
        ix = self.index
        if self.rec.velocity is not None:
            if ix.free:
                d.qvel[ix.obj_dof : ix.obj_dof + 3] = self.rec.velocity[i] * ix.direction
            else:
                d.qvel[ix.obj_dof] = ix.slide_sign * self.rec.velocity[i]
        for a, share in zip(ix.grip, ix.shares):  # each actuator its share of f_n
            if self.model.actuator_actadr[a] >= 0:
                d.act[self.model.actuator_actadr[a]] = share * self.rec.normal_force[i]
            d.ctrl[a] = share * self.rec.normal_force[i]
        mujoco.mj_forward(self.model, d)  # contacts and their forces; cameras follow

    def contact_forces(self, i: int) -> np.ndarray:
        """The force of each contact at sample ``i`` (N, ``(ncon, 3)``, contact frame)."""
        import mujoco

        self._pose(i)
        out = np.zeros((self.data.ncon, 3))
        wrench = np.zeros(6)
        for c in range(self.data.ncon):
            mujoco.mj_contactForce(self.model, self.data, c, wrench)
            out[c] = wrench[:3]
        return out

    def _scale_arrows(self):
        # MuJoCo draws a force F as an arrow F * map.force / meanmass long (m); widths
        # and sizes are fractions of meansize (1.3 m here, from the 3.1 m bar).
        vis, stat = self.model.vis, self.model.stat
        peak = int(np.argmax(self.rec.normal_force))
        forces = self.contact_forces(peak)
        largest = float(np.max(np.linalg.norm(forces, axis=1))) if len(forces) else 0.0
        if not largest > 0:
            largest = max(float(self.rec.normal_force[peak]) / 2, 1.0)
        vis.map.force = ARROW_LENGTH * stat.meanmass / largest
        vis.scale.forcewidth = ARROW_WIDTH / stat.meansize
        vis.scale.contactwidth = CONTACT_SIZE / stat.meansize
        vis.scale.contactheight = 0.3 * CONTACT_SIZE / stat.meansize

    def _add_marker(self, camera: str):
        import mujoco

        scene = self.renderer.scene
        shapes = [  # the red world marker, and the body's mark where it is now
            (MARKER_SIZE.get(camera, MARKER_SIZE_DEFAULT), self.mark_start,
             _across(self.index.direction), MARKER_RGBA),
            (self.mark_size, self.data.site_xpos[self.mark] + self.shift,
             self.data.site_xmat[self.mark].reshape(3, 3), BODY_MARK_RGBA),
        ]  # fmt: skip
        for size, pos, mat, rgba in shapes:
            if scene.ngeom >= scene.maxgeom:
                return
            mujoco.mjv_initGeom(
                scene.geoms[scene.ngeom],
                mujoco.mjtGeom.mjGEOM_BOX,
                np.asarray(size, float),
                np.asarray(pos, float),
                np.asarray(mat, float).ravel(),
                np.array(rgba, dtype=np.float32),
            )
            scene.ngeom += 1

    def render(self, time: float, camera: str) -> np.ndarray:
        """The uncaptioned picture at ``time`` (s) from ``camera``, (H, W, 3) uint8."""
        i = self.rec.index_at(time)
        self._pose(i)
        rgba = self.bar_rgba
        if camera in TRANSLUCENT_CAMERAS:
            rgba = self.bar_seen.copy()
            rgba[3] = TRANSLUCENT_CAMERAS[camera]
        self.model.geom_rgba[self.bar_geom] = rgba
        self.renderer.update_scene(self.data, camera=camera, scene_option=self.option)
        self._add_marker(camera)
        return self.renderer.render()

    def lines(self, time: float, camera: str, label: str = "") -> list[str]:
        """The caption of the picture at ``time`` (s): time, camera, slip and f_n."""
        i = self.rec.index_at(time)
        return [
            f"{label + '  ' if label else ''}t = {self.rec.t[i]:.3f} s   camera {camera}",
            f"slip {1000 * self.rec.slip[i]:.1f} mm   f_n {self.rec.normal_force[i]:.2f} N",
        ]

    def frame(self, time: float, camera: str, label: str = "") -> np.ndarray:
        """The picture at ``time`` (s) from ``camera``, captioned, (H, W, 3) uint8."""
        image = self.render(time, camera)
        return media.key(media.caption(image, self.lines(time, camera, label)), KEY)


def snapshots(
    loaded,
    recording: Recording,
    out_dir,
    *,
    cameras,
    width=640,
    height=480,
    prefix: str = "",
    beside=None,
    title: str = "",
) -> list[Path]:
    """Writes ``<prefix><moment>_<camera>.png`` into ``out_dir``; returns their paths.

    Args:
      beside: optional ``beside(image, recording, time, title, path) -> Path``; for each
        picture it also writes ``<prefix><moment>_<camera>_series.png``, the frame beside
        the run's time series (``slipmj.figures.grasp.frame_beside_series``).
      title: what the run is (e.g. its controller and gains), for ``beside``'s title.
    """
    out_dir = Path(out_dir)
    painter = Painter(loaded, recording, width, height)
    paths = []
    try:
        for moment, time in recording.moments().items():
            for camera in cameras:
                name = moment.replace("_", " ")
                image = painter.frame(time, camera, label=name)
                shown = float(recording.t[recording.index_at(time)])
                text = {
                    "Title": f"{title + ': ' if title else ''}{name} at t = {shown:.3f} s, "
                    f"camera {camera}",
                    "Time": f"{shown:.9g}",
                    "Caption": "\n".join(painter.lines(time, camera, label=name)),
                }
                paths.append(
                    media.write_png(image, out_dir / f"{prefix}{moment}_{camera}.png", text)
                )
                if beside is not None:
                    head = f"{title}: " if title else ""
                    paths.append(
                        beside(
                            painter.render(time, camera),
                            recording,
                            time,
                            f"{head}{name}, camera {camera}",
                            out_dir / f"{prefix}{moment}_{camera}_series.png",
                        )
                    )
    finally:
        painter.close()
    return paths


#: The clip runs in real time until this long after the run has settled (s) ...
CLIP_HOLD = 0.5  # (s)
#: ... and then, the bar at rest, this many times faster to the run's end, saying so.
CLIP_SPEEDUP = 10.0  # (-)
#: A run that never stops has settled once its slip is within this fraction of the end's.
CLIP_SETTLED = 0.005  # (-)
#: The camera clips use when the caller names none and the scene has it: in the side
#: view the gripper is some 25 px wide.
CLIP_CAMERA = "closeup"


def settled_at(recording: Recording) -> float:
    """When the run has settled, s: its stop, else when its slip is within CLIP_SETTLED
    of the slip at the end (the end if never)."""
    if np.isfinite(recording.stop_time):
        return float(recording.stop_time)
    final = float(recording.slip[-1])
    k = int(np.argmax(final - recording.slip <= CLIP_SETTLED * abs(final)))
    return float(recording.t[k])


def clip_times(recording: Recording, fps: float, end: float) -> list[tuple[float, bool]]:
    """``(time, sped_up)`` of each frame: one every 1/fps s (real time) until
    CLIP_HOLD after :func:`settled_at`, then one every CLIP_SPEEDUP/fps s to ``end``
    (the last frame at ``end``)."""
    real_end = min(end, settled_at(recording) + CLIP_HOLD)
    count = int(np.floor(real_end * fps + 1e-9)) + 1
    times = [(k / fps, False) for k in range(count)]
    t, step = times[-1][0], CLIP_SPEEDUP / fps
    while t + step < end - 1e-9:
        t += step
        times.append((t, True))
    if times[-1][0] < end - 1e-9:
        times.append((end, True))
    return times


def clip(
    loaded, recording: Recording, path, *, camera, fps=30.0, width=640, height=480, duration=None
) -> tuple[Path, int]:
    """Writes the run as a clip at ``fps`` frames per simulated second while anything
    moves, then sped up (:func:`clip_times`: the frames say so).

    Returns the path and the number of frames.
    """
    end = float(recording.t[-1] if duration is None else duration)
    times = clip_times(recording, fps, end)
    painter = Painter(loaded, recording, width, height)
    fast = f"x{CLIP_SPEEDUP:g} speed: at rest"
    try:
        frames = [painter.frame(t, camera, label=fast if sped else "") for t, sped in times]
    finally:
        painter.close()
    return media.write_clip(frames, path, fps), len(frames)


# -- running and drawing one MuJoCo simulation --------------------------------------------


@dataclass(frozen=True)
class RenderOutput:
    """What :func:`render_run` wrote: snapshot paths, the clip and its frame count."""

    snapshots: list
    clip: Path | None
    clip_frames: int
    result: RunResult  # of the rendered MuJoCo run


def render_run(
    controller,
    kp,
    ki,
    plant,
    duration,
    out_dir,
    *,
    cameras=None,
    width=640,
    height=480,
    video=None,
    fps=30.0,
    timestep=None,
    prefix: str = "",
    beside=None,
    settings=None,
    clip_camera: str | None = None,
) -> RenderOutput:
    """Simulates one gain pair in MuJoCo and draws it (see the module doc).

    Args:
      controller, kp, ki, plant, duration: as :func:`slipmj.gripper.simulate.simulate_single`.
      out_dir: folder for the snapshots ``<moment>_<camera>.png``.
      cameras: camera names (default: every camera of the scene).
      width, height: pixels.
      video: optional ``.mp4`` or ``.gif`` path for a clip of the whole run (real time
        while it moves, then sped up: :func:`clip`).
      fps: frames per simulated second of the clip.
      clip_camera: the clip's camera (default: :data:`CLIP_CAMERA` if among
        ``cameras``, else the first of them).
      prefix: put before every snapshot file name.
      beside: see :func:`snapshots` (a frame beside the time series, per snapshot).
      settings: the gripper's settings, its scene included (default: the bar scene).
    """
    from slipmj.gripper import model as mm
    from slipmj.gripper.simulate import simulate_single

    result = simulate_single(
        controller, kp, ki, plant, duration, record=True, timestep=timestep, settings=settings
    )
    loaded = mm.load(timestep=timestep, settings=settings)
    model = loaded.model
    scene = loaded.index.scene.description
    names = [model.camera(i).name for i in range(model.ncam)]
    cameras = list(cameras or scene.cameras or names)
    unknown = [c for c in [*cameras, *([clip_camera] if clip_camera else [])] if c not in names]
    if unknown:
        raise InputError(f"camera {unknown[0]!r} is not in the scene (it has {', '.join(names)})")
    # Recorded (record=True), so the series are there.
    assert result.t is not None and result.slip is not None
    assert result.normal_force is not None and result.velocity is not None
    # The trapezoid slip: MuJoCo's Euler slip + dt (v0 - v) / 2, which at the end is the
    # run's TSD (slipmj.gripper.loop), the number the commands print.
    step = float(result.extras.get("timestep", model.opt.timestep))
    recording = Recording(
        t=result.t,
        qpos=result.extras["qpos"],
        slip=result.slip[0] + 0.5 * step * (plant.v0 - result.velocity[0]),
        normal_force=result.normal_force[0],
        stop_time=float(result.stop_time[0]),
        mark_site=scene.mark_site or _object_site(loaded),
        velocity=result.velocity[0],
    )
    who = f"{result.controller.label}, K_P = {kp:g} N s/m, K_I = {ki:g} N/m (MuJoCo)"
    paths = snapshots(
        loaded,
        recording,
        out_dir,
        cameras=cameras,
        width=width,
        height=height,
        prefix=prefix,
        beside=beside,
        title=who,
    )
    clip_path, frames = None, 0
    if video is not None:
        clip_path, frames = clip(
            loaded,
            recording,
            video,
            camera=clip_camera or (CLIP_CAMERA if CLIP_CAMERA in cameras else cameras[0]),
            fps=fps,
            width=width,
            height=height,
            duration=duration,
        )
    return RenderOutput(paths, clip_path, frames, result)


def _object_site(loaded) -> str:
    """A site on the held object to mark its start (the scene names none): its first."""
    model, body = loaded.model, loaded.index.object_body
    sites = [i for i in range(model.nsite) if model.site_bodyid[i] == body]
    if not sites:
        raise InputError(
            f"{loaded.index.scene.path}: mark_site: the held object has no site "
            "to mark its start; add one and name it in mark_site"
        )
    return model.site(sites[0]).name


def _across(direction: np.ndarray) -> np.ndarray:
    """A rotation whose third axis is the slip direction: the marker is thin along it."""
    d = np.asarray(direction, float)
    if abs(abs(d[2]) - 1.0) < 1e-12:
        return np.eye(3)
    x = np.cross([0.0, 0.0, 1.0], d)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(d, x), d])
