"""The MuJoCo model of the paper's plant: two force-controlled fingers holding a bar.

The MJCF lives in ``slipmj/models/gripper/`` (package data; ``models/`` in the repository
links to it) (``gripper.xml`` the robot, ``scene.xml`` the bar,
floor, cameras, sensors and the ``home`` keyframe); its README derives every number.
This module loads it and reads it through names, never raw indices:

* ``bar_slide``: the bar's vertical slide joint, axis pointing *down*, so its qpos is
  the slip distance (m) and its qvel the slip velocity (m/s), positive along gravity.
* ``grip``: one actuator on the fixed tendon ``grip`` (coefficient 0.5 on each finger
  slide), so ``ctrl`` and the actuator force are the paper's total normal force f_n (N)
  and each pad pushes f_n / 2.
* ``pad_left_force`` / ``pad_right_force``: contact sensors (net force of each pad on
  the bar, world frame; ``found, fx, fy, fz``): |fx| is the measured normal force.

Friction convention (see the README): f_n is the *sum* of the two pads' normal forces,
and the friction on the bar is ``mu f_n``. It is MuJoCo's own contact friction: each pad
is a sphere that touches the bar only through an explicit condim-3 ``<pair>``
(``pad_left_bar``, ``pad_right_bar``), whose friction coefficient the simulation writes
per step (:mod:`slipmj.gripper.friction`); the bar's joint has no frictionloss and no
code applies a friction force.

:func:`load_model` builds a scene (:mod:`slipmj.gripper.scene`: the bar by default) with a
:class:`~slipmj.gripper.settings.GripperSettings` (finger mass, contact solver, time step,
the ladder's mechanisms) as edits of its ``MjSpec``; the scene's index, computed from the
compiled model, checks the pad contacts' frames and finds which of a pair's coefficients
lies along the slip.
"""

from __future__ import annotations

import importlib.resources
import math
import pathlib
from dataclasses import dataclass

import mujoco
import numpy as np

from slipmj.errors import InputError, ModelError, one_line
from slipmj.gripper import compliance, model_files, soft_contact
from slipmj.gripper import scene as sc
from slipmj.gripper.scene import Scene
from slipmj.gripper.settings import TIGHT, GripperSettings

#: The model files ship inside the package (``slipmj/models/gripper/``, package data;
#: the repository's top-level ``models/`` is a link to ``slipmj/models/``), so a wheel or
#: a non-editable install carries them. They are read through importlib.resources.
MODEL_FILES = importlib.resources.files("slipmj") / "models" / "gripper"
SCENE_FILE = "scene.xml"
GRIPPER_FILE = "gripper.xml"

#: Time step of scene.xml (s); accuracy and speed study in the README ("Speed").
DEFAULT_TIMESTEP = 1e-3  # (s)
#: Contact and friction time constants are this many time steps (refsafe's floor is 2).
TIMECONST_STEPS = 2.0  # (-)

BAR_JOINT = "bar_slide"
BAR_BODY = "bar"
GRIP_ACTUATOR = "grip"
PAD_GEOMS = ("pad_left", "pad_right")
#: The explicit contact pairs pad-bar, one per pad (scene.xml), in PAD_GEOMS order.
PAD_PAIRS = ("pad_left_bar", "pad_right_bar")
FINGER_BODIES = ("finger_left", "finger_right")
PAD_SENSORS = ("pad_left_force", "pad_right_force")
FINGER_JOINTS = ("finger_left_slide", "finger_right_slide")
CAMERAS = ("side", "front", "closeup")
#: Site on the bar at the pads' centre height at t = 0 (the initial contact).
BAR_MARK_SITE = "bar_mark"


@dataclass(frozen=True)
class Loaded:
    """A compiled scene and its index (:class:`~slipmj.gripper.scene.SceneIndex`: the
    object, pads, actuators and slip resolved against the model and checked), made once by
    :func:`load` and handed to whatever steps, renders or reads it."""

    model: mujoco.MjModel
    index: sc.SceneIndex
    settings: GripperSettings


