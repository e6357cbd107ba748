"""The control loop of a MuJoCo run: the controller and the friction law between steps.

:class:`ClosedLoop` drives a stepper (:mod:`slipmj.gripper.stepping`: a batch of
simulations or one ``MjData``) with one vectorised controller: any object with
``reset(velocity) -> force`` and ``step(velocity, dt) -> force`` on ``(n,)`` arrays
(m/s in, N out), today :class:`~slipmj.core.controllers.PIController`, the same object
the 1-D model uses.

Every control step (= every physics step, ``timestep``), for each simulation:

1. write the pad pairs' friction coefficient chosen after the previous step and step
   the physics. The bar is held only by MuJoCo's contact friction;
2. read the slip velocity v (the ``bar_slide`` qvel, which the ``slip_vel`` sensor
   reports; reading the state avoids an extra forward pass), the applied actuator force,
   and from the pads' netforce contact sensors the total normal force N and the total
   friction F of the step just taken;
3. stuck or sliding, from F against the cone of the coefficient that step used
   (:func:`slipmj.gripper.friction.update_stuck`), and the coefficient for the next step
   (:func:`slipmj.gripper.friction.coefficient`: mu_static stuck, mu sliding);
4. the controller sees ``v + w(t)`` (band-limited white noise, one realisation shared by
   every simulation) and its output becomes ``ctrl``, the requested total normal force;
   MuJoCo clamps it to the actuator's ctrlrange.

Start of the grasp (t = 0): the bar slips at v0 and the controller's first output is
``u0 = K_P (v0 + w(0))``. Before t = 0 the contact is settled for ``SETTLE_TIME`` with
the actuator charged (activation = u0, clamped to the ctrlrange) and the bar held at
slip 0, velocity v0, so the pads' penetration and the solver's warm start are those of
the sliding grasp. The clock and the slip are then set to 0. Without lag, or with
``plant.lag_start == "command"``, the fingers go on squeezing with u0. With lag and
``lag_start == "zero"`` (the default) the actuator state is set to 0, as the 1-D
model's f_n(0) = 0, and the fingers are put back to just touching the bar (at rest), so
the released contact does not throw them off; the lag builds the force up from nothing.

Metrics: MNF is the maximum of the *applied* normal force: the actuator force after its
lag and the actuator's clamp (the paper's f_n; the command itself when tau = 0 and the
command is within range). TSD is the bar's slip as MuJoCo integrates it (Euler, a right
Riemann sum of v). ``extras`` adds:

* ``tsd_trapezoid``: the trapezoid rule of the velocity samples, which for Euler is
  ``tsd + dt (v0 - v_end) / 2`` exactly; it removes Euler's ``-v0 dt / 2`` bias (for
  larger time steps);
* ``mnf_command``: max of the controller's output (beyond the ctrlrange where it
  saturated; ``saturated`` marks those, and the simulate functions warn);
* ``mnf_contact``: max of the *measured* normal force, the pads' contact-sensor sum
  averaged over each recording interval (``RECORD_DT``), the series
  ``contact_normal_force`` being those interval means;
* ``contact_force_rms_dev``: rms over the sliding steps (v > 1 mm/s) of
  (contact normal force - applied force) / applied force, step by step: how much the
  contact force chatters (0 with the noslip solver);
* ``dropped`` (the bar slipped past the pads), ``timestep``, ``simulated_until``.
"""

from __future__ import annotations

import numpy as np

from slipmj.core.noise import BandLimitedWhiteNoise
from slipmj.core.results import RECORD_DT, RunResult
from slipmj.core.user_controllers import controller_spec
from slipmj.gripper import friction
from slipmj.gripper.plant_arrays import PlantArrays
from slipmj.gripper.stepping import SingleStepper

#: Contact settling before t = 0 (s): 100 contact time constants at the default step.
SETTLE_TIME = 0.02  # (s)
#: Speeds above this are a blown-up simulation.
V_DIVERGED = 1e3  # (m/s)
#: A deterministic run (no noise) whose every simulation has been stuck this long, at
#: rest (|v| < ``V_FROZEN``), with the actuator force settled on its (then constant)
#: command, can change no more: the batch ends there instead of stepping on to
#: ``duration``. A held bar does not creep (README), so the metrics are those at
#: ``duration``.
SETTLED_HOLD = 0.02  # (s)
#: A stuck bar moves at 1e-19 m/s or less 20 ms after its stop (measured).
V_FROZEN = 1e-12  # (m/s)
#: Simulations per batch of a large sweep (sorted by expected stop time, see
#: ``_by_expected_stop``); large enough that mujoco.batch runs at full speed.
SUB_BATCH = 1024
#: The actuator force counts as settled within this fraction of the command.
SETTLED_FORCE_TOL = 1e-9  # (-)
#: Slip speed above which a step counts as sliding for ``contact_force_rms_dev``.
V_SLIDING = 1e-3  # (m/s)


