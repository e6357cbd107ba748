"""slipmj's controller and friction law in your own MuJoCo loop: ``mj_step`` and the viewer.

:class:`ControlCallbacks` turns a controller (any object with ``reset(v)`` / ``step(v, dt)``
on ``(1,)`` arrays, e.g. :class:`~slipmj.core.controllers.PIController`) and a scene into
the two functions MuJoCo calls inside every ``mj_step``:

* :meth:`~ControlCallbacks.control`, for ``mujoco.set_mjcb_control``: reads the slip
  velocity through the scene (after the previous step's integration) and sets the grip
  actuators' ``ctrl`` to the controller's total normal force, shared out;
* :meth:`~ControlCallbacks.sensor`, for ``mujoco.set_mjcb_sensor`` (the scene's model has
  a user sensor of the acceleration stage, so MuJoCo calls it once the step's contact
  forces are known): the friction law, stuck or sliding from the pads' total friction
  against their cone, and the coefficient (mu_static / mu) and impratio written into the
  model for the next step's contacts. It runs there because MuJoCo builds a step's
  contacts before its control callback: a coefficient written from ``mjcb_control`` would
  act one step late, and a stuck object would slip on for a step.

Both run in the order of slipmj's own loop (:mod:`slipmj.gripper.loop`), so the results
are the same (a test checks MNF and TSD against ``simulate_single``). Construction
settles the grasp exactly as the loop does (the object slipping at v0, the actuator
charged); then::

    cb = ControlCallbacks(PIController(False, [10.0], [30.0]), Plant(), duration=1.0)
    with cb.installed():                 # set_mjcb_control / set_mjcb_sensor, and back
        while cb.data.time < 1.0 - 1e-9:
            mujoco.mj_step(cb.model, cb.data)
    cb.metrics()                          # {'mnf': ..., 'tsd': ..., 'stop_time': ...}

``cb.model`` / ``cb.data`` also go to ``mujoco.viewer.launch_passive``. The callbacks
are process-global in MuJoCo and take the GIL every call: fine for one run or the viewer,
slow for sweeps (use ``slipmj.gripper.simulate``). Each callback acts once per simulation
time, so an ``mj_forward`` between two steps is not counted as a step; but the coefficient
it decides is then already in the model when the next step builds its contacts (measured
on the free box: TSD moves by 5e-12 relative), so step with ``mj_step`` alone where the
numbers must be slipmj's to the last digit.
"""

from __future__ import annotations

import contextlib
import math

import mujoco
import numpy as np

from slipmj.core.plant import Plant
from slipmj.gripper import friction
from slipmj.gripper import model as mm
from slipmj.gripper.loop import NEAR_STOP_HOLD, NEAR_STOP_STEPS, ClosedLoop
from slipmj.gripper.plant_arrays import PlantArrays
from slipmj.gripper.settings import GripperSettings
from slipmj.gripper.stepping import SingleStepper