def load_model(
    *,
    timestep: float | None = None,
    settings: GripperSettings | None = None,
    scene: str | pathlib.Path | Scene | None = None,
) -> mujoco.MjModel:
    """The model of :func:`load` (same arguments), for a caller that needs no index."""
    return load(timestep=timestep, settings=settings, scene=scene).model


def load(
    *,
    timestep: float | None = None,
    settings: GripperSettings | None = None,
    scene: str | pathlib.Path | Scene | None = None,
) -> Loaded:
    """Compiles a scene with the gripper's settings, and resolves its index once.

    Args:
      timestep: new ``opt.timestep`` in s, or None for the settings' (then the file's);
        it wins over ``settings.timestep``. The pad contacts' time constant
        (``solref[0]``) follows it as ``TIMECONST_STEPS`` steps, the stiffest setting
        that MuJoCo's ``refsafe`` accepts.
      settings: finger mass, contact solver, time step and scene (:func:`apply_settings`);
        None = the defaults, which are what the packaged files say.
      scene: a :class:`~slipmj.gripper.scene.Scene`, a shipped scene's short name or a
        description / MJCF file; None = ``settings.scene`` (default the bar).

    Returns:
      The model, its index (of the model as returned: after the centre-of-mass offset and
      the soft pads) and the settings it was built with (the timestep given included).

    Raises:
      ModelError: the file cannot be read or compiled, or the scene description does not
        fit the model (:class:`~slipmj.gripper.scene.SceneError`, one line).
    """
    settings = (settings or GripperSettings()).with_timestep(timestep)
    described = sc.resolve(scene if scene is not None else settings.scene)
    spec = described.spec()
    apply_settings(spec, settings, described)
    model = _compile(spec, described.model_path)
    check_timestep(float(model.opt.timestep), described.model_path)
    index = sc.SceneIndex.of(model, described, check=False)
    if settings.finger_stiffness is not None:
        springs = compliance.Springs.of(model, index.grip, index.shares)
        compliance.check_springs(model, springs, described.name)
        # the keyframe starts in equilibrium: each spring deflected by its share of the
        # keyframe's squeeze
        squeeze = sum(float(model.key_ctrl[index.keyframe, a]) for a in index.grip)
        compliance.preload(model.key_qpos[index.keyframe : index.keyframe + 1], springs, squeeze)
    index = sc.SceneIndex.of(model, described)  # refuses a description that does not fit
    _check_ladder_settings(settings, index)
    if settings.com_offset != 0.0:
        _check_com_offset(model, index, settings.com_offset)
        shift = compliance.offset_direction(index.direction, index.pad_normals[0])
        model.body_ipos[index.object_body] += settings.com_offset * shift
        try:
            mujoco.mj_setConst(model, mujoco.MjData(model))
        except mujoco.FatalError as err:  # MuJoCo's own refusal, as one line
            raise InputError(
                f"com_offset: {settings.com_offset:g} m: MuJoCo cannot set up the moved "
                f"centre of mass ({one_line(err)})"
            ) from None
    _apply_pads(model, settings, described)
    if settings.com_offset != 0.0 or settings.soft:  # the index of the model as it now is
        index = sc.SceneIndex.of(model, described)
    return Loaded(model, index, settings)


def scene_timestep(scene: str | pathlib.Path | Scene | None = None) -> float:
    """The timestep the scene's MJCF gives (``option/timestep``), s, read by parsing its
    files without compiling the model (so no load check runs). None: the bar.

    Raises:
      ModelError: the files cannot be read, or the timestep is not a number > 0.
    """
    described = sc.resolve(scene)
    files = described.files()
    digest = files.digest()
    step = _SCENE_STEPS.get(digest)
    if step is None:
        try:
            if not described.shipped:
                model_files.vet(files)
            step = float(files.spec().option.timestep)
        except ModelError as err:
            raise described.fail("model", str(err)) from None
        check_timestep(step, described.model_path)
        _SCENE_STEPS[digest] = step
    return step


#: Scene timesteps by the digest of the files read (parsing is the cost).
_SCENE_STEPS: dict[str, float] = {}


