"""A user's gripper MJCF, as published, made into a slipmj scene without copying or editing it.

``slipmj import path/to/gripper.xml --out DIR`` (:func:`inspect`, then :func:`write`) reads
a gripper the way MuJoCo Menagerie publishes one (``meshdir``, default classes, unnamed
geoms, position servos) and writes two files into ``DIR``:

* ``scene.xml``, a wrapper MJCF: the user's file as a sub-model (``<asset><model
  file=...>``) attached under a frame (``<attach prefix="gripper/">``: MuJoCo loads it from
  its own folder, so its ``meshdir`` and classes stay its own), and what slipmj adds: the
  held object and its free joint, the options of slipmj's free-object contact recipe, the
  ``grasp`` keyframe, sensors and cameras. It is written through ``MjSpec.to_xml`` and
  refers to the user's file by a relative path; the file is neither copied nor changed.
* ``scene.yaml``, its description (docs/scenes.md): the object, the slip, the pads (by
  name, or by their body and place for unnamed geoms), the grip actuators with how each is
  driven, the keyframe, the contact solvers and the pads' contact settings.

How the gripper is read (:func:`inspect`), from the compiled model alone:

1. **Closing.** With gravity off, the actuators are driven to each end of their range for
  ``SETTLE_TIME``; the moving collision geoms' positions at the two ends give the closing
  axis (the principal direction of their displacements), the two sides, and which end is
  closed.
2. **The grasp.** An object of width ``width`` (default: half the open gap) held still at
  the pinch point, the gripper closed on it: the geoms that touch it are the pads, every
  other moving collision geom is listed as a candidate (slipmj watches it during runs),
  and the pose is the ``grasp`` keyframe.
3. **The slip.** Across the pads, along the axis perpendicular to both the closing and the
  approach axis (the gripper's third axis): a side grasp of a long bar, which slips past
  the palm, not into it, and loads no hinge whose axis lies along it. The wrapper turns the
  gripper so that this axis is world -z, gravity's direction.
4. **The drive.** A position servo keeps its own law (``drive: target``: slipmj sets its
  target from the force map every step) if, so driven, it can press the pads with at
  least ``NEEDED_FORCE`` at the grasp; otherwise it is replaced at load by a force
  actuator with its own force range (``drive: force``), and the import says why.

Units: m, kg, N, s.
"""

from __future__ import annotations

import os
import pathlib
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import mujoco
import numpy as np

from slipmj.atomic import atomic_write, check_output_folder
from slipmj.errors import ModelError, one_line
from slipmj.gripper import drive, model_files
from slipmj.safe_input import NotRegularFile, read_file

#: How long the gripper is driven to each end of its range, and onto the object (s).
SETTLE_TIME = 1.0  # (s)
#: The step of those settling runs (s).
SETTLE_DT = 1e-3  # (s)
#: The pad force a servo driven by its target must reach at the grasp, else it is driven
#: as a force actuator: above the paper's grid's largest MNF (about 120 N) (N).
NEEDED_FORCE = 150.0  # (N)
#: The grasp's pose is found with each actuator's force limited to this fraction of its
#: range: a gentle squeeze (-).
GRASP_FORCE = 0.05  # (-)
#: An axis within this (rad) of one of the gripper's frame axes is taken as that axis.
AXIS_SNAP = 1e-3
#: The prefix of the attached gripper's names in the wrapper.
PREFIX = "gripper/"
#: The held object: a box this long along the slip, centred on the pads (m), 1 kg: its
#: trailing end starts 1.6 m upstream, more than the 1.40 m the paper's slowest PI (10/10)
#: slips over 10 s.
OBJECT_LENGTH = 3.2  # (m)
OBJECT_MASS = 1.0  # (kg)
#: The object reaches this far past the pads across the slip (m).
OBJECT_MARGIN = 0.002  # (m)
#: Geoms whose inner face is within this of their side's innermost face, open, are the
#: fingertips the object is made to cover along the approach axis (m).
INNER_TOL = 1e-3  # (m)
#: The free-object contact recipe (docs/scenes.md, "The friction of the contacts").
SOLVERS = {
    "noslip": {"impratio": 1.0e-6, "noslip_iterations": 10, "impratio_stuck": 1.0e4},
    "coupled": {"impratio": 100.0, "noslip_iterations": 20},
    "soft": {"impratio": 1.0, "noslip_iterations": 0},
}
#: noslip passes per pad contact point, at least (module doc of Plan.solvers).
NOSLIP_PER_POINT = 4
PAD_CONTACT = {"condim": 4, "torsion": 0.004, "solimp": [0.99, 0.99, 0.001]}


