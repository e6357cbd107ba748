"""The two ways of stepping the gripper: many simulations in one ``mujoco.batch.Batch``,
or one ``MjData`` with ``mj_step``. Both expose the same named, live per-simulation
arrays, so one control loop (:mod:`slipmj.gripper.loop`) drives either; the batch path
and the single path give the same numbers bit for bit (a test checks it).
"""

from __future__ import annotations

import os
import time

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


class _Fields:
    """What both steppers expose, as writable views of shape ``(n,)``: ``slip`` (m),
    ``velocity`` (m/s), ``ctrl`` (commanded f_n, N), ``act`` (actuator state, N),
    ``applied`` (extra force on the bar, N), ``force`` (applied actuator force, N),
    ``normal_l``/``normal_r`` (each pad's contact normal force on the bar, N, signed),
    ``friction_l``/``friction_r`` (each pad's friction on the bar along world z, N),
    ``finger_qpos``/``finger_qvel`` (one view per finger slide, m and m/s); and
    ``pair_friction``, ``(n, npair, 5)``, the pad pairs' friction coefficients."""

    def _bind(self, qpos, qvel, ctrl, act, qfrc_applied, actuator_force, sensordata):
        ix = self.index
        self.slip, self.velocity = qpos[:, ix.bar_qpos], qvel[:, ix.bar_dof]
        self.ctrl, self.act = ctrl[:, ix.grip], act[:, ix.grip]
        self.applied = qfrc_applied[:, ix.bar_dof]
        self.force = actuator_force[:, ix.grip]
        self.normal_l, self.normal_r = (sensordata[:, a + 1] for a in ix.pad_sensor_adr)
        self.friction_l, self.friction_r = (sensordata[:, a + 3] for a in ix.pad_sensor_adr)
        self.finger_qpos = [qpos[:, a] for a in ix.finger_qpos]
        self.finger_qvel = [qvel[:, a] for a in ix.finger_dof]
        first, last = min(ix.pairs), max(ix.pairs)  # a slice when contiguous (it is cheaper)
        contiguous = sorted(ix.pairs) == list(range(first, last + 1))
        self._pairs = slice(first, last + 1) if contiguous else list(ix.pairs)

    def set_friction(self, mu_y: np.ndarray, mu_z: np.ndarray) -> None:
        """Writes the pad pairs' tangential coefficients for the next step, ``(n,)`` each
        (:func:`slipmj.gripper.friction.tangent_coefficients`)."""
        pairs = self._pairs
        self.pair_friction[:, pairs, 0] = mu_y[:, None]  # contact frame t1 = world y
        self.pair_friction[:, pairs, 1] = mu_z[:, None]  # t2 = world z, the slip


class BatchStepper(_Fields):
    """n simulations in one ``mujoco.batch.Batch``; fields are live (n, ...) arrays
    (see ``_Fields``). :meth:`step` advances every simulation that has not failed by one
    timestep."""

    def __init__(self, model: mujoco.MjModel, params: PlantArrays, n: int, nthread: int):
        from mujoco import batch as mjbatch

        self.index = mm.GripperIndex.of(model)
        self.model = model
        self.batch = b = mjbatch.Batch(model, n, nthread=nthread)
        ix = self.index
        b.body(mm.BAR_BODY).mass = params.mass[:, None]
        b.set_const()  # body_mass feeds invweight0, hence the constraint softness
        b.expand("actuator_dynprm")[:, ix.grip, 0] = params.tau
        self.pair_friction = b.expand("pair_friction")
        b.reset(keyframe=model.key("home").id)
        self._time = b.bind("time")
        self._bind(b.bind("qpos"), b.bind("qvel"), b.bind("ctrl"), b.bind("act"),
                   b.bind("qfrc_applied"), b.bind("actuator_force"), b.bind("sensordata"))
        self.failed = np.zeros(n, bool)
        self.stats = {"batch_steps": 0, "sim_steps": 0, "step_seconds": 0.0}

    def reset_clock(self):
        self._time[:] = 0.0

    def step(self, live: np.ndarray | None = None):
        """One timestep of every simulation, or of those where ``live`` (``(n,)`` bool)
        is True; a simulation that failed is not stepped again. ``stats`` counts the
        calls, the simulation-steps and the wall time inside MuJoCo (s)."""
        from mujoco import batch as mjbatch

        stats = self.stats
        t0 = time.perf_counter()
        try:
            if live is not None or self.failed.any():
                ids = np.flatnonzero(~self.failed if live is None else live & ~self.failed)
                stats["sim_steps"] += ids.size
                self.batch.step(ids=ids)
            else:
                stats["sim_steps"] += self.failed.size
                self.batch.step()
        except mjbatch.SimulationError as error:  # those keep their state; mark them
            self.failed[np.asarray(error.ids, int)] = True
        stats["step_seconds"] += time.perf_counter() - t0
        stats["batch_steps"] += 1

    def bad_warnings(self) -> np.ndarray:
        w = np.asarray(self.batch.warning)
        return (w[:, list(BAD_WARNINGS), 1] > 0).any(axis=1) | self.failed


class SingleStepper(_Fields):
    """One simulation on one ``MjData`` stepped with ``mj_step``; the same attributes as
    :class:`BatchStepper`, as ``(1,)`` views, and ``data`` / ``model`` for a viewer or a
    renderer. ``callback(model, data)`` runs after every step. The model is this run's
    own: its pair friction is rewritten every step."""

    def __init__(self, model: mujoco.MjModel, params: PlantArrays, callback=None):
        self.index = ix = mm.GripperIndex.of(model)
        self.model = m = model
        m.body(mm.BAR_BODY).mass[:] = params.mass[0]
        self.data = d = mujoco.MjData(m)
        mujoco.mj_setConst(m, d)
        m.actuator_dynprm[ix.grip, 0] = params.tau[0]
        self.pair_friction = m.pair_friction[None]
        mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
        mujoco.mj_forward(m, d)  # as Batch.reset's default stage
        self._bind(d.qpos[None], d.qvel[None], d.ctrl[None], d.act[None],
                   d.qfrc_applied[None], d.actuator_force[None], d.sensordata[None])
        self.callback = callback

    def reset_clock(self):
        self.data.time = 0.0

    def step(self, live: np.ndarray | None = None):
        """One timestep (``live``, if given, is ``[True]``: the loop steps only live runs)."""
        mujoco.mj_step(self.model, self.data)
        if self.callback is not None:
            self.callback(self.model, self.data)

    def bad_warnings(self) -> np.ndarray:
        return np.array([any(self.data.warning[w].number > 0 for w in BAD_WARNINGS)])
