"""Offscreen pictures of the grasp: snapshots at the moments that matter, and clips.

Rendering only reads a recorded MuJoCo trajectory (times, ``qpos``, slip velocity and
applied force); it never steps the simulation. Call
:func:`slipmj.gripper.gl.select_gl_library` (the ``slipmj render`` command does) before
``mujoco`` is imported so that a headless GL library is used.

What makes the slip and the grasp visible in every picture:

* a red frame around the object, fixed in the world where the body's mark was at
  t = 0, and the mark on the body, both drawn :data:`MARK_OFFSET` along the slip from
  the scene's mark site (which sits on the contacts' height, where a dark band hid
  them), so the slip is the gap between the two;
* a ruler on the held object, added at render time (never to the model that is
  simulated): a tick every :func:`ruler_step` along the slip, upstream from the body's
  mark (its 0), the major ones labelled. Tick k reaches the red frame when the object has
  slipped k steps, so the tick in the red frame reads the slip in every camera, the
  close-up too, where the mark itself leaves the frame after some 0.1 s. Each camera
  labels every n-th labelled tick, n the least whose labels do not overlap in its
  picture at the start and at the end (:func:`label_stride`): an oblique view sees the
  ruler foreshortened;
* a caption with the time, the slip distance and the normal force at that instant in a
  band above the picture, and a key of the glyphs in a band below it (neither covers
  the grasp), the key built from the scene's own colours and slip direction
  (:meth:`Painter.key`). The slip shown is the trapezoid rule of the slip velocity, as
  MuJoCo's TSD is computed (:mod:`slipmj.gripper.loop`): at the end it is the TSD the
  commands print, not MuJoCo's Euler slip, 0.5 v0 dt shorter;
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

import copy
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
#: The ruler's ticks (RGBA), and how thick they are along the slip (half, m): minor and
#: labelled ones; they stand this far off the object's surface (m).
RULER_RGBA = (0.05, 0.05, 0.05, 1.0)
RULER_HALF_THICKNESS = (0.0004, 0.0011)  # (m)
RULER_MARGIN = 0.0004  # (m)
#: Ticks are not drawn this close to the pads' centre line along the slip (m): between
#: the 30 mm pads they would hide the contact display. The slip is read at the red frame.
RULER_PAD_CLEARANCE = 0.017  # (m)
#: About this many ticks over the run's largest slip (a 1-2-5 step, :func:`ruler_step`).
RULER_TICKS = 12
#: The box MuJoCo draws a geom's label in, relative to the geom's centre projected into
#: the picture (px, y down): from x to x + LABEL_CHAR_PX per character, from
#: LABEL_ABOVE_PX above to LABEL_BELOW_PX above it. Measured at ``mujoco.Renderer``'s
#: font (mjFONTSCALE_150): "0 mm" 52 x 20 px, "100 mm" 75 x 20 px, 5-25 px above the
#: point, the same at every picture size (a GL test checks the box holds the label).
LABEL_CHAR_PX = 13  # (px)
LABEL_ABOVE_PX, LABEL_BELOW_PX = 27, 3  # (px)
#: Two labels closer than this (px) read as one: they count as overlapping.
LABEL_GAP_PX = 10  # (px)
#: Labelled ticks keep every n-th label, n the first of these whose labels do not
#: overlap in a camera's picture (oblique views see the ruler foreshortened).
LABEL_STRIDES = (1, 2, 5, 10, 20, 50, 100)
#: A frame keeps its key only while the picture keeps at least this share of its height.
MIN_PICTURE_SHARE = 0.55  # (-)
#: Length of the arrow of the run's largest contact force (m): the pad face is 30 mm.
ARROW_LENGTH = 0.025  # (m)
#: Arrow shaft width and contact-point disc size drawn in the pictures (m).
ARROW_WIDTH = 0.0015  # (m)
CONTACT_SIZE = 0.003  # (m)
#: Cameras that see the bar translucent (its alpha), so the pad contacts show.
TRANSLUCENT_CAMERAS = {"closeup": 0.35}
#: The marker of the mark's place at t = 0: a red frame of four rods around the object,
#: fixed in the world; so it is seen from every side and hides nothing inside it. Half
#: the rods' thickness (m), in the close-up and in the other cameras; how far the frame
#: stands off the object and how far its rods reach past the corners (m).
MARKER_HALF_THICKNESS = {"closeup": 0.0006}
MARKER_HALF_THICKNESS_DEFAULT = 0.0012  # (m)
MARKER_STANDOFF = 0.004  # (m)
MARKER_OVERHANG = 0.012  # (m)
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
        """The times worth a picture, s: start, peak force (unless at the start: the same
        picture twice; :meth:`names` says so), stop (if any), end."""
        peak = int(np.argmax(self.normal_force))
        out = {"start": float(self.t[0])}
        if peak > 0:
            out["peak_force"] = float(self.t[peak])
        if np.isfinite(self.stop_time):
            out["stop"] = float(self.stop_time)
        out["end"] = float(self.t[-1])
        return out

    def names(self) -> dict[str, str]:
        """What each of :meth:`moments` is called in a picture's caption."""
        out = {m: m.replace("_", " ") for m in self.moments()}
        if "peak_force" not in out:  # the force never rose above its start
            out["start"] = "start = peak force"
        return out