@dataclass(frozen=True)
class Candidate:
    """A moving collision geom of the gripper, as the import reports it.

    ``body``, ``index``: its body and its place among that body's geoms; ``name`` ('' if
    unnamed); ``kind``: its type; ``side``: +1 or -1 along the closing axis; ``gap``: how
    far its inner face is from the object at the grasp (m, 0 for a pad); ``pad``: it
    touches the object at the grasp."""

    body: str
    index: int
    name: str
    kind: str
    side: int
    gap: float
    pad: bool

    def label(self) -> str:
        what = f"{self.name!r}" if self.name else f"geom {self.index} of body {self.body!r}"
        return f"{what} ({self.kind})"


@dataclass(frozen=True)
class Actuator:
    """A grip actuator: its name and law."""

    name: str
    law: drive.ActuatorLaw


@dataclass(frozen=True)
class Plan:
    """What :func:`inspect` read from a gripper (module doc), in the gripper's own frame.

    ``closing``, ``approach``, ``slip``: unit axes; ``width``: the object's width (m);
    ``centre``: the object's centre at the grasp; ``depth``: the object's half-size along
    the approach axis (m); ``grasp``: the gripper's qpos at the grasp ``(nq_gripper,)``;
    ``ctrl``: the actuators' ctrl there; ``candidates``: every moving collision geom."""

    path: pathlib.Path
    model_name: str
    closing: np.ndarray
    approach: np.ndarray
    slip: np.ndarray
    width: float
    centre: np.ndarray
    depth: float
    grasp: np.ndarray
    ctrl: np.ndarray
    candidates: tuple[Candidate, ...]
    actuators: tuple[Actuator, ...]
    contact_points: int = 0

    def solvers(self) -> dict:
        """The free-object contact recipe (``SOLVERS``), its noslip passes at least
        ``NOSLIP_PER_POINT`` per pad contact point: one Gauss-Seidel sweep does not
        converge over many coupled contacts (measured on the parallel gripper's 24: 10
        passes stopped MPI 10/30 26 ms late and left the box turning 1.2e-5 rad; 100
        passes: 2 ms, 2.4e-7 rad)."""
        out = {k: dict(v) for k, v in SOLVERS.items()}
        passes = max(out["noslip"]["noslip_iterations"], NOSLIP_PER_POINT * self.contact_points)
        out["noslip"]["noslip_iterations"] = int(passes)
        return out

    @property
    def pads(self) -> tuple[Candidate, ...]:
        return tuple(c for c in self.candidates if c.pad)


class GripperImportError(ModelError):
    """A gripper the import cannot read: one line naming the file and the reason."""


def _fail(path, reason: str) -> GripperImportError:
    return GripperImportError(f"{path}: {reason}")


def _spec(path: pathlib.Path) -> mujoco.MjSpec:
    """The user's file parsed by MuJoCo from slipmj's copy of its files (MuJoCo opens
    none itself), compiled once in a bounded child first (:mod:`model_files`)."""
    try:
        files = model_files.read(path)
        model_files.vet(files)
        return files.spec()
    except ModelError as err:
        raise _fail(path, f"cannot load the gripper ({err})") from None


def _load(path: pathlib.Path) -> mujoco.MjModel:
    try:
        return model_files.compile_spec(_spec(path))
    except ValueError as err:  # mujoco reports compile errors so
        raise _fail(path, f"cannot load the gripper ({one_line(err)})") from None