def check_timestep(step: float, where) -> None:
    """Refuses a timestep that is not a finite number > 0 (MuJoCo accepts 0 and
    negative steps and then never advances), naming ``where`` it came from."""
    if not (math.isfinite(step) and step > 0):
        raise ModelError(
            f"{where}: option timestep {step:g}: expected a number > 0 s (the physics "
            "step; slipmj's scenes use 1e-3)"
        )


def _check_com_offset(model: mujoco.MjModel, index: sc.SceneIndex, offset: float) -> None:
    """Refuses a centre of mass moved beyond the object's own geoms (farther from its
    body frame than any point of them): no rigid object has its mass outside itself."""
    geoms = range(model.ngeom)
    reach = max(
        (
            float(np.linalg.norm(model.geom_pos[g]) + model.geom_rbound[g])
            for g in geoms
            if model.geom_bodyid[g] == index.object_body
        ),
        default=0.0,
    )
    if not (math.isfinite(offset) and abs(offset) <= reach):
        raise InputError(
            f"com_offset: {offset:g} m puts the centre of mass outside the object "
            f"(its geoms reach {reach:.3g} m from its body frame): expected at most "
            f"{reach:.3g} m in magnitude"
        )


def _check_ladder_settings(settings: GripperSettings, index: sc.SceneIndex) -> None:
    """Refuses the ladder's settings on a scene that cannot carry them (one line)."""
    name = index.scene.name
    if settings.slip_sensor == "tactile" and not index.tactile:
        raise InputError(
            f"slip_sensor: scene {name!r} declares no tactile sensors (its scene.yaml "
            "'tactile' list; scene 'patch' has them): expected 'state'"
        )
    if settings.com_offset != 0.0 and not index.free:
        raise InputError(
            f"com_offset: scene {name!r} holds its object on a slide joint, which cannot "
            "turn: expected 0 (or a free-object scene: patch, jaws)"
        )


def _apply_pads(model: mujoco.MjModel, settings: GripperSettings, scene: Scene) -> None:
    """With a soft contact, the pads' stated stiffness and damping as solref/solimp, and
    their friction rows resolved or regularised (:mod:`slipmj.gripper.soft_contact`; it
    needs the compiled inverse weights)."""
    if not settings.soft:
        return
    names = [n for p in scene.description.pads for n in p.pairs]
    pairs = [i for n in names if (i := mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_PAIR, n)) >= 0]
    geoms = []
    if scene.description.contacts == "geoms":
        body = _id(model, mujoco.mjtObj.mjOBJ_BODY, scene.description.object.body)
        geoms = [(_id(model, mujoco.mjtObj.mjOBJ_GEOM, name), body) for name in scene.pad_names()]
    mass = finger_mass(model, settings, scene)
    stiffness, damping = settings.pad(mass)
    soft_contact.apply(model, stiffness, damping, mass, pairs, geoms, settings.pad_friction)


def finger_mass(model: mujoco.MjModel, settings: GripperSettings, scene: Scene) -> float:
    """Each finger's mass in the built model, kg: the setting, or the mean of the model's
    own pad-carrying bodies."""
    if settings.finger_mass is not None:
        return settings.finger_mass
    geoms = [_id(model, mujoco.mjtObj.mjOBJ_GEOM, n) for n in scene.pad_names()]
    bodies = sorted({int(model.geom_bodyid[g]) for g in geoms})
    return float(np.mean([model.body_mass[b] for b in bodies]))


def _compile(spec: mujoco.MjSpec, where) -> mujoco.MjModel:
    try:
        with sc.attached_options():
            return model_files.compile_spec(spec)
    except ValueError as err:  # mujoco reports compile errors as ValueError
        raise ModelError(f"{where}: cannot compile the MuJoCo model ({one_line(err)})") from None