def ruler_step(max_slip: float) -> tuple[float, float]:
    """The ruler's tick spacing and its labelled spacing (m): a 1, 2 or 5 x 10^k step
    giving about :data:`RULER_TICKS` ticks over ``max_slip`` (m), at least 1 mm; every
    5th tick labelled (every 2nd for a 5 x 10^k step)."""
    raw = max(float(max_slip), 1e-3) / RULER_TICKS
    power = 10.0 ** np.floor(np.log10(raw))
    lead = next(m for m in (1.0, 2.0, 5.0, 10.0) if m * power >= raw * (1 - 1e-9))
    step = max(lead * power, 1e-3)
    major = step * (2.0 if lead == 5.0 else 5.0)
    return step, major


def shown_rgba(model, geom: int) -> np.ndarray:
    """The colour a geom is drawn in (RGBA): its material's where the geom's own rgba is
    MuJoCo's default, else its own."""
    rgba = model.geom_rgba[geom]
    mat = int(model.geom_matid[geom])
    if mat >= 0 and np.allclose(rgba, (0.5, 0.5, 0.5, 1.0)):
        return model.mat_rgba[mat].copy()
    return rgba.copy()


def _visible(model, geom: int) -> bool:
    """Drawn by the default scene options (groups 0-2) and not transparent."""
    return int(model.geom_group[geom]) <= 2 and float(shown_rgba(model, geom)[3]) > 0


def _seen_as(model, geom: int) -> int:
    """The geom a camera shows for ``geom``: itself if visible, else the visible geom of
    its body nearest to it (a pad's collision sphere inside its visual block)."""
    if _visible(model, geom):
        return geom
    body = model.geom_bodyid[geom]
    near = [g for g in range(model.ngeom) if model.geom_bodyid[g] == body and _visible(model, g)]
    if not near:
        return geom
    return min(near, key=lambda g: float(np.linalg.norm(model.geom_pos[g] - model.geom_pos[geom])))


def object_geom(model, index) -> int:
    """The geom the cameras show of the held object: the bar's visual copy, else the
    object's first visible geom, else its first geom that touches the pads."""
    import mujoco

    visual = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, BAR_VISUAL)
    if visual >= 0:
        return visual
    body = index.object_body
    shown = [g for g in range(model.ngeom) if model.geom_bodyid[g] == body and _visible(model, g)]
    return shown[0] if shown else index.object_geoms[0]


def scene_key(model, index, object_geom: int, step: float, camera: str) -> list:
    """What the glyphs of a picture of ``model`` from ``camera`` are, ``[((r, g, b),
    text)]``, in the scene's own colours: its contact display, its pads' and object's
    geoms (``object_geom``: the one the cameras show), the marks, and the ruler's
    ``step`` (m); worded for the scene's slip direction (``index``: the scene's)."""
    name = model.body(index.object_body).name or "object"
    pads = sorted({_rgb255(shown_rgba(model, _seen_as(model, g))) for g in index.pad_geoms})
    vertical = abs(float(np.asarray(index.direction, float)[2])) > 0.9
    where = "height" if vertical else "place"
    see_through = " (see-through here)" if camera in TRANSLUCENT_CAMERAS else ""
    return [
        (_rgb255(model.vis.rgba.contactforce), "arrow: contact force"),
        (_rgb255(model.vis.rgba.contactpoint), "disc: contact point"),
        *((rgb, "pads") for rgb in pads),
        (_rgb255(shown_rgba(model, object_geom)), f"{name}{see_through}"),
        (_rgb255(MARKER_RGBA), f"red frame: the mark's {where} at t = 0"),
        (_rgb255(RULER_RGBA), f"ticks: ruler on the {name} every {1000 * step:g} mm, 0 at its "
         "mark; the tick in the red frame reads the slip"),
    ]  # fmt: skip


