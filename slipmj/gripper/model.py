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

:func:`load_model` builds the scene with a :class:`~slipmj.gripper.settings.GripperSettings`
(finger mass, contact solver, time step) as edits of its ``MjSpec``, and checks the pad
contacts' frame, on which the pairs' coefficient order depends (:func:`check_contact_frame`).
"""

from __future__ import annotations

import importlib.resources
import pathlib
from dataclasses import dataclass

import mujoco
import numpy as np

from slipmj.errors import ModelError
from slipmj.gripper.settings import GripperSettings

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


def load_model(path: str | pathlib.Path | None = None, *, timestep: float | None = None,
               settings: GripperSettings | None = None) -> mujoco.MjModel:
    """Compiles the scene (or the MJCF file ``path``) with the gripper's settings.

    Args:
      path: an MJCF file, or None for the packaged scene (``scene.xml``, which includes
        ``gripper.xml``).
      timestep: new ``opt.timestep`` in s, or None for the settings' (then the file's);
        it wins over ``settings.timestep``. The pairs' contact time constant
        (``solref[0]``) follows it as ``TIMECONST_STEPS`` steps, the stiffest setting
        that MuJoCo's ``refsafe`` accepts.
      settings: finger mass, contact solver and time step (:func:`apply_settings`);
        None = the defaults, which are what the packaged files say.

    Raises:
      ModelError: the file cannot be read or compiled, or the pad contacts' frame is not
        the one the pairs' friction order assumes.
    """
    settings = (settings or GripperSettings()).with_timestep(timestep)
    spec = load_spec(path)
    apply_settings(spec, settings)
    try:
        model = spec.compile()
    except ValueError as err:  # mujoco reports compile errors as ValueError
        where = path if path is not None else f"the packaged {SCENE_FILE}"
        raise ModelError(f"{where}: cannot compile the MuJoCo model ({str(err).strip()})") from None
    if _has(model, mujoco.mjtObj.mjOBJ_PAIR, PAD_PAIRS[0]):
        check_contact_frame(model)
    return model


def load_spec(path: str | pathlib.Path | None = None) -> mujoco.MjSpec:
    """The packaged scene (or the MJCF file ``path``) as an editable ``MjSpec``."""
    try:
        if path is None:
            include = {GRIPPER_FILE: (MODEL_FILES / GRIPPER_FILE).read_bytes()}
            return mujoco.MjSpec.from_string((MODEL_FILES / SCENE_FILE).read_text(),
                                             include=include)
        return mujoco.MjSpec.from_file(str(path))
    except (OSError, ValueError) as err:  # mujoco reports XML errors as ValueError
        where = path if path is not None else f"the packaged {SCENE_FILE}"
        raise ModelError(f"{where}: cannot load the MuJoCo model ({str(err).strip()})") from None


def apply_settings(spec: mujoco.MjSpec, settings: GripperSettings) -> None:
    """Edits ``spec`` for ``settings``: the fingers' mass, the contact solver's options and
    the time step with the pairs' time constant. Elements the file lacks (gripper.xml
    alone has no bar and no pairs) are left out; the defaults reproduce the packaged
    files exactly (a test checks it)."""
    solver = settings.solver
    spec.option.impratio = solver.impratio
    spec.option.noslip_iterations = solver.noslip_iterations
    for name in FINGER_BODIES:
        body = spec.body(name)
        if body is not None:
            body.mass = settings.finger_mass
            # a point-like finger: its inertia does not enter (it only slides); this keeps
            # the file's 1e-5 kg m^2 at 50 g
            body.inertia = [settings.finger_mass * 2e-4] * 3
    if settings.timestep is not None:
        spec.option.timestep = settings.timestep
    for name in PAD_PAIRS:
        pair = spec.pair(name)
        if pair is not None:
            pair.solref = [TIMECONST_STEPS * spec.option.timestep, pair.solref[1]]


def check_contact_frame(model: mujoco.MjModel) -> None:
    """Checks that each pad's contact has its first tangent along world y and its second
    along world z (the slip), the order of the pairs' ``[mu_y, mu_z]``.

    MuJoCo builds the contact frame from the geometry; squeezes the bar at the ``home``
    keyframe for a few steps and reads it. Raises ModelError otherwise.
    """
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_step(model, data, nstep=5)
    if data.ncon != len(PAD_PAIRS):
        step = model.opt.timestep
        # The packaged grasp holds up to 0.05 s steps and loses its pads from 0.1 s on
        # (measured): past the file's step, the step is the likely cause, so name it.
        hint = (f" at timestep {step:g} s: the step is too large for the grasp to settle "
                f"(the model's is {DEFAULT_TIMESTEP:g} s); give a smaller timestep (--dt, "
                "an experiment's dt)" if step > DEFAULT_TIMESTEP else "")
        raise ModelError(f"the pads make {data.ncon} contact(s) with the bar at the home "
                         f"keyframe, expected {len(PAD_PAIRS)}{hint}")
    for i in range(data.ncon):
        frame = np.asarray(data.contact[i].frame).reshape(3, 3)  # rows: normal, t1, t2
        if not (abs(abs(frame[0, 0]) - 1) < 1e-9 and abs(abs(frame[1, 1]) - 1) < 1e-9
                and abs(abs(frame[2, 2]) - 1) < 1e-9):
            raise ModelError(f"pad contact frame {frame.round(6).tolist()} is not (x, y, z): "
                             "the pairs' friction [mu_y, mu_z] would act on the wrong axes")


def scene_xml() -> str:
    """The packaged scene's MJCF text (what a run folder stores beside its results)."""
    return (MODEL_FILES / SCENE_FILE).read_text()


