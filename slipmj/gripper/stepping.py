"""The two ways of stepping the gripper: many simulations in one ``mujoco.batch.Batch``,
or one ``MjData`` with ``mj_step``. Both expose the same named, live per-simulation
arrays, so one control loop (:mod:`slipmj.gripper.loop`) drives either; the batch path
and the single path give the same numbers bit for bit (a test checks it).
"""

from __future__ import annotations

import os

import mujoco
import numpy as np

from slipmj.gripper import model as mm
from slipmj.gripper.plant_arrays import PlantArrays

#: MuJoCo warnings that mean a simulation blew up.
BAD_WARNINGS = tuple(int(w) for w in (
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQACC,
))


def default_nthread() -> int:
    """Threads for a batch: min(2, CPUs), as the project's machines have 2 cores."""
    return max(1, min(2, os.cpu_count() or 1))



class BatchStepper:
    """n simulations in one ``mujoco.batch.Batch``; fields are live (n, ...) arrays.

    Attributes (each a writable view of shape ``(n,)``): ``slip`` (m), ``velocity`` (m/s),
    ``ctrl`` (commanded f_n, N), ``act`` (actuator state, N), ``applied`` (extra force on
    the bar, N), ``force`` (applied actuator force, N), ``friction`` (friction force on the
    bar, N), ``normal_l``/``normal_r`` (measured pad normal forces, N, signed), and
    ``frictionloss`` (the bar's friction limit, N). :meth:`step` advances every
    simulation that has not failed by one timestep.
    """

    def __init__(self, model: mujoco.MjModel, params: PlantArrays, n: int, nthread: int):
        from mujoco import batch as mjbatch

        self.index = mm.GripperIndex.of(model)
        self.model = model
        self.batch = b = mjbatch.Batch(model, n, nthread=nthread)
        ix = self.index
        b.body(mm.BAR_BODY).mass = params.mass[:, None]
        b.set_const()  # body_mass feeds invweight0, hence the constraint softness
        b.expand("actuator_dynprm")[:, ix.grip, 0] = params.tau
        self.frictionloss = b.expand("dof_frictionloss")[:, ix.bar_dof]
        b.reset(keyframe=model.key("home").id)
        qpos, qvel = b.bind("qpos"), b.bind("qvel")
        self.slip, self.velocity = qpos[:, ix.bar_qpos], qvel[:, ix.bar_dof]
        self._time = b.bind("time")
        self.ctrl, self.act = b.bind("ctrl")[:, ix.grip], b.bind("act")[:, ix.grip]
        self.applied = b.bind("qfrc_applied")[:, ix.bar_dof]
        self.force = b.bind("actuator_force")[:, ix.grip]
        self.friction = b.bind("qfrc_constraint")[:, ix.bar_dof]
        sd = b.bind("sensordata")
        self.normal_l, self.normal_r = (sd[:, a + 1] for a in ix.pad_sensor_adr)
        self.failed = np.zeros(n, bool)

    def reset_clock(self):
        self._time[:] = 0.0

    def step(self):
        from mujoco import batch as mjbatch

        try:
            if self.failed.any():
                self.batch.step(ids=np.flatnonzero(~self.failed))
            else:
                self.batch.step()
        except mjbatch.SimulationError as error:  # those keep their state; mark them
            self.failed[np.asarray(error.ids, int)] = True

    def bad_warnings(self) -> np.ndarray:
        w = np.asarray(self.batch.warning)
        return (w[:, list(BAD_WARNINGS), 1] > 0).any(axis=1) | self.failed


class SingleStepper:
    """One simulation on one ``MjData`` stepped with ``mj_step``; the same attributes as
    :class:`BatchStepper`, as ``(1,)`` views, and ``data`` / ``model`` for a viewer or a
    renderer. ``callback(model, data)`` runs after every step."""

    def __init__(self, model: mujoco.MjModel, params: PlantArrays, callback=None):
        self.index = ix = mm.GripperIndex.of(model)
        self.model = m = model
        m.body(mm.BAR_BODY).mass[:] = params.mass[0]
        self.data = d = mujoco.MjData(m)
        mujoco.mj_setConst(m, d)
        m.actuator_dynprm[ix.grip, 0] = params.tau[0]
        self.frictionloss = m.dof_frictionloss[ix.bar_dof : ix.bar_dof + 1]
        mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
        mujoco.mj_forward(m, d)  # as Batch.reset's default stage
        one = lambda array, i: array[i : i + 1]  # noqa: E731  (a writable (1,) view)
        self.slip, self.velocity = one(d.qpos, ix.bar_qpos), one(d.qvel, ix.bar_dof)
        self.ctrl, self.act = one(d.ctrl, ix.grip), one(d.act, ix.grip)
        self.applied = one(d.qfrc_applied, ix.bar_dof)
        self.force = one(d.actuator_force, ix.grip)
        self.friction = one(d.qfrc_constraint, ix.bar_dof)
        self.normal_l, self.normal_r = (one(d.sensordata, a + 1) for a in ix.pad_sensor_adr)
        self.callback = callback

    def reset_clock(self):
        self.data.time = 0.0

    def step(self):
        mujoco.mj_step(self.model, self.data)
        if self.callback is not None:
            self.callback(self.model, self.data)

    def bad_warnings(self) -> np.ndarray:
        return np.array([any(self.data.warning[w].number > 0 for w in BAD_WARNINGS)])