def _rgb255(rgba) -> tuple[int, int, int]:
    r, g, b = (int(round(255 * float(c))) for c in rgba[:3])
    return (r, g, b)


@dataclass(frozen=True)
class Ruler:
    """Ticks on the held object, in its body's frame: centres ``pos`` (n, 3), the frame
    ``mat`` (3, 3; its third axis along the slip), half-sizes ``size`` (n, 3), and the
    label of each (empty for minor ticks); ``step``: the spacing (m)."""

    body: int
    pos: np.ndarray
    mat: np.ndarray
    size: np.ndarray
    labels: tuple[str, ...]
    step: float


def _ruler(model, data, index, mark_world: np.ndarray, max_slip: float) -> Ruler:
    """The ruler of the object of ``index`` posed in ``data`` (at t = 0): its 0 at the
    body's drawn mark ``mark_world``, ticks upstream of it to past ``max_slip`` (m)."""
    body = index.object_body
    xpos, xmat = data.xpos[body].copy(), data.xmat[body].reshape(3, 3).copy()
    d = xmat.T @ np.asarray(index.direction, float)  # the slip in the body's frame
    e1 = np.cross(d, [1.0, 0.0, 0.0] if abs(d[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(d, e1)
    mat = np.column_stack([e1, e2, d])
    # the object's cross-section, from its geoms' boxes in the body frame
    geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] == body]
    shown = [g for g in geoms if _visible(model, g)] or geoms
    corners = []
    for g in shown:
        import mujoco

        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, model.geom_quat[g])
        c, h = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
        signs = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T
        corners.append(model.geom_pos[g] + (c + signs * h) @ rot.reshape(3, 3).T)
    pts = np.concatenate(corners) if corners else np.zeros((1, 3))
    across = pts @ np.column_stack([e1, e2])
    lo, hi = across.min(axis=0), across.max(axis=0)
    centre = e1 * (lo[0] + hi[0]) / 2 + e2 * (lo[1] + hi[1]) / 2
    zero = float((xmat.T @ (mark_world - xpos)) @ d)
    step, major = ruler_step(max_slip)
    count = int(np.ceil(max(float(max_slip), 0.0) / step)) + 2
    pos, size, labels = [], [], []
    for k in range(count + 1):
        value = k * step
        labelled = abs(value / major - round(value / major)) < 1e-6
        pos.append(centre + (zero - value) * d)
        half = RULER_HALF_THICKNESS[1 if labelled else 0]
        size.append([(hi[0] - lo[0]) / 2 + RULER_MARGIN, (hi[1] - lo[1]) / 2 + RULER_MARGIN, half])
        labels.append(f"{1000 * value:g} mm" if labelled else "")
    return Ruler(body, np.array(pos), mat, np.array(size), tuple(labels), step)


def ruler_ticks(data, ruler: Ruler, index, mark_start: np.ndarray):
    """The ticks drawn with the object posed in ``data``: ``(k, centre, half-size,
    label)`` per tick, ``k`` its place on the ruler, its centre in the world (m); ticks
    between the pads left out (:data:`RULER_PAD_CLEARANCE`: they would hide the
    contacts). ``mark_start``: the drawn mark at t = 0 (world, m)."""
    xpos = data.xpos[ruler.body]
    xmat = data.xmat[ruler.body].reshape(3, 3)
    d = np.asarray(index.direction, float)
    # the pads' line along the slip: the mark site's place at t = 0
    contacts = float((mark_start - MARK_OFFSET * d) @ d)
    out = []
    for k, (pos, size, label) in enumerate(zip(ruler.pos, ruler.size, ruler.labels)):
        world = xpos + xmat @ pos
        if abs(float(world @ d) - contacts) >= RULER_PAD_CLEARANCE:
            out.append((k, world, size, label))
    return out