class ClosedLoop:
    """The controller and the contact friction law between physics steps, on a stepper.

    Construction settles the grasp (see the module doc); each :meth:`advance` runs one
    control + physics step and returns False once the run is over; :meth:`result` gives
    the metrics as a RunResult.

    Args:
      backend: a :class:`~slipmj.gripper.stepping.BatchStepper` or ``SingleStepper``.
      controller: ``reset(velocity) -> force`` and ``step(velocity, dt) -> force`` on
        ``(n,)`` arrays (m/s, N); its ``kp``/``ki`` (if any) go into the result.
      params: the per-simulation plants.
      duration: run length, s; dt: physics = control step, s.
      record: keep time series every ``RECORD_DT``.
    """

    def __init__(self, backend, controller, params: PlantArrays, duration: float,
                 dt: float, record: bool):
        self.be, self.p, self.dt = backend, params, dt
        self.controller = controller
        n = backend.velocity.shape[0]
        self.nstep = int(round(duration / dt))
        noise = BandLimitedWhiteNoise(params.noise_psd, params.noise_dt, duration, params.seed)
        self.noise = noise(np.arange(self.nstep + 1) * dt)  # w(t_k), shared, (nstep+1,)
        self.k = 0
        self.stuck = np.zeros(n, bool)
        self.stuck_since = np.full(n, np.nan)
        # the coefficient of the next (then: last) step; the bar starts sliding at v0
        self.mu_used = friction.coefficient(self.stuck, np.abs(params.v0), params,
                                            np.zeros(n))
        self.y_floor = friction.y_floor(params.mass)
        self.dropped = np.zeros(n, bool)
        self.runaway = np.zeros(n, bool)
        self.record_every = max(1, int(round(RECORD_DT / dt)))
        self.contact_sum = np.zeros(n)  # N summed over the current recording interval
        self.dev2_sum = np.zeros(n)  # for contact_force_rms_dev
        self.sliding_steps = np.zeros(n)
        self.series = None
        self.qpos = None  # (nt, nq) joint positions, recorded on a single MjData for rendering
        self.ended_at = duration
        if record:
            nt = self.nstep // self.record_every + 1
            self.series = {k: np.zeros((n, nt)) for k in ("velocity", "slip", "force", "contact")}
            self.t = np.arange(nt) * self.record_every * dt
            if isinstance(backend, SingleStepper):
                self.qpos = np.zeros((nt, backend.model.nq))
        self._settle()

    def _normal(self):
        return np.abs(self.be.normal_l) + np.abs(self.be.normal_r)

    def _write_friction(self):
        self.be.set_friction(*friction.tangent_coefficients(self.mu_used, self.y_floor))

    def _settle(self):
        be, p = self.be, self.p
        u0 = np.asarray(self.controller.reset(p.v0 + self.noise[0]), dtype=float)
        f0 = np.minimum(u0, be.index.grip_max)  # what the actuator can apply
        be.ctrl[:] = u0
        be.act[:] = f0  # the actuator force is already built (no lag transient)
        be.applied[:] = p.disturbance
        self._write_friction()  # mu: the bar slides at v0
        for _ in range(max(1, int(round(SETTLE_TIME / self.dt)))):
            be.slip[:] = 0.0
            be.velocity[:] = p.v0
            be.step()
        be.slip[:] = 0.0
        be.velocity[:] = p.v0
        be.reset_clock()
        normal = self._normal()
        # lag_start zero: the actuator's force starts from 0 at t = 0 and the lag builds it
        # up. The fingers go back to touching without penetration, at rest: left where
        # the settle under u0 put them, the released contact would throw them off.
        zero = (p.tau > 0) & p.lag_zero
        if zero.any():
            be.act[:] = np.where(zero, 0.0, be.act)
            for q, dq in zip(be.finger_qpos, be.finger_qvel):
                q[:] = np.where(zero, 0.0, q)
                dq[:] = np.where(zero, 0.0, dq)
            normal = np.where(zero, 0.0, normal)
            f0 = np.where(zero, 0.0, f0)
        self.mnf = f0.copy()
        self.mnf_command = u0.copy()
        self.mnf_contact = normal.copy()
        self._record(0, p.v0, np.zeros_like(u0), f0, normal)

    def _record(self, i, v, x, f, n):
        if self.series is not None:
            s = self.series
            s["velocity"][:, i], s["slip"][:, i], s["force"][:, i], s["contact"][:, i] = v, x, f, n
        if self.qpos is not None:
            self.qpos[i] = self.be.data.qpos

    def advance(self) -> bool:
        """One control + physics step; False once the run is over."""
        if self.k >= self.nstep:
            return False
        be, p = self.be, self.p
        self._write_friction()
        be.step()
        self.k += 1
        t = self.k * self.dt
        v = be.velocity.copy()
        force = be.force.copy()  # applied during the step just taken
        normal = self._normal()
        total_friction = np.abs(be.friction_l + be.friction_r)
        self.stuck, entered, left = friction.update_stuck(self.stuck, total_friction, normal,
                                                          self.mu_used)
        if entered.any() or left.any():
            self.stuck_since = np.where(entered, t, np.where(left, np.nan, self.stuck_since))
        self.mu_used = friction.coefficient(self.stuck, np.abs(v), p, normal)
        u = self.controller.step(v + self.noise[self.k], self.dt)
        be.ctrl[:] = u
        np.maximum(self.mnf, force, out=self.mnf)
        np.maximum(self.mnf_command, u, out=self.mnf_command)
        self.contact_sum += normal
        sliding = (v > V_SLIDING) & (force > 0)
        dev = (normal - force) / np.where(sliding, force, 1.0)
        self.dev2_sum += np.where(sliding, dev * dev, 0.0)
        self.sliding_steps += sliding
        if self.k % self.record_every == 0:
            # a blown-up state stays blown up: checking once an interval is enough
            self.runaway |= ~np.isfinite(v) | (np.abs(v) > V_DIVERGED)
            measured = self.contact_sum / self.record_every  # the interval's mean
            self.contact_sum[:] = 0.0
            np.maximum(self.mnf_contact, measured, out=self.mnf_contact)
            x = be.slip.copy()
            self.dropped |= x > be.index.usable_slip
            if self.series is not None:
                self._record(self.k // self.record_every, v, x, force, measured)
            if self._settled(t, v, force, u):
                self._hold_to_end()
                return False
        return True

    def _settled(self, t, v, force, u) -> bool:
        """True once nothing can change any more (see ``SETTLED_HOLD``)."""
        if self.p.noise_psd > 0 or not self.stuck.all():
            return False
        held = t - self.stuck_since >= SETTLED_HOLD
        steady = np.abs(force - u) <= SETTLED_FORCE_TOL * np.maximum(u, 1.0)
        return bool(np.all(held & steady & (np.abs(v) < V_FROZEN)))

    def _hold_to_end(self):
        """Ends the run early: the recorded series keep their last values to the end."""
        if self.series is not None:
            last = self.k // self.record_every
            for values in self.series.values():
                values[:, last + 1 :] = values[:, last : last + 1]
            if self.qpos is not None:
                self.qpos[last + 1 :] = self.qpos[last]
        self.ended_at = self.k * self.dt
        self.k = self.nstep

    def result(self, kind, method: str, duration: float) -> RunResult:
        c, be, p = self.controller, self.be, self.p
        n = self.mnf.shape[0]
        kp = np.asarray(getattr(c, "kp", np.full(n, np.nan)), dtype=float).copy()
        ki = np.asarray(getattr(c, "ki", np.full(n, np.nan)), dtype=float).copy()
        slip, v_end = be.slip.copy(), be.velocity.copy()
        self.runaway |= ~np.isfinite(v_end) | (np.abs(v_end) > V_DIVERGED)
        diverged = self.runaway | be.bad_warnings()
        self.dropped |= slip > be.index.usable_slip
        tsd = np.where(diverged, np.nan, slip)
        mnf = np.where(diverged, np.nan, self.mnf)
        stop = np.where(self.stuck & ~diverged & ~self.dropped, self.stuck_since, np.nan)
        finite = (np.isfinite(stop) | (ki > 0)) & ~self.dropped & ~diverged
        extras = {
            # Euler: slip_N = dt sum_{k=1..N} v_k, so the trapezoid of v_0..v_N is this
            "tsd_trapezoid": tsd + 0.5 * self.dt * (p.v0 - v_end),
            "mnf_command": self.mnf_command.copy(),
            "saturated": self.mnf_command > be.index.grip_max,
            "mnf_contact": self.mnf_contact.copy(),
            "contact_force_rms_dev": np.sqrt(self.dev2_sum / np.maximum(self.sliding_steps, 1)),
            "dropped": self.dropped.copy(),
            "timestep": self.dt,
            "simulated_until": self.ended_at,  # s; < duration if every run had settled
        }
        series = {}
        if self.series is not None:
            s = self.series
            series = dict(t=self.t, velocity=s["velocity"], slip=s["slip"], normal_force=s["force"])
            extras["contact_normal_force"] = s["contact"]
        if self.qpos is not None:
            extras["qpos"] = self.qpos
        return RunResult(
            controller=controller_spec(kind).kind or controller_spec(kind), kp=kp, ki=ki,
            mnf=mnf, tsd=tsd,
            stop_time=stop, finite_slip=finite, diverged=diverged, method=method,
            duration=float(duration), extras=extras, **series,
        )