def _moving_collision_geoms(model) -> list[int]:
    """Geoms that can collide and sit on a body that some joint moves."""
    moving = np.zeros(model.nbody, bool)
    for b in range(1, model.nbody):
        parent = int(model.body_parentid[b])
        moving[b] = moving[parent] or model.body_jntnum[b] > 0
    return [
        g
        for g in range(model.ngeom)
        if moving[model.geom_bodyid[g]] and (model.geom_contype[g] or model.geom_conaffinity[g])
    ]


def _drive_to(model, data, laws, end: int, steps: int) -> None:
    """Every actuator's ctrl moved from where it is to one end of its range (0: low, 1:
    high) over ``steps``, then held there for a fifth as long: slowly, so that fingers
    closing on an object do not pass through its surface in one step."""
    start = np.array(data.ctrl)
    target = start.copy()
    for law in laws:
        lo, hi = law.ctrl_range if law.ctrl_range is not None else (-1.0, 1.0)
        target[law.actuator] = (lo, hi)[end]
    for k in range(steps + steps // 5):
        data.ctrl[:] = start + min(1.0, (k + 1) / steps) * (target - start)
        mujoco.mj_step(model, data)


def _extent(model, data, g: int, axis: np.ndarray) -> tuple[float, float]:
    from slipmj.gripper.scene import geom_extent

    return geom_extent(model, data, g, axis)


def inspect(path: str | pathlib.Path, *, width: float | None = None) -> Plan:
    """Reads the gripper at ``path`` (module doc). Raises GripperImportError (one line)."""
    path = pathlib.Path(path)
    model = _load(path)
    if model.nu == 0:
        raise _fail(path, "the gripper has no actuator to close it")
    laws = []
    for a in range(model.nu):
        try:
            laws.append(drive.law_of(model, a))
        except drive.LawError as err:
            raise _fail(path, f"actuator {model.actuator(a).name!r}: {err}") from None
    model.opt.gravity[:] = 0.0
    model.opt.timestep = SETTLE_DT
    steps = int(round(SETTLE_TIME / SETTLE_DT))
    geoms = _moving_collision_geoms(model)
    if len(geoms) < 2:
        raise _fail(path, "the gripper has fewer than two moving collision geoms (no pads)")
    ends = []
    for end in (0, 1):
        data = mujoco.MjData(model)
        _drive_to(model, data, laws, end, steps)
        mujoco.mj_forward(model, data)
        ends.append((data, np.array([data.geom_xpos[g] for g in geoms])))
    moves = ends[1][1] - ends[0][1]
    if not np.any(np.linalg.norm(moves, axis=1) > 1e-4):
        raise _fail(
            path, "its actuators do not move any collision geom (a gripper that cannot close)"
        )
    # the closing axis: the principal direction of the geoms' displacements
    _, _, vt = np.linalg.svd(moves - moves.mean(axis=0))
    closing = _axis(vt[0])
    spread = [float(np.ptp(pos @ closing)) for _, pos in ends]
    closed = int(np.argmin(spread))
    open_data, open_pos = ends[1 - closed]
    centre_open = open_pos.mean(axis=0)
    side = np.sign((open_pos - centre_open) @ closing).astype(int)
    if not (np.any(side > 0) and np.any(side < 0)):
        raise _fail(path, "its moving geoms do not close from two sides")
    # the approach axis: from the gripper's root body to the moving geoms, across closing
    root = np.array(open_data.xpos[1]) if model.nbody > 1 else np.zeros(3)
    toward = centre_open - root
    toward -= (toward @ closing) * closing
    if np.linalg.norm(toward) < 1e-9:
        raise _fail(path, "cannot tell its approach axis (the fingers sit on the root body)")
    approach = _axis(toward)
    slip = _axis(np.cross(closing, approach))
    # the fingertips: the geoms that come innermost when the gripper is closed (within
    # INNER_TOL of each side's innermost face there); a linkage's other links may sit
    # further in when it is open
    closed_data = ends[closed][0]
    faces = {}
    for g, k in zip(geoms, side):
        lo, hi = _extent(model, closed_data, g, closing)
        faces[g] = (k, lo if k > 0 else hi)
    innermost = {
        s: (min if s > 0 else max)(f for k, f in faces.values() if k == s) for s in (1, -1)
    }
    tips = [g for g, (k, f) in faces.items() if abs(f - innermost[k]) <= INNER_TOL]
    # the open gap between the fingertips; the object's width: half of it
    inner = {}
    for s in (1, -1):
        ends_open = [
            _extent(model, open_data, g, closing)[0 if s > 0 else 1]
            for g, k in zip(geoms, side)
            if k == s and g in tips
        ]
        inner[s] = min(ends_open) if s > 0 else max(ends_open)
    gap = inner[1] - inner[-1]
    if width is None:  # a round number: the MJCF writes it exactly, so the pads touch
        width = round(0.5 * gap, 4)
    if not (0 < width < gap):
        raise _fail(path, f"--width {width:g} m: expected between 0 and the open gap {gap:.4g} m")
    # the object along the approach axis: over the fingertips, centred on them
    reach = [_extent(model, open_data, g, approach) for g in tips]
    low, high = min(r[0] for r in reach), max(r[1] for r in reach)
    centre = centre_open - (centre_open @ closing) * closing
    centre = centre + (0.5 * (low + high) - centre @ approach) * approach
    depth = 0.5 * (high - low) + OBJECT_MARGIN
    return _grasp(
        path,
        model,
        laws,
        geoms,
        side,
        (closing, approach, slip),
        width,
        closed,
        open_data,
        centre,
        depth,
    )


def _ctrl_span(law: drive.ActuatorLaw) -> float:
    lo, hi = law.ctrl_range if law.ctrl_range is not None else (-1.0, 1.0)
    return hi - lo


def _axis(v: np.ndarray) -> np.ndarray:
    """A unit vector, turned so that its largest component is positive; within
    ``AXIS_SNAP`` of one of the gripper's frame axes it is that axis (grippers are drawn
    along their axes; the displacements a linkage's arcs give are not exactly)."""
    v = np.asarray(v, float) / np.linalg.norm(v)
    v = v if v[np.argmax(np.abs(v))] > 0 else -v
    k = int(np.argmax(np.abs(v)))
    if np.linalg.norm(np.delete(v, k)) <= AXIS_SNAP:
        v = np.eye(3)[k]
    return v


def _grasp(path, model, laws, geoms, side, axes, width, closed, open_data, centre, depth) -> Plan:
    """Closes the gripper, from its open end, on a held-still object of ``width`` at
    ``centre`` and reads the pads."""
    closing, approach, slip = axes
    steps = int(round(SETTLE_TIME / SETTLE_DT))
    # a held-still box of that width there; the gripper closed on it
    spec = _spec(path)
    body = spec.worldbody.add_body(name="slipmj_probe", pos=centre.tolist())
    frame = np.stack([closing, approach, slip], axis=1)  # local axes as columns
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, frame.ravel())
    # a hard contact, whatever the pads' own settings: the grasp's pose with the pads
    # barely pressed in (slipmj's pad recipe: 2 steps, impedance 0.99)
    body.add_geom(
        name="slipmj_probe",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[0.5 * width, depth, 0.05],
        quat=quat.tolist(),
        priority=100,
        solref=[2 * SETTLE_DT, 1.0],
        solimp=[0.99, 0.99, 0.001, 0.5, 2.0],
    )
    probe_model = model_files.compile_spec(spec)
    probe_model.opt.gravity[:] = 0.0
    probe_model.opt.timestep = SETTLE_DT
    for law in laws:  # a gentle squeeze: the grasp's pose, not the links' flex under load
        top = law.force_range if law.force_range is not None else (-np.inf, np.inf)
        reach = min(abs(top[0]), abs(top[1]), abs(law.gain) * _ctrl_span(law))
        probe_model.actuator_forcerange[law.actuator] = [-GRASP_FORCE * reach, GRASP_FORCE * reach]
        probe_model.actuator_forcelimited[law.actuator] = 1
    data = mujoco.MjData(probe_model)
    data.qpos[: model.nq] = open_data.qpos  # from the open end, around the object
    data.ctrl[:] = open_data.ctrl
    _drive_to(probe_model, data, laws, closed, steps)
    mujoco.mj_forward(probe_model, data)
    box = probe_model.geom("slipmj_probe").id
    touching = set()
    points = 0
    for c in data.contact[: data.ncon]:
        g1, g2 = int(c.geom[0]), int(c.geom[1])
        if box in (g1, g2):
            touching.add(g2 if g1 == box else g1)
            points += 1
    candidates = []
    for g, s in zip(geoms, side):
        lo, hi = _extent(probe_model, data, g, closing)
        face = lo if s > 0 else hi
        gap = abs(face - s * 0.5 * width)
        b = int(probe_model.geom_bodyid[g])
        candidates.append(
            Candidate(
                body=probe_model.body(b).name,
                index=g - int(probe_model.body_geomadr[b]),
                name=probe_model.geom(g).name,
                kind=mujoco.mjtGeom(int(probe_model.geom_type[g])).name[7:].lower(),
                side=int(s),
                gap=0.0 if g in touching else float(gap),
                pad=g in touching,
            )
        )
    sides = {c.side for c in candidates if c.pad}
    if sides != {1, -1}:
        raise _fail(
            path,
            f"closed on a {1e3 * width:.4g} mm object, its geoms touch it from "
            f"{len(sides)} side(s): give --width (the object's width, m)",
        )
    # the object re-centred on the pads as they are at the grasp (a linkage's pads rise
    # along the approach axis as it closes): its centre of mass then lies in the pads'
    # contact patch, and gravity along the slip does not turn it
    pads = [g for g in touching if g in set(geoms)]
    spans = [_extent(probe_model, data, g, approach) for g in pads]
    low, high = min(lo for lo, _ in spans), max(hi for _, hi in spans)
    centre = centre + (0.5 * (low + high) - centre @ approach) * approach
    depth = 0.5 * (high - low) + OBJECT_MARGIN
    nq = model.nq
    actuators = tuple(Actuator(model.actuator(law.actuator).name, law) for law in laws)
    return Plan(
        path=path,
        model_name=_model_name(path),
        closing=closing,
        approach=approach,
        slip=slip,
        width=float(width),
        centre=centre,
        depth=float(depth),
        grasp=np.array(data.qpos[:nq]),
        ctrl=np.array(data.ctrl),
        candidates=tuple(candidates),
        actuators=actuators,
        contact_points=points,
    )