def pixel_of(model, data, camera: int, point, width: int, height: int) -> np.ndarray | None:
    """Where ``point`` (world, m) lands in ``camera``'s ``width`` x ``height`` picture
    (px, x right, y down), as MuJoCo renders a camera given by ``fovy`` (perspective, or
    orthographic with ``fovy`` the view's height in m; a camera given by a sensor size and
    focal length is taken as its ``fovy``); None behind the camera."""
    rot = data.cam_xmat[camera].reshape(3, 3)
    q = rot.T @ (np.asarray(point, float) - data.cam_xpos[camera])
    import mujoco

    if model.cam_projection[camera] == mujoco.mjtProjection.mjPROJ_ORTHOGRAPHIC:
        scale = height / float(model.cam_fovy[camera])
        return np.array([width / 2 + scale * q[0], height / 2 - scale * q[1]])
    if q[2] >= 0:  # MuJoCo's cameras look along their -z
        return None
    f = (height / 2) / np.tan(np.radians(float(model.cam_fovy[camera])) / 2)
    return np.array([width / 2 + f * q[0] / -q[2], height / 2 - f * q[1] / -q[2]])


def label_box(text: str, pixel) -> tuple[float, float, float, float]:
    """``(x0, x1, y0, y1)``: the box MuJoCo draws ``text`` in as the label of a geom
    whose centre lands at ``pixel`` (px, y down; :data:`LABEL_CHAR_PX`)."""
    x, y = float(pixel[0]), float(pixel[1])
    return x, x + LABEL_CHAR_PX * len(text), y - LABEL_ABOVE_PX, y - LABEL_BELOW_PX


def _overlap(a, b, gap: float = LABEL_GAP_PX) -> bool:
    """Whether boxes ``a`` and ``b`` (x0, x1, y0, y1) come closer than ``gap``."""
    return a[0] < b[1] + gap and b[0] < a[1] + gap and a[2] < b[3] + gap and b[2] < a[3] + gap


def keeps_label(ruler: Ruler, k: int, stride: int) -> bool:
    """Whether tick ``k`` shows its label when every ``stride``-th labelled tick does,
    counted along the whole ruler from its 0 (a tick between the pads counts too, so a
    camera labels the same values whatever the pose)."""
    if not ruler.labels[k]:
        return False
    return (sum(1 for label in ruler.labels[:k] if label)) % stride == 0


def shown_labels(model, data, ruler: Ruler, index, mark_start, camera: int, size, stride: int = 1):
    """``[(label, box)]``: the labels drawn in ``camera``'s picture of ``size`` (width,
    height px) with the object posed in ``data``, every ``stride``-th labelled tick
    (:func:`keeps_label`); labels wholly off the picture left out."""
    width, height = size
    out = []
    for k, world, _, label in ruler_ticks(data, ruler, index, mark_start):
        if not keeps_label(ruler, k, stride):
            continue
        pixel = pixel_of(model, data, camera, world, width, height)
        if pixel is None:
            continue
        box = label_box(label, pixel)
        if box[1] > 0 and box[0] < width and box[3] > 0 and box[2] < height:
            out.append((label, box))
    return out


def label_stride(model, poses, ruler: Ruler, index, mark_start, camera: int, size) -> int:
    """The least of :data:`LABEL_STRIDES` whose labels overlap in none of ``poses``
    (MjData, e.g. posed at the start and at the end of the run) in ``camera``'s picture
    of ``size`` (width, height px)."""

    def overlaps(data, stride: int) -> bool:
        shown = shown_labels(model, data, ruler, index, mark_start, camera, size, stride)
        boxes = [box for _, box in shown]
        return any(_overlap(a, b) for i, a in enumerate(boxes) for b in boxes[i + 1 :])

    for stride in LABEL_STRIDES:
        if not any(overlaps(data, stride) for data in poses):
            return stride
    return LABEL_STRIDES[-1]


