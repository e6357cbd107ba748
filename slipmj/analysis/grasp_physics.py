"""The measured quantities behind the free-object rungs' findings (docs/ladder-physics.md),
each against its closed form or the solver-free check:

* **torsion**: the torque about the pads' normal at which a squeezed block starts to turn,
  found by bisection in MuJoCo (the stuck settings), against ``f_n sqrt((mu r)^2 +
  mu_t^2)`` (four points per pad at lever ``r``, torsional coefficient ``mu_t``) and the
  solver-free check (:mod:`slipmj.core.holdable`), at mu and at mu_static;
* **twist**: gravity's torque about the pads' normal through their centre on an
  off-centre block during a run, against ``m g (e cos(theta) - (d + s) sin(theta))``
  (``e`` the centre of mass's offset, ``d`` its depth below the pads at the start, ``s``
  the slip along the block, ``theta`` its turn) and with the pads' own drift across the
  block ``y_c``: ``m g ((e + y_c) cos(theta) - (d + s) sin(theta))``;
* **tactile**: what the tactile sensor reports against the slip at the pads' centre
  (signed), and the sideways slip at the pad points (``omega x lever`` across the slip,
  which its channels do not carry);
* **face**: where the pad points sit on the block's face (its half width and half length)
  when the first of them loses contact, in a run whose block turns out of the grasp.

    slipmj ladder physics [--json]

Units: N, m, N m, rad, m/s.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from slipmj.core.holdable import least_cone_use
from slipmj.gripper import grasp_hold
from slipmj.gripper.settings import GripperSettings
from slipmj.gripper.single_run import SQUEEZE, in_body_frame, single_run, squeezed_block

#: The patch pads: four points at (+-7.5, +-7.5) mm, torsion 4 mm.
LEVER = math.hypot(0.0075, 0.0075)  # (m)
#: The block's face (m): half width across the slip, half length along it.
FACE_HALF = (0.02, 0.05)  # (m)


def _turns(torque: float, mu: float) -> bool:
    model, index, data = squeezed_block(mu, stuck=True)
    data.qfrc_applied[index.obj_dof + 3] = torque  # about the block's x: the pads' normal
    for _ in range(200):  # 50 ms
        mujoco.mj_step(model, data)
    return abs(float(data.qvel[index.obj_dof + 3])) > 1e-6


def torsion(mu: float, steps: int = 12) -> dict:
    """The torsion a squeezed block holds: MuJoCo's onset (bisection between 0.9 and 1.1 of
    the closed form), the closed form, ``mu f_n r`` (the lever alone) and the solver-free
    check's capacity, N m."""
    closed = SQUEEZE * math.sqrt((mu * LEVER) ** 2 + 0.004**2)
    low, high = 0.9 * closed, 1.1 * closed
    assert not _turns(low, mu) and _turns(high, mu)
    for _ in range(steps):
        mid = 0.5 * (low + high)
        low, high = (low, mid) if _turns(mid, mu) else (mid, high)
    model, index, data = squeezed_block(mu, stuck=True)
    mujoco.mj_forward(model, data)
    contacts, _ = grasp_hold.grasp_contacts(model, data, index, mu)
    unit = least_cone_use(contacts, np.zeros(3), np.array([1.0, 0.0, 0.0])).cone_use
    return {
        "mu": mu,
        "mujoco_onset_Nm": 0.5 * (low + high),
        "closed_form_Nm": closed,
        "lever_only_Nm": mu * SQUEEZE * LEVER,
        "check_Nm": 1.0 / unit,
    }


def _run(settings: GripperSettings, kind: str, kp: float, ki: float, duration: float):
    run = single_run(settings, kind, kp, ki, duration, end_settled=False)
    return run.model, run.stepper, run.loop


def _off_centre_block(offset: float) -> GripperSettings:
    """The block rungs' settings (0.25 ms physics, tactile slip, 1 kHz control) with the
    centre of mass ``offset`` m across the grasp axis."""
    return GripperSettings(
        scene="block",
        slip_sensor="tactile",
        control_period=1e-3,
        timestep=2.5e-4,
        com_offset=offset,
    )


def _turn_about_x(quat) -> float:
    """The signed angle of a rotation about world x from its quaternion (rad)."""
    return 2.0 * math.atan2(float(quat[1]), float(quat[0]))