def _model_name(path: pathlib.Path) -> str:
    """The ``model`` attribute of the file's ``<mujoco>`` element (its file name without
    one), read as slipmj reads MJCF (MuJoCo accepts what Python's XML parsers refuse)."""
    try:
        text = read_file(path, what="an MJCF file").decode("utf-8", "replace")
    except (NotRegularFile, OSError) as err:
        raise _fail(path, f"cannot read the gripper ({err})") from None
    for tag in model_files.tags(text):
        if tag.name == "mujoco" and not tag.end:
            return tag.attributes.get("model", path.stem)
    return path.stem


# -- writing the wrapper and the description --


def wrapper_xml(plan: Plan, out: pathlib.Path) -> str:
    """The wrapper MJCF (module doc): slipmj's elements through ``MjSpec.to_xml``, then
    the user's file as an attached sub-model."""
    spec = mujoco.MjSpec()
    spec.modelname = f"{plan.model_name} (slipmj scene)"
    spec.compiler.degree = False
    spec.option.timestep = 1e-3
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_EULER
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = plan.solvers()["noslip"]["impratio"]
    spec.option.noslip_iterations = plan.solvers()["noslip"]["noslip_iterations"]
    spec.option.gravity = [0.0, 0.0, -9.81]
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 960
    # the gripper turned so that its slip axis is world -z: world columns of its axes
    turn = _turn(plan)
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, turn.ravel())
    where = -(turn @ plan.centre)  # the object's centre at the world origin
    world = spec.worldbody
    world.add_light(
        name="key",
        pos=[0.6, -1.0, 1.5],
        dir=[-0.3, 0.5, -1.0],
        type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
    )
    # the object: a box, long along the slip (world z), centred on the pads
    half = [0.5 * plan.width + 0.0, plan.depth, 0.5 * OBJECT_LENGTH]
    obj = world.add_body(name="object", pos=[0.0, 0.0, 0.0])
    obj.add_freejoint(name="object_free")
    obj.mass = OBJECT_MASS
    obj.ipos = [0.0, 0.0, 0.0]
    obj.inertia = [
        OBJECT_MASS / 12 * ((2 * half[1]) ** 2 + (2 * half[2]) ** 2),
        OBJECT_MASS / 12 * ((2 * half[0]) ** 2 + (2 * half[2]) ** 2),
        OBJECT_MASS / 12 * ((2 * half[0]) ** 2 + (2 * half[1]) ** 2),
    ]
    obj.explicitinertial = True
    obj_axes = np.stack([turn @ plan.closing, turn @ plan.approach, turn @ plan.slip], axis=1)
    oq = np.zeros(4)
    mujoco.mju_mat2Quat(oq, obj_axes.ravel())
    obj.add_geom(
        name="object_geom",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=half,
        quat=oq.tolist(),
        rgba=[0.3, 0.6, 0.85, 1.0],
    )
    obj.add_site(
        name="object_mark",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[half[0] + 5e-4, half[1] + 5e-4, 0.002],
        quat=oq.tolist(),
        rgba=[0.1, 0.1, 0.1, 1.0],
        group=2,
    )
    across = turn @ plan.closing
    toward = turn @ plan.approach
    spec.add_texture(
        name="sky",
        type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        rgb1=[0.55, 0.65, 0.8],
        rgb2=[0.1, 0.12, 0.18],
        width=256,
        height=256,
    )
    eye = 0.12 * across + 0.16 * toward + np.array([0.0, 0.0, 0.04])
    world.add_camera(
        name="closeup",
        pos=eye.tolist(),
        mode=mujoco.mjtCamLight.mjCAMLIGHT_TARGETBODY,
        targetbody="object",
        fovy=40,
    )
    side = 1.2 * across + 0.6 * toward + np.array([0.0, 0.0, 0.1])
    world.add_camera(
        name="side",
        pos=side.tolist(),
        mode=mujoco.mjtCamLight.mjCAMLIGHT_TARGETBODY,
        targetbody="object",
        fovy=50,
    )
    spec.add_sensor(
        name="object_velocity",
        type=mujoco.mjtSensor.mjSENS_FRAMELINVEL,
        objtype=mujoco.mjtObj.mjOBJ_BODY,
        objname="object",
    )
    text = spec.to_xml()
    # relative to the wrapper where they share a folder below the root, else absolute
    target, here = plan.path.resolve(), out.resolve()
    shared = os.path.commonpath([target, here]) != os.path.abspath(os.sep)
    relative = os.path.relpath(target, here) if shared else str(target)
    return _with_gripper(text, relative, where, quat, plan)