def _has(model, objtype, name) -> bool:
    return mujoco.mj_name2id(model, objtype, name) >= 0


def _id(model, objtype, name) -> int:
    i = mujoco.mj_name2id(model, objtype, name)
    if i < 0:
        raise ModelError(f"the model has no {objtype.name[6:].lower()} named {name!r}")
    return i


@dataclass(frozen=True)
class GripperIndex:
    """Addresses of the named elements in one compiled scene (resolved once).

    Attributes:
      bar_qpos, bar_dof: qpos and dof address of ``bar_slide``.
      grip: actuator id of ``grip``; grip_max: the top of its ctrlrange, N.
      pad_sensor_adr: sensordata address of each pad's contact sensor (found, fx, fy, fz).
      pairs: ids of the pad-bar contact pairs.
      finger_qpos, finger_dof: qpos and dof addresses of the finger slides.
      usable_slip: slip (m) at which the bar's top end passes the pad spheres' tops;
        beyond it the bar leaves the grasp (``dropped``).
    """

    bar_qpos: int
    bar_dof: int
    grip: int
    grip_max: float
    pad_sensor_adr: tuple[int, int]
    pairs: tuple[int, int]
    finger_qpos: tuple[int, int]
    finger_dof: tuple[int, int]
    usable_slip: float

    @classmethod
    def of(cls, model: mujoco.MjModel) -> GripperIndex:
        joint = _id(model, mujoco.mjtObj.mjOBJ_JOINT, BAR_JOINT)
        grip = _id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, GRIP_ACTUATOR)
        adr = tuple(
            int(model.sensor_adr[_id(model, mujoco.mjtObj.mjOBJ_SENSOR, s)]) for s in PAD_SENSORS
        )
        pairs = tuple(_id(model, mujoco.mjtObj.mjOBJ_PAIR, p) for p in PAD_PAIRS)
        fingers = [_id(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in FINGER_JOINTS]
        data = mujoco.MjData(model)
        mujoco.mj_kinematics(model, data)
        bar_geom = _id(model, mujoco.mjtObj.mjOBJ_GEOM, BAR_BODY)
        bar_top = data.geom_xpos[bar_geom, 2] + model.geom_size[bar_geom, 2]
        pad_top = max(  # geom_aabb: the geom's local bounding box (centre, half-sizes)
            data.geom_xpos[g, 2] + model.geom_aabb[g, 5]
            for g in (_id(model, mujoco.mjtObj.mjOBJ_GEOM, p) for p in PAD_GEOMS)
        )
        top = model.actuator_ctrlrange[grip, 1] if model.actuator_ctrllimited[grip] else np.inf
        return cls(
            bar_qpos=int(model.jnt_qposadr[joint]),
            bar_dof=int(model.jnt_dofadr[joint]),
            grip=grip,
            grip_max=float(top),
            pad_sensor_adr=adr,  # type: ignore[arg-type]
            pairs=pairs,  # type: ignore[arg-type]
            finger_qpos=tuple(int(model.jnt_qposadr[j]) for j in fingers),  # type: ignore[arg-type]
            finger_dof=tuple(int(model.jnt_dofadr[j]) for j in fingers),  # type: ignore[arg-type]
            usable_slip=float(bar_top - pad_top),
        )


# -- named accessors on one MjData (the batch path reads the same fields as columns) --


def slip(data: mujoco.MjData) -> float:
    """Slip distance of the bar relative to the pads, m (positive = down)."""
    return float(data.sensor("slip").data[0])


def slip_velocity(data: mujoco.MjData) -> float:
    """Slip velocity, m/s (positive = down)."""
    return float(data.sensor("slip_vel").data[0])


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