def apply_settings(spec: mujoco.MjSpec, settings: GripperSettings, scene: Scene) -> None:
    """Edits ``spec`` (``scene``'s) for ``settings``: the fingers' mass where it is given
    (the bodies carrying the pads; their inertia scaled with it; else the model's own), the
    contact solver's options (the scene's solver table, tightened with ``solver="tight"``),
    the pads' contact settings of a published gripper's scene (``pad_contact``) and the time
    step with the pad contacts' time constant. The defaults reproduce the packaged files
    exactly (a test checks it)."""
    solver = scene.solver(settings.contact)
    d = scene.description
    pads = [spec.geom(name) for name in scene.pad_names()]
    fingers = list({id(g.parent): g.parent for g in pads}.values())
    pairs = [spec.pair(n) for p in d.pads for n in p.pairs]
    geoms = pads if d.contacts == "geoms" else []
    if geoms:  # the pad's coefficient, solref and solimp are the contact's
        top = max(g.priority for g in spec.body(d.object.body).geoms)
        for g in geoms:
            g.priority = max(g.priority, top + 1)
            if d.pad_contact is not None:  # the scene's recipe for a published gripper
                g.condim = d.pad_contact.condim
                g.friction = [g.friction[0], d.pad_contact.torsion, g.friction[2]]
                g.solimp = [*d.pad_contact.solimp, *g.solimp[3:]]
    spec.option.impratio = solver.impratio
    spec.option.noslip_iterations = solver.noslip_iterations
    if solver.noslip_tolerance is not None:
        spec.option.noslip_tolerance = solver.noslip_tolerance
    if settings.solver == "tight":  # the solver-sensitivity check (settings.TIGHT)
        spec.option.iterations *= TIGHT.iterations
        spec.option.tolerance = min(TIGHT.tolerance, spec.option.tolerance)
        spec.option.noslip_iterations *= TIGHT.noslip_iterations
        # never looser than the scene's own (the free scenes state 1e-14)
        spec.option.noslip_tolerance = min(TIGHT.noslip_tolerance, spec.option.noslip_tolerance)
    for body in fingers if settings.finger_mass is not None else ():  # else the model's
        if body is not None and body.mass != settings.finger_mass:
            # the finger's inertia scales with its mass (for a sliding finger it does not
            # enter; for a hinged jaw its effective mass at the pad does)
            scale = settings.finger_mass / body.mass if body.mass > 0 else 1.0
            body.inertia = [x * scale for x in body.inertia]
            body.mass = settings.finger_mass
    if settings.com_offset != 0.0 and scene is not None:
        # load_model moves the object's centre of mass after compiling: a body compiled as
        # "simple" (inertial frame = body frame) would refuse that
        body = spec.body(scene.description.object.body)
        if body is not None:
            body.simple = 0  # MJCF's simple="false"
    if settings.finger_stiffness is not None:
        compliance.add_finger_springs(spec, fingers, settings.finger_stiffness, scene.name)
    if settings.timestep is not None:
        spec.option.timestep = settings.timestep
    for item in (*pairs, *geoms):
        if item is not None:
            item.solref = [TIMECONST_STEPS * spec.option.timestep, item.solref[1]]


def _id(model, objtype, name) -> int:
    i = mujoco.mj_name2id(model, objtype, name)
    if i < 0:
        raise ModelError(f"the model has no {objtype.name[6:].lower()} named {name!r}")
    return i


# -- named accessors on one MjData (the batch path reads the same fields as columns) --


def slip(data: mujoco.MjData) -> float:
    """Slip distance of the bar relative to the pads, m (positive = down)."""
    return float(data.sensor("slip").data[0])


def grip_force(data: mujoco.MjData) -> float:
    """Applied total normal force f_n of the actuator (after its lag), N."""
    return float(data.sensor("grip_force").data[0])


def pad_normal_forces(data: mujoco.MjData) -> np.ndarray:
    """Measured contact normal force of each pad on the bar, N, shape (2,)."""
    return np.array([abs(data.sensor(s).data[1]) for s in PAD_SENSORS])


def pad_friction_forces(data: mujoco.MjData) -> np.ndarray:
    """Friction force of each pad on the bar along world z, N, shape (2,) (positive =
    upwards, against the slip)."""
    return np.array([data.sensor(s).data[3] for s in PAD_SENSORS])


def friction_force(data: mujoco.MjData) -> float:
    """Total friction force of the pads on the bar, N (positive = upwards, against the
    slip; a held bar of mass m gets m g)."""
    return float(pad_friction_forces(data).sum())