def _turn(plan: Plan) -> np.ndarray:
    """The rotation (3 x 3, gripper frame to world) that puts the slip axis along world -z
    and the closing axis along world x."""
    x = plan.closing
    z = -plan.slip
    y = np.cross(z, x)
    return np.stack([x, y, z])  # rows: world axes in the gripper frame, i.e. R^T ... as rows


def _with_gripper(text: str, relative: str, where, quat, plan: Plan) -> str:
    """Adds the user's file as a sub-model and attaches it (the elements MjSpec cannot
    write without copying the file's content in)."""
    root = ET.fromstring(text)
    asset = root.find("asset")
    if asset is None:
        asset = ET.Element("asset")
        root.insert(
            _after(root, ("compiler", "option", "size", "visual", "statistic", "default")), asset
        )
    model = ET.Element("model", name="gripper", file=relative.replace(os.sep, "/"))
    asset.insert(0, model)
    world = root.find("worldbody")
    assert world is not None  # MjSpec.to_xml writes one
    frame = ET.Element("frame", pos=_fmt(where), quat=_fmt(quat))
    ET.SubElement(frame, "attach", model="gripper", prefix=PREFIX)
    world.insert(0, frame)
    sensors = root.find("sensor")
    assert sensors is not None  # the object's velocity sensor is in it
    for act in plan.actuators:  # the actuators' force (they are the attached model's)
        sensors.insert(
            0, ET.Element("actuatorfrc", name=f"{act.name}_force", actuator=f"{PREFIX}{act.name}")
        )
    # the grasp: the gripper's joints as the import closed them, then the object at rest
    keys = ET.SubElement(root, "keyframe")
    qpos = np.concatenate([plan.grasp, [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]])
    ET.SubElement(keys, "key", name="grasp", qpos=_fmt(qpos), ctrl=_fmt(plan.ctrl))
    comment = ET.Comment(
        f" written by slipmj import from {relative.replace(os.sep, '/')}: that file is "
        "attached as it is, its names prefixed with 'gripper/'; slipmj adds the held object, "
        "its free joint, the contact options, the grasp keyframe, sensors and cameras "
    )
    root.insert(0, comment)
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode") + "\n"


