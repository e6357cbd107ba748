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
and the friction on the bar is ``mu f_n``. MuJoCo's contact friction is not used for
it: the pads are frictionless (condim 1) and Coulomb friction acts through the
frictionloss of ``bar_slide``, which the simulation sets every step to
``mu_eff * (measured pad normal force sum)`` (``mu_eff`` = mu sliding, mu_static stuck).
"""

from __future__ import annotations

import importlib.resources
import pathlib
from dataclasses import dataclass

import mujoco
import numpy as np

from slipmj.errors import InputError, ModelError

#: The model files ship inside the package (``slipmj/models/gripper/``, package data;
#: the repository's top-level ``models/`` is a link to ``slipmj/models/``), so a wheel or
#: a non-editable install carries them. They are read through importlib.resources.
MODEL_FILES = importlib.resources.files("slipmj") / "models" / "gripper"
SCENE_FILE = "scene.xml"
GRIPPER_FILE = "gripper.xml"

#: Time step of scene.xml (s); accuracy study in the README.
DEFAULT_TIMESTEP = 1e-4  # (s)
#: Contact and friction time constants are this many time steps (refsafe's floor is 2).
TIMECONST_STEPS = 2.0  # (-)

BAR_JOINT = "bar_slide"
BAR_BODY = "bar"
GRIP_ACTUATOR = "grip"
PAD_GEOMS = ("pad_left", "pad_right")
PAD_SENSORS = ("pad_left_force", "pad_right_force")
FINGER_JOINTS = ("finger_left_slide", "finger_right_slide")
CAMERAS = ("side", "front")
#: Site on the bar at the pads' centre height at t = 0 (the initial contact).
BAR_MARK_SITE = "bar_mark"


def load_model(path: str | pathlib.Path | None = None, *,
               timestep: float | None = None) -> mujoco.MjModel:
    """Compiles the scene (or the MJCF file ``path``) and optionally changes its time step.

    Args:
      path: an MJCF file, or None for the packaged scene (``scene.xml``, which includes
        ``gripper.xml``).
      timestep: new ``opt.timestep`` in s, or None to keep the file's. The contact and
        friction time constants (``solref[0]``) follow it as ``TIMECONST_STEPS`` steps,
        the stiffest setting that MuJoCo's ``refsafe`` accepts.

    Raises:
      ModelError: the file cannot be read or compiled.
    """
    try:
        if path is None:
            assets = {name: (MODEL_FILES / name).read_bytes() for name in (GRIPPER_FILE,)}
            model = mujoco.MjModel.from_xml_string((MODEL_FILES / SCENE_FILE).read_text(), assets)
        else:
            model = mujoco.MjModel.from_xml_path(str(path))
    except (OSError, ValueError) as err:  # mujoco reports XML and compile errors as ValueError
        where = path if path is not None else f"the packaged {SCENE_FILE}"
        raise ModelError(f"{where}: cannot load the MuJoCo model ({str(err).strip()})") from None
    if timestep is not None:
        if not (timestep > 0 and np.isfinite(timestep)):
            raise InputError(f"timestep: expected a number > 0 s, got {timestep!r}")
        model.opt.timestep = float(timestep)
        tc = TIMECONST_STEPS * float(timestep)
        for name in PAD_GEOMS:
            _id(model, mujoco.mjtObj.mjOBJ_GEOM, name)
            model.geom(name).solref[0] = tc
        if _has(model, mujoco.mjtObj.mjOBJ_JOINT, BAR_JOINT):
            model.dof_solref[model.joint(BAR_JOINT).dofadr[0], 0] = tc
    return model


def load_spec() -> mujoco.MjSpec:
    """The packaged scene as an editable ``MjSpec`` (compile it with ``spec.compile()``)."""
    include = {GRIPPER_FILE: (MODEL_FILES / GRIPPER_FILE).read_bytes()}
    return mujoco.MjSpec.from_string((MODEL_FILES / SCENE_FILE).read_text(), include=include)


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
      grip: actuator id of ``grip``.
      pad_sensor_adr: sensordata address of each pad's contact sensor (found, fx, fy, fz).
      usable_slip: slip (m) at which the bar's top end passes the pads' upper edges;
        beyond it the bar leaves the grasp (``dropped``).
    """

    bar_qpos: int
    bar_dof: int
    grip: int
    pad_sensor_adr: tuple[int, int]
    usable_slip: float

    @classmethod
    def of(cls, model: mujoco.MjModel) -> GripperIndex:
        joint = _id(model, mujoco.mjtObj.mjOBJ_JOINT, BAR_JOINT)
        grip = _id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, GRIP_ACTUATOR)
        adr = tuple(
            int(model.sensor_adr[_id(model, mujoco.mjtObj.mjOBJ_SENSOR, s)]) for s in PAD_SENSORS
        )
        data = mujoco.MjData(model)
        mujoco.mj_kinematics(model, data)
        bar_geom = _id(model, mujoco.mjtObj.mjOBJ_GEOM, BAR_BODY)
        bar_top = data.geom_xpos[bar_geom, 2] + model.geom_size[bar_geom, 2]
        pad_top = max(
            data.geom_xpos[g, 2] + model.geom_size[g, 2]
            for g in (_id(model, mujoco.mjtObj.mjOBJ_GEOM, p) for p in PAD_GEOMS)
        )
        return cls(
            bar_qpos=int(model.jnt_qposadr[joint]),
            bar_dof=int(model.jnt_dofadr[joint]),
            grip=grip,
            pad_sensor_adr=adr,  # type: ignore[arg-type]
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


def friction_force(model: mujoco.MjModel, data: mujoco.MjData) -> float:
    """Friction force on the bar along the slip axis (frictionloss constraint), N."""
    return float(data.qfrc_constraint[model.joint(BAR_JOINT).dofadr[0]])
