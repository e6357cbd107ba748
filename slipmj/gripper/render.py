"""Offscreen pictures of the grasp: snapshots at the moments that matter, and clips.

Rendering only reads a recorded MuJoCo trajectory (times and ``qpos``); it never
simulates. Call :func:`slipmj.gripper.gl.select_gl_library` (the ``slipmj render`` command does)
before ``mujoco`` is imported so that a headless GL library is used.

What makes the slip visible in every picture:

* a red bar fixed in the world at the height the body's mark had at t = 0 (where the
  pads first touched it), so the slip is the gap between it and the mark on the body;
* a caption with the time, the slip distance and the normal force at that instant.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from slipmj.errors import InputError, UnavailableError
from slipmj.gripper import media

#: Colour of the initial-contact-height marker (RGBA).
MARKER_RGBA = (0.9, 0.1, 0.1, 1.0)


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
    """

    t: np.ndarray
    qpos: np.ndarray
    slip: np.ndarray
    normal_force: np.ndarray
    stop_time: float
    mark_site: str

    def index_at(self, time: float) -> int:
        return int(np.clip(np.searchsorted(self.t, time - 1e-12), 0, self.t.size - 1))

    def moments(self) -> dict[str, float]:
        """The times worth a picture, s: start, peak force, stop (if any), end."""
        out = {"start": float(self.t[0]), "peak_force": float(self.t[int(np.argmax(self.normal_force))])}
        if np.isfinite(self.stop_time):
            out["stop"] = float(self.stop_time)
        out["end"] = float(self.t[-1])
        return out


class Painter:
    """Renders frames of one model with the initial-height marker and captions.

    Args:
      model: the compiled scene.
      recording: the trajectory to draw.
      width, height: image size in pixels (at most the model's offscreen buffer).
    """

    def __init__(self, model, recording: Recording, width: int, height: int):
        import mujoco  # after slipmj.gripper.gl.select_gl_library() has set MUJOCO_GL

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
            raise UnavailableError(f"cannot render with MUJOCO_GL="
                                   f"{os.environ.get('MUJOCO_GL', '')!r}: {err}") from None
        self.mark = model.site(recording.mark_site).id
        self._pose(0)
        self.mark_start = self.data.site_xpos[self.mark].copy()

    def close(self):
        self.renderer.close()

    def _pose(self, i: int):
        import mujoco

        self.data.qpos[:] = self.rec.qpos[i]
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_camlight(self.model, self.data)  # cameras follow their bodies

    def _add_marker(self):
        import mujoco

        scene = self.renderer.scene
        if scene.ngeom >= scene.maxgeom:
            return
        geom = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(
            geom,
            mujoco.mjtGeom.mjGEOM_BOX,
            np.array([0.06, 0.035, 0.002]),
            self.mark_start,
            np.eye(3).ravel(),
            np.array(MARKER_RGBA, dtype=np.float32),
        )
        scene.ngeom += 1

    def frame(self, time: float, camera: str, label: str = "") -> np.ndarray:
        """The picture at ``time`` (s) from ``camera``, captioned, (H, W, 3) uint8."""
        i = self.rec.index_at(time)
        self._pose(i)
        self.renderer.update_scene(self.data, camera=camera)
        self._add_marker()
        image = self.renderer.render()
        lines = [
            f"{label + '  ' if label else ''}t = {self.rec.t[i]:.3f} s   camera {camera}",
            f"slip {1000 * self.rec.slip[i]:.1f} mm   f_n {self.rec.normal_force[i]:.2f} N",
        ]
        return media.caption(image, lines)


def snapshots(model, recording: Recording, out_dir, *, cameras, width=640, height=480,
              prefix: str = "") -> list[Path]:
    """Writes ``<prefix><moment>_<camera>.png`` into ``out_dir``; returns their paths."""
    out_dir = Path(out_dir)
    painter = Painter(model, recording, width, height)
    paths = []
    try:
        for moment, time in recording.moments().items():
            for camera in cameras:
                image = painter.frame(time, camera, label=moment.replace("_", " "))
                paths.append(media.write_png(image, out_dir / f"{prefix}{moment}_{camera}.png"))
    finally:
        painter.close()
    return paths


def clip(model, recording: Recording, path, *, camera, fps=30.0, width=640, height=480,
         duration=None) -> tuple[Path, int]:
    """Writes the run as a clip at ``fps`` frames per simulated second.

    Returns the path and the number of frames: ``floor(duration * fps) + 1`` (a frame
    at t = 0 and then one every 1/fps s).
    """
    end = float(recording.t[-1] if duration is None else duration)
    count = int(np.floor(end * fps + 1e-9)) + 1
    painter = Painter(model, recording, width, height)
    try:
        frames = [painter.frame(k / fps, camera) for k in range(count)]
    finally:
        painter.close()
    return media.write_clip(frames, path, fps), count


# -- running and drawing one MuJoCo simulation --------------------------------------------


@dataclass(frozen=True)
class RenderOutput:
    """What :func:`render_run` wrote: snapshot paths, the clip and its frame count."""

    snapshots: list
    clip: Path | None
    clip_frames: int
    result: object  # the RunResult of the rendered MuJoCo run


def render_run(kind, kp, ki, plant, duration, out_dir, *, cameras=None, width=640, height=480,
               video=None, fps=30.0, timestep=None, prefix: str = "") -> RenderOutput:
    """Simulates one gain pair in MuJoCo and draws it (see the module doc).

    Args:
      kind, kp, ki, plant, duration: as :func:`slipmj.gripper.simulate.simulate_single`.
      out_dir: folder for the snapshots ``<moment>_<camera>.png``.
      cameras: camera names (default: every camera of the scene).
      width, height: pixels.
      video: optional ``.mp4`` or ``.gif`` path for a clip of the whole run.
      fps: frames per simulated second of the clip.
      prefix: put before every snapshot file name.
    """
    from slipmj.gripper import model as mm
    from slipmj.gripper.simulate import simulate_single

    result = simulate_single(kind, kp, ki, plant, duration, record=True,
                                        timestep=timestep)
    model = mm.load_model(timestep=timestep)
    names = [model.camera(i).name for i in range(model.ncam)]
    cameras = list(cameras or names)
    unknown = [c for c in cameras if c not in names]
    if unknown:
        raise InputError(f"camera {unknown[0]!r} is not in the scene (it has {', '.join(names)})")
    recording = Recording(
        t=result.t,
        qpos=result.extras["qpos"],
        slip=result.slip[0],
        normal_force=result.normal_force[0],
        stop_time=float(result.stop_time[0]),
        mark_site=mm.BAR_MARK_SITE,
    )
    paths = snapshots(model, recording, out_dir, cameras=cameras, width=width, height=height,
                      prefix=prefix)
    clip_path, frames = None, 0
    if video is not None:
        clip_path, frames = clip(model, recording, video, camera=cameras[0], fps=fps,
                                 width=width, height=height, duration=duration)
    return RenderOutput(paths, clip_path, frames, result)