def _after(root, names) -> int:
    last = -1
    for i, child in enumerate(list(root)):
        if child.tag in names:
            last = i
    return last + 1


def _fmt(values) -> str:
    return " ".join(f"{float(v):.9g}" for v in values)


def description(plan: Plan, name: str, drives: dict[str, str], solvers=None) -> dict:
    """The scene description (YAML fields of docs/scenes.md) of the wrapper."""
    pads: list[dict[str, object]] = []
    for c in plan.pads:
        if c.name:
            pads.append({"geom": f"{PREFIX}{c.name}"})
        else:
            pads.append({"body": f"{PREFIX}{c.body}", "index": c.index})
    share = 1.0 / len(plan.actuators)
    return {
        "name": name,
        "gripper": f"{plan.model_name}, imported from {plan.path.name} by slipmj import",
        "model": "scene.xml",
        "object": {"body": "object", "joint": "object_free"},
        "slip": [0, 0, -1],
        "contacts": "geoms",
        "pads": pads,
        "grip": [
            {"actuator": f"{PREFIX}{a.name}", "share": share, "drive": drives[a.name]}
            for a in plan.actuators
        ],
        "keyframe": "grasp",
        "cameras": ["closeup", "side"],
        "mark_site": "object_mark",
        "cross_slip_friction": "equal",
        "solvers": plan.solvers() if solvers is None else solvers,
        "pad_contact": PAD_CONTACT,
    }