def twist_and_tactile(offset: float = 0.01, kind: str = "mpi", kp=55.0, ki=140.0) -> dict:
    """Gravity's twist on the off-centre block against its closed form, and the tactile
    sensor against the signed slip at the pads' centre and the sideways slip, over one run
    (MPI 55/140 with the centre of mass ``offset`` m off the axis; held after a swing)."""
    settings = _off_centre_block(offset)
    model, stepper, loop = _run(settings, kind, kp, ki, 0.3)
    ix, data = stepper.index, stepper.data
    body = ix.object_body
    mass = float(model.body_mass[body])
    g = float(np.linalg.norm(model.opt.gravity))
    ipos = np.array(model.body_ipos[body])  # the centre of mass in the body frame
    e, depth = -float(ipos[1]), -float(ipos[2])  # offset along -y (cross(slip, normal))
    pads = list(ix.pad_geoms)
    worst_twist = worst_full = tactile_err = sideways = along = upward = across = 0.0
    turns = []
    qvel = np.array(data.qvel)
    while loop.advance():
        mujoco.mj_kinematics(model, data)
        centre = data.geom_xpos[pads].mean(axis=0)
        # gravity's moment about the pads' normal (world x) through their centre
        weight = mass * np.asarray(model.opt.gravity)
        measured = float(np.cross(data.xipos[body] - centre, weight)[0])
        theta = _turn_about_x(data.qpos[ix.obj_qpos + 3 : ix.obj_qpos + 7])
        # the slip along the block: the pads' centre in the block's frame (and how far
        # across the block it has moved)
        local = in_body_frame(data, body, centre)
        slip = float(local[2])
        across = max(across, abs(float(local[1])))
        # the pads' centre at (y_c, s) in the block's frame: lever (e + y_c) across it
        formula = mass * g * (e * math.cos(theta) - (depth + slip) * math.sin(theta))
        full = formula + mass * g * float(local[1]) * math.cos(theta)
        worst_twist = max(worst_twist, abs(measured - formula))
        worst_full = max(worst_full, abs(measured - full))
        turns.append(abs(theta))
        # the sensor reads the state before the step: compare with that state's slip
        omega = data.xmat[body].reshape(3, 3) @ qvel[ix.obj_dof + 3 : ix.obj_dof + 6]
        v_o = qvel[ix.obj_dof : ix.obj_dof + 3]
        at_centre = float((v_o + np.cross(omega, centre - data.xpos[body])) @ ix.direction)
        reading = float(stepper.tactile_velocity()[0])
        tactile_err = max(tactile_err, abs(reading - at_centre))
        if at_centre < 0:
            upward = max(upward, -at_centre)
        for p in data.geom_xpos[pads]:
            v = v_o + np.cross(omega, p - data.xpos[body])
            sideways = max(sideways, abs(float(v[1])))
            along = max(along, abs(float(v @ ix.direction)))
        qvel = np.array(data.qvel)
    return {
        "offset_m": offset,
        "gains": f"{kind.upper()} {kp:g}/{ki:g}",
        "largest_turn_rad": max(turns),
        "twist_initial_Nm": mass * g * e,
        "twist_formula_worst_error_Nm": worst_twist,
        "twist_with_pads_across_worst_error_Nm": worst_full,
        "pads_across_block_largest_m": across,
        "tactile_worst_error_m_s": tactile_err,
        "slip_upward_largest_m_s": upward,
        "sideways_slip_largest_m_s": sideways,
        "along_slip_largest_m_s": along,
        "held": bool(loop.stuck[0]),
    }


def face(
    offset: float = 0.015, kind: str = "pi", kp=100.0, ki=500.0, duration: float = 1.0
) -> dict:
    """Where the pad points sit on the block's face (block frame, m) when the first of them
    loses contact, in a run of ``duration`` s whose block turns (PI 100/500, 15 mm
    off-centre: the first point goes at 0.1 s)."""
    settings = _off_centre_block(offset)
    model, stepper, loop = _run(settings, kind, kp, ki, duration)
    ix, data = stepper.index, stepper.data
    body, pads = ix.object_body, list(ix.pad_geoms)
    full = int(sum(ix.contact_points))
    found = None
    fewest = full
    while loop.advance():
        points = int(stepper.contact_points()[0])
        fewest = min(fewest, points)
        if found is None and points < full:
            mujoco.mj_kinematics(model, data)
            local = in_body_frame(data, body, data.geom_xpos[pads])
            found = {
                "time_s": loop.k * loop.dt,
                "turn_rad": abs(_turn_about_x(data.qpos[ix.obj_qpos + 3 : ix.obj_qpos + 7])),
                "slip_m": float(stepper.slip[0]),
                "pad_points_across_m": float(np.abs(local[:, 1]).max()),
                "pad_points_along_m": float(np.abs(local[:, 2]).max()),
            }
    return {
        "offset_m": offset,
        "gains": f"{kind.upper()} {kp:g}/{ki:g}",
        "face_half_width_m": FACE_HALF[0],
        "face_half_length_m": FACE_HALF[1],
        "first_loss": found,
        "fewest_points": fewest,
        "points_at_start": full,
        "dropped": bool(loop.dropped[0]),
    }


def measure() -> dict:
    return {
        "torsion": [torsion(0.7), torsion(1.0)],
        "twist_and_tactile": [twist_and_tactile(0.01), twist_and_tactile(0.015)],
        "face": face(),
    }


def lines(figures: dict) -> list[str]:
    """:func:`measure`'s figures, one line per measurement."""
    out = []
    for section, value in figures.items():
        for row in value if isinstance(value, list) else [value]:
            out.append(section + ": " + ", ".join(f"{k} {_fmt(v)}" for k, v in row.items()))
    return out


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} {_fmt(x)}" for k, x in v.items()) + "}"
    return str(v)
