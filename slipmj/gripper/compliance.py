"""A compliant finger (``GripperSettings.finger_stiffness``) and an off-centre load
(``GripperSettings.com_offset``): the two edits of a scene that the realism ladder's L3
rung makes (docs/ladder-physics.md).

**Finger spring.** A pad body welded to a finger carriage that slides on a joint (the
``patch`` scene) gets a slide joint of its own, along the carriage's axis, with stiffness
k = ``finger_stiffness`` (N/m) and damping ``c = 2 sqrt(k m_r)`` (N s/m), ``m_r`` the
reduced mass of carriage and pad (damping ratio 1 of their relative motion): the
actuator pushes the carriage, the spring pushes the pad, the pad presses the object. Its
static deflection under a pad force F is F / k (a test checks it). The keyframe is given
that deflection for its own squeeze, and :func:`preload` sets it for any force before a
run, so the grasp starts in equilibrium. MuJoCo's Euler integrator treats damping
implicitly but stiffness explicitly, so a spring faster than the step is refused:
``sqrt(k / m_r) dt`` must stay at most ``MAX_OMEGA_DT``.

**Centre of mass.** A free object's inertial frame is moved by ``com_offset`` (m) along
``cross(slip, n)``, n the first pad's contact normal: in the pad plane, perpendicular to
the slip. Its inertia about the centre of mass is kept (the load, not the box, moves).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from slipmj.errors import InputError
from slipmj.gripper import model_files

#: Name prefix of the finger-spring joints slipmj adds.
SPRING_PREFIX = "slipmj_finger_spring_"
#: The largest ``omega dt`` accepted for a finger spring (-): explicit stiffness in
#: MuJoCo's Euler step is stable below 2; 1 keeps a margin.
MAX_OMEGA_DT = 1.0


def add_finger_springs(spec: mujoco.MjSpec, pad_bodies: list, stiffness: float, where) -> None:
    """Adds a spring joint to each pad body (``mjsBody``), refusing bodies that are not
    welded to a carriage on a slide joint. The keyframes' qpos (positional) are rebuilt by
    joint name, the new joints at 0."""
    before = model_files.compile_spec(spec)
    keys = {
        k.name: {
            before.joint(j).name: _joint_qpos(before, before.key_qpos[i], j)
            for j in range(before.njnt)
        }
        for i, k in enumerate(spec.keys)
    }
    for body in pad_bodies:
        if body.first_joint() is not None:
            raise InputError(
                f"finger_stiffness: {where}: pad body {body.name!r} moves on its own joint; "
                "a finger spring needs pad bodies welded to a sliding carriage (scene 'patch')"
            )
        carriage = body.parent
        joint = carriage.first_joint() if carriage is not None else None
        if joint is None or joint.type != mujoco.mjtJoint.mjJNT_SLIDE:
            raise InputError(
                f"finger_stiffness: {where}: pad body {body.name!r} is not carried by a "
                "body on a slide joint (scene 'patch' has one)"
            )
        m_r = body.mass * carriage.mass / (body.mass + carriage.mass)
        body.add_joint(
            name=f"{SPRING_PREFIX}{body.name}",
            type=mujoco.mjtJoint.mjJNT_SLIDE,
            axis=list(joint.axis),
            stiffness=[stiffness, 0.0, 0.0],
            damping=[2.0 * math.sqrt(stiffness * m_r), 0.0, 0.0],
        )
    after = model_files.compile_spec(spec)
    for k in spec.keys:
        old = keys[k.name]
        k.qpos = np.concatenate(
            [old.get(after.joint(j).name, np.zeros(1)) for j in range(after.njnt)]
        ).tolist()


def _joint_qpos(model: mujoco.MjModel, qpos: np.ndarray, j: int) -> np.ndarray:
    start = int(model.jnt_qposadr[j])
    size = {0: 7, 1: 4}.get(int(model.jnt_type[j]), 1)  # free, ball, else one
    return np.array(qpos[start : start + size])


@dataclass(frozen=True)
class Springs:
    """The finger springs of a compiled model: per spring, its qpos address, its
    carriage's qpos address, its stiffness (N/m) and the spring force per newton of the
    grip's total actuator force (-), from the actuator's moment on the carriage."""

    qpos: tuple[int, ...]
    carriage_qpos: tuple[int, ...]
    stiffness: tuple[float, ...]
    per_newton: tuple[float, ...]

    @staticmethod
    def of(model: mujoco.MjModel, grip: tuple[int, ...], shares: tuple[float, ...]) -> Springs:
        qpos, carriage, k, per = [], [], [], []
        data = mujoco.MjData(model)
        for j in range(model.njnt):
            if not model.joint(j).name.startswith(SPRING_PREFIX):
                continue
            parent = int(model.body_parentid[model.jnt_bodyid[j]])
            cj = int(model.body_jntadr[parent])
            # the carriage joint's generalised force per newton of total grip force
            data.ctrl[:] = 0.0
            data.act[:] = 0.0
            for a, s in zip(grip, shares):
                data.ctrl[a] = s
                if model.actuator_actadr[a] >= 0:
                    data.act[model.actuator_actadr[a]] = s
            mujoco.mj_forward(model, data)
            qpos.append(int(model.jnt_qposadr[j]))
            carriage.append(int(model.jnt_qposadr[cj]))
            k.append(float(model.jnt_stiffness[j]))
            per.append(float(data.qfrc_actuator[model.jnt_dofadr[cj]]))
        return Springs(tuple(qpos), tuple(carriage), tuple(k), tuple(per))

    def __bool__(self) -> bool:
        return bool(self.qpos)

    def deflections(self, force) -> list:
        """Each spring's static deflection (m, along the carriage's axis, negative: the
        pad pushed back) under a total grip force ``force`` (N, scalar or ``(n,)``)."""
        return [-p * np.asarray(force, float) / k for p, k in zip(self.per_newton, self.stiffness)]


def preload(qpos: np.ndarray, springs: Springs, force) -> None:
    """Sets ``qpos`` (``(n, nq)``, written in place) so each spring carries its static
    share of ``force`` (N, ``(n,)``), the pads staying where they are: the spring's
    deflection moves to the new one and its carriage by the opposite amount."""
    for q, c, x in zip(springs.qpos, springs.carriage_qpos, springs.deflections(force)):
        change = x - qpos[:, q]
        qpos[:, q] = x
        qpos[:, c] -= change


def check_springs(model: mujoco.MjModel, springs: Springs, where) -> None:
    """Refuses springs too fast for the step (``MAX_OMEGA_DT``)."""
    dt = float(model.opt.timestep)
    for q in springs.qpos:
        j = int(np.flatnonzero(model.jnt_qposadr == q)[0])
        pad = int(model.jnt_bodyid[j])
        carriage = int(model.body_parentid[pad])
        m_p, m_c = float(model.body_mass[pad]), float(model.body_mass[carriage])
        k = float(model.jnt_stiffness[j])
        omega = math.sqrt(k * (m_p + m_c) / (m_p * m_c))
        if omega * dt > MAX_OMEGA_DT:
            raise InputError(
                f"finger_stiffness: {where}: {k:g} N/m on {m_p * 1e3:g} g pad and "
                f"{m_c * 1e3:g} g carriage rings at {omega:.4g} rad/s, too fast for the "
                f"{dt:g} s step (omega dt {omega * dt:.3g} > {MAX_OMEGA_DT:g}): give a "
                "smaller timestep or a softer finger"
            )


def offset_direction(direction: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """The unit vector in the pad plane perpendicular to the slip: ``cross(slip, n)``."""
    v = np.cross(direction, normal)
    return v / np.linalg.norm(v)