def write(plan: Plan, out: str | pathlib.Path, name: str) -> list[str]:
    """Writes ``out/scene.xml`` and ``out/scene.yaml``, loads them through slipmj's checks
    (which refuse what cannot work, one line), chooses each servo's drive (module doc) and
    returns the report's lines: what was read, what was chosen and why."""
    from slipmj.gripper import model as mm

    out = check_output_folder(pathlib.Path(out))
    check_out(out)
    out.mkdir(parents=True, exist_ok=True)
    drives = {a.name: "target" for a in plan.actuators}
    index = _write_scene(plan, out, name, drives, mm)
    lines = report(plan)
    forced = None
    if index.grip_max < NEEDED_FORCE and any(a.law.servo for a in plan.actuators):
        reach, target = index.grip_max, drives
        drives = {a.name: "force" if a.law.servo else "target" for a in plan.actuators}
        forced = _write_scene(plan, out, name, drives, mm)
        if forced.grip_max > reach * (1 + 1e-6):
            index = forced
            lines.append(
                f"drive: force: driven by its target the servo presses the pads with at most "
                f"{reach:.4g} N at the grasp (below {NEEDED_FORCE:g} N), as a force actuator "
                f"within its forcerange with up to {index.grip_max:.4g} N"
            )
        else:  # its force range is the limit either way: keep the servo as it is
            drives, forced = target, None
            index = _write_scene(plan, out, name, drives, mm)
    if forced is None:
        lines.append(
            f"drive: target: driven by their targets the actuators press the pads with up to "
            f"{index.grip_max:.4g} N at the grasp"
        )
    lines += summary_lines(index)
    dropped = _drop_failing_solvers(plan, out, name, drives, mm)
    lines += dropped
    lines.append(f"wrote {out / 'scene.xml'} and {out / 'scene.yaml'}")
    return lines


#: The step a contact solver is tried at (s): the soft pads need a finer one (rung L1's).
SOLVER_STEP = {"soft": 2.5e-4}