class ControlCallbacks:
    """A controller and slipmj's friction law as MuJoCo callbacks on one scene.

    Args:
      controller: ``reset(v) -> force`` and ``step(v, dt) -> force`` on ``(1,)`` arrays
        (m/s in, N out).
      plant: the plant (mass, mu, mu_static, v0, lag, noise, disturbance).
      duration: the run's length, s (the noise realisation is drawn for it).
      settings: finger mass, contact solver, time step and scene (default: the bar).

    Attributes:
      model, data: the scene's model (this run's own) and its state at t = 0.
    """

    def __init__(
        self,
        controller,
        plant: Plant = Plant(),
        *,
        duration: float,
        settings: GripperSettings | None = None,
    ):
        settings = settings or GripperSettings()
        loaded = mm.load(settings=settings)
        self.model = model = loaded.model
        self.params = params = PlantArrays.of(plant, 1)
        self.index = ix = loaded.index
        model.opt.gravity[:] = params.gravity * ix.direction
        self.be = SingleStepper(model, ix, params)
        self.data = self.be.data
        self.dt = float(model.opt.timestep)
        # the loop's own start: settle the grasp, then t = 0 (no callbacks installed yet)
        self._loop = ClosedLoop(
            self.be,
            controller,
            params,
            duration,
            self.dt,
            record=False,
            end_early=False,
            end_settled=False,
        )
        self.controller = controller
        self.noise = self._loop.noise
        self.stuck = self._loop.stuck.copy()
        self.stuck_since = np.full(1, np.nan)
        self.mu_used = self._loop.mu_used.copy()
        self.mnf = self._loop.mnf.copy()
        self.k = 0  # steps taken since t = 0
        self._control_time = self._sensor_time = -math.inf
        self._loop._write_friction()  # mu for the first step, as the loop writes it

    # -- the two callbacks --

    def control(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """For ``mujoco.set_mjcb_control``: the controller's command for this step."""
        if data is not self.data or data.time == self._control_time:
            return
        self._control_time = data.time
        if self.k > 0 and self.k % self._loop.check_every == 0:
            self.be.refresh_map()  # after the same steps as the loop, at the same pose
        if self.k > 0:  # the first step uses reset()'s command, set when the grasp settled
            v = self.be.velocity.copy()
            u = self.controller.step(v + self.noise[min(self.k, self.noise.size - 1)], self.dt)
            self.be.set_ctrl(np.asarray(u, dtype=float))
        # through the scene's force map, the actuators' ctrl for this step (as the loop's
        # stepper does before each mj_step)
        self.be.apply_drive()

    def sensor(self, model: mujoco.MjModel, data: mujoco.MjData, stage) -> None:
        """For ``mujoco.set_mjcb_sensor``: after the step's contact forces, the friction
        law for the next step."""
        if (
            data is not self.data
            or int(stage) != int(mujoco.mjtStage.mjSTAGE_ACC)
            or data.time == self._sensor_time
        ):
            return
        self._sensor_time = data.time
        be, p = self.be, self.params
        self.k += 1
        force = be.force.copy()
        normal = be.normal()
        t = self.k * self.dt
        loop = self._loop
        if be.per_contact and not loop.stop_rule:  # the loop's rule: the summed cones
            self.stuck, entered, left = friction.update_stuck(
                self.stuck, be.cone_friction(self.mu_used), normal, self.mu_used
            )
        elif be.per_contact:  # a free object: the loop's rule, on the state after this step
            total_use = be.cone_friction(self.mu_used) / np.where(
                normal > 0, self.mu_used * normal, 1.0
            )
            contact = be.contact_speed(self._after_step())
            self.stuck, entered, left = friction.update_stuck_free(
                self.stuck, contact, loop.speed_before, normal, total_use
            )
            slowing = loop.speed_before - contact
            loop.near_stop = (slowing > 0) & (contact < NEAR_STOP_STEPS * slowing)
            loop.speed_before = contact
        else:
            total = np.abs(be.friction())
            self.stuck, entered, left = friction.update_stuck(
                self.stuck, total, normal, self.mu_used
            )
        self.stuck_since = np.where(entered, t, np.where(left, np.nan, self.stuck_since))
        if loop.stop_rule:
            loop.near_stop |= self.stuck & (t - self.stuck_since < NEAR_STOP_HOLD)
        speed = np.abs(be.velocity + self.dt * self._acceleration())  # after this step
        self.mu_used = friction.coefficient(self.stuck, speed, p, normal)
        loop.mu_used, loop.stuck = self.mu_used, self.stuck
        loop._write_friction()  # the coefficient, impratio and noslip cap of the next step
        np.maximum(self.mnf, force, out=self.mnf)

    def _after_step(self):
        """The free object's (qvel, origin, quat) at the end of the step being taken, as
        MuJoCo's Euler step will make them: ``qvel + dt qacc``, then the position moved by
        the new velocity (``mj_integratePos``)."""
        ix, d = self.index, self.data
        qvel = np.array(d.qvel) + self.dt * np.array(d.qacc)
        pos = (
            np.array(d.qpos[ix.obj_qpos : ix.obj_qpos + 3])
            + self.dt * qvel[ix.obj_dof : ix.obj_dof + 3]
        )
        quat = np.array(d.qpos[ix.obj_qpos + 3 : ix.obj_qpos + 7])
        mujoco.mju_quatIntegrate(quat, qvel[ix.obj_dof + 3 : ix.obj_dof + 6], self.dt)
        return qvel[None], pos[None], quat[None]

    def _acceleration(self) -> np.ndarray:
        ix, qacc = self.index, self.data.qacc
        if ix.free:
            return np.array([qacc[ix.obj_dof : ix.obj_dof + 3] @ ix.direction])
        return np.array([ix.slide_sign * qacc[ix.obj_dof]])

    @contextlib.contextmanager
    def installed(self):
        """Installs both callbacks for the block and removes them after it."""
        mujoco.set_mjcb_control(self.control)
        mujoco.set_mjcb_sensor(self.sensor)
        try:
            yield self
        finally:
            mujoco.set_mjcb_control(None)
            mujoco.set_mjcb_sensor(None)

    def metrics(self) -> dict:
        """MNF (N), TSD (m, the trapezoid of the slip velocity, as slipmj's loop reports it)
        and stop time (s, NaN if the object is sliding) of the steps taken so far."""
        slip, v = float(self.be.slip[0]), float(self.be.velocity[0])
        tsd = slip + 0.5 * self.dt * (float(self.params.v0[0]) - v)
        stop = float(self.stuck_since[0]) if self.stuck[0] else math.nan
        return {
            "mnf": float(self.mnf[0]),
            "tsd": tsd,
            "stop_time": stop,
            "time": float(self.data.time),
        }