class Painter:
    """Renders frames of one model with the initial-height marker, contacts and captions.

    Args:
      loaded: the compiled scene and its index (:func:`slipmj.gripper.model.load`); the
        painter shows its pads (``SHOWN_GEOMS``) and sets its force-arrow scale, so give
        it a model of its own (``render_run`` does).
      recording: the trajectory to draw.
      width, height: image size in pixels (at most the model's offscreen buffer).
    """

    def __init__(self, loaded, recording: Recording, width: int, height: int, *, key: bool = True):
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
        self.width, self.height = width, height
        self.data = mujoco.MjData(model)
        self.index = ix = loaded.index  # the scene's object, actuators and slip
        self.mark = model.site(recording.mark_site).id
        # the geom the translucent cameras change (and the key's colour of the object)
        self.bar_geom = object_geom(model, ix)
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
        slip = np.asarray(recording.slip, float)
        self.ruler = _ruler(
            model, self.data, ix, self.mark_start, float(np.nanmax(slip)) if slip.size else 0.0
        )
        self.frame_rods = _marker_frame(self.data, self.ruler)
        self._strides: dict[str, int] = {}
        # the bands above and below the picture: sized for the longest caption and key
        template = self.lines(float(recording.t[-1]), "closeup", "start = peak force")
        self.top, self.bottom = media.band_heights(width, height, template, self.key("closeup"))
        if height - self.top - self.bottom < MIN_PICTURE_SHARE * height:
            self.bottom = 0  # a frame too small for its key keeps the picture
        self.show_key = key and self.bottom > 0
        if not self.show_key:
            self.bottom = 0
        try:
            self.renderer = mujoco.Renderer(model, height - self.top - self.bottom, width)
        except (mujoco.FatalError, RuntimeError, OSError, ImportError, AttributeError) as err:
            # A GL library that loads but cannot make a context (no EGL device, a broken
            # Mesa): what the user can fix is the library, so say which one was used.
            raise UnavailableError(
                f"cannot render with MUJOCO_GL={os.environ.get('MUJOCO_GL', '')!r}: {err}"
            ) from None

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
        if ix.mapped:  # the actuators' states that make the pads press f_n (the force map)
            from slipmj.gripper import drive

            grip = drive.GripDrive(ix.laws, ix.shares, ix.force_map, 1, ix.direction)
            efforts = grip.efforts(
                np.array([self.rec.normal_force[i]]), np.zeros((1, len(ix.pad_geoms)))
            )[0]
            mujoco.mj_fwdPosition(self.model, d)
            mujoco.mj_fwdVelocity(self.model, d)
            for law, e in zip(ix.laws, efforts):
                x = law.ctrl_for(
                    e, d.actuator_length[law.actuator], d.actuator_velocity[law.actuator]
                )
                if law.filtered:
                    x = law.ctrl_for(e, 0.0, 0.0)
                d.ctrl[law.actuator] = x
                if law.act_adr >= 0:
                    d.act[law.act_adr] = x
        else:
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
        """The red frame where the mark was at t = 0 (fixed in the world) and the body's
        mark where it is now."""
        import mujoco

        scene = self.renderer.scene
        half = MARKER_HALF_THICKNESS.get(camera, MARKER_HALF_THICKNESS_DEFAULT)
        shapes = [
            (np.array([rod[0] or half, rod[1] or half, half]), pos, mat, MARKER_RGBA)
            for rod, pos, mat in self.frame_rods
        ]
        shapes.append((self.mark_size, self.data.site_xpos[self.mark] + self.shift,
                       self.data.site_xmat[self.mark].reshape(3, 3), BODY_MARK_RGBA))  # fmt: skip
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
        stride = self.label_stride(camera)
        i = self.rec.index_at(time)
        self._pose(i)
        rgba = self.bar_rgba
        if camera in TRANSLUCENT_CAMERAS:
            rgba = self.bar_seen.copy()
            rgba[3] = TRANSLUCENT_CAMERAS[camera]
        self.model.geom_rgba[self.bar_geom] = rgba
        self.renderer.update_scene(self.data, camera=camera, scene_option=self.option)
        self._add_marker(camera)
        self._add_ruler(stride)
        return self.renderer.render()

    def label_stride(self, camera: str) -> int:
        """Every how many labelled ticks ``camera`` shows a label (:func:`label_stride`,
        judged at the run's start and end pose; the same in every frame, so a clip's
        labels do not come and go)."""
        if camera not in self._strides:
            poses = []
            for i in (0, self.rec.t.size - 1):
                self._pose(i)
                poses.append(copy.copy(self.data))  # MjData's copy is a deep one
            self._strides[camera] = label_stride(
                self.model,
                poses,
                self.ruler,
                self.index,
                self.mark_start,
                self.model.camera(camera).id,
                (self.width, self.height - self.top - self.bottom),
            )
        return self._strides[camera]

    def _add_ruler(self, stride: int):
        """The ruler's ticks (:class:`Ruler`) where the object is now, every ``stride``-th
        labelled one with its label: scene geoms only, so the simulated model never has
        them."""
        import mujoco

        scene, r = self.renderer.scene, self.ruler
        xmat = self.data.xmat[r.body].reshape(3, 3)
        mat = (xmat @ r.mat).ravel()
        rgba = np.array(RULER_RGBA, dtype=np.float32)
        for k, world, size, label in ruler_ticks(self.data, r, self.index, self.mark_start):
            if scene.ngeom >= scene.maxgeom:
                return
            geom = scene.geoms[scene.ngeom]
            mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_BOX, size, world, mat, rgba)
            geom.label = label if keeps_label(r, k, stride) else ""
            scene.ngeom += 1

    def lines(self, time: float, camera: str, label: str = "") -> list[str]:
        """The caption of the picture at ``time`` (s): time, camera, slip and f_n."""
        i = self.rec.index_at(time)
        return [
            f"{label + '  ' if label else ''}t = {self.rec.t[i]:.3f} s   camera {camera}",
            f"slip {1000 * self.rec.slip[i]:.1f} mm   f_n {self.rec.normal_force[i]:.2f} N",
        ]

    def key(self, camera: str) -> list[tuple[tuple[int, int, int], str]]:
        """What the glyphs of a picture from ``camera`` are (:func:`scene_key`)."""
        return scene_key(self.model, self.index, self.bar_geom, self.ruler.step, camera)

    def frame(self, time: float, camera: str, label: str = "") -> np.ndarray:
        """The picture at ``time`` (s) from ``camera``, its caption in a band above and
        its key in a band below, (height, width, 3) uint8 as asked for."""
        image = self.render(time, camera)
        entries = self.key(camera) if self.show_key else []
        return media.banded(image, self.lines(time, camera, label), entries, self.top, self.bottom)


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
        names = recording.names()
        for moment, time in recording.moments().items():
            for camera in cameras:
                name = names[moment]
                image = painter.frame(time, camera, label=name)
                shown = float(recording.t[recording.index_at(time)])
                text = {
                    "Title": f"{title + ': ' if title else ''}{name} at t = {shown:.3f} s, "
                    f"camera {camera}",
                    "Time": f"{shown:.9g}",
                    "Caption": "\n".join(painter.lines(time, camera, label=name)),
                    "Key": "; ".join(text for _, text in painter.key(camera)),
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
#: The camera clips use when the caller names none and the scene has it: the one where
#: the gripper and its contacts fill the frame.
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


def _marker_frame(data, ruler: Ruler) -> list[tuple[tuple[float, float], np.ndarray, np.ndarray]]:
    """The red frame's four rods in the world at t = 0 (``data`` posed there): per rod its
    two half-lengths across (m; the third, its thickness, is the camera's), centre and
    rotation, around the ruler's 0 tick (the mark) standing :data:`MARKER_STANDOFF` off."""
    xpos, xmat = data.xpos[ruler.body], data.xmat[ruler.body].reshape(3, 3)
    rot = xmat @ ruler.mat  # columns: the two axes across the slip, then the slip
    centre = xpos + xmat @ ruler.pos[0]
    a1, a2 = ruler.size[0, 0] + MARKER_STANDOFF, ruler.size[0, 1] + MARKER_STANDOFF
    rods = []
    for sign in (-1.0, 1.0):  # along the first axis at +-a2, along the second at +-a1
        rods.append(((a1 + MARKER_OVERHANG, 0.0), centre + sign * a2 * rot[:, 1], rot))
        rods.append(((0.0, a2 + MARKER_OVERHANG), centre + sign * a1 * rot[:, 0], rot))
    return rods  # a rod's zero half-size across is its thickness, the camera's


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