def _drop_failing_solvers(plan, out, name, drives, mm) -> list[str]:
    """Tries every contact solver of the recipe; the ones the checks refuse on this
    gripper are left out of the description, each with the reason (one line)."""
    from slipmj.errors import SlipmjError
    from slipmj.gripper.settings import GripperSettings

    kept, lines = plan.solvers(), []
    for contact in plan.solvers():
        if contact == "noslip":
            continue
        settings = GripperSettings(
            scene=str(out / "scene.yaml"), contact=contact, timestep=SOLVER_STEP.get(contact)
        )
        try:
            mm.load_model(settings=settings)
        except SlipmjError as err:
            del kept[contact]
            reason = str(err).split(": ", 2)[-1]
            lines.append(f"contact solver {contact!r} left out: {reason}")
    if len(kept) < len(plan.solvers()):
        atomic_write(out / "scene.yaml", _yaml(description(plan, name, drives, kept)))
    return lines


def summary_lines(index) -> list[str]:
    """The force map and the watched geoms of a loaded scene, one line each."""
    computed = index.computed_map
    gains = ", ".join(f"{g:.6g}" for g in computed.effort_gain)
    load = np.abs(computed.load_gain @ index.direction).max(initial=0.0)
    lines = [
        f"force map at the grasp: {gains} N of pad force per unit of actuator force, "
        f"{computed.offset:.4g} N at zero force (springs, the fingers' weight), "
        f"{load:.3g} N per N of friction along the slip"
        + (" (the identity: runs command the actuators directly)" if not index.mapped else ""),
        f"the pads can be made to press {index.grip_min:.4g} to {index.grip_max:.4g} N; "
        f"finger masses {', '.join(f'{1e3 * m:.4g} g' for m in sorted(set(index.finger_masses)))}",
    ]
    if index.strays:
        lines.append("watched (not pads): " + "; ".join(label for _, label in index.strays))
    return lines


#: The first line of every file the import writes: a file without it is the user's own,
#: and the import does not write over it.
MARK = "written by slipmj import"


def check_out(out: pathlib.Path) -> None:
    """Refuses to write over a scene.xml or scene.yaml the import did not write."""
    for name in ("scene.xml", "scene.yaml"):
        path = out / name
        if path.is_symlink() or (path.exists() and not path.is_file()):
            raise GripperImportError(f"{path}: not a plain file: the import writes only files")
        if path.is_file():
            head = path.read_bytes()[:400].decode("utf-8", errors="replace")
            if MARK not in head:
                raise GripperImportError(
                    f"{path}: exists and was not written by slipmj import: give another --out"
                )


def _write_scene(plan, out, name, drives, mm):
    atomic_write(out / "scene.xml", wrapper_xml(plan, out))
    atomic_write(out / "scene.yaml", _yaml(description(plan, name, drives)))
    from slipmj.gripper import scene as sc

    return mm.load(scene=sc.load(out / "scene.yaml")).index


def _yaml(raw: dict) -> str:
    import yaml

    head = (
        "# slipmj scene description (docs/scenes.md), written by slipmj import: the gripper's\n"
        "# own file is attached as it is by scene.xml.\n"
    )
    return head + yaml.safe_dump(raw, sort_keys=False, default_flow_style=None, width=88)


def report(plan: Plan) -> list[str]:
    """What the import read, one line each."""
    lines = [
        f"gripper {plan.model_name!r} from {plan.path}",
        f"closing axis {_vec(plan.closing)}, approach axis {_vec(plan.approach)}, slip along "
        f"{_vec(plan.slip)} (the gripper's frame); object {1e3 * plan.width:.4g} mm wide",
    ]
    for a in plan.actuators:
        lines.append(f"actuator {a.name!r}: {a.law.describe()}")
    for c in plan.candidates:
        what = (
            "pad (touches the object at the grasp)"
            if c.pad
            else (
                f"not a pad: {1e3 * c.gap:.3g} mm off the object at the grasp (watched during runs)"
            )
        )
        lines.append(f"geom {c.label()} on side {'+' if c.side > 0 else '-'}: {what}")
    return lines


def _vec(v) -> str:
    return "[" + " ".join(f"{x:.3g}" for x in v) + "]"
