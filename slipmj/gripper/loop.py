"""The control loop of a MuJoCo run: controller and friction law between physics steps.

:class:`ClosedLoop` drives a stepper (:mod:`slipmj.gripper.stepping`: a batch of
simulations or one ``MjData``) with one vectorised
:class:`~slipmj.core.controllers.PIController`, the same object the 1-D model uses.

Every control step (= every physics step, ``timestep``), for each simulation:

1. read the slip velocity v (the ``bar_slide`` qvel, which is what the ``slip_vel``
   sensor reports; reading the state avoids an extra forward pass), the applied force
   and the measured pad normal forces of the step just taken;
2. the plant's Coulomb law (paper eq. 5-7): the bar's friction limit for the next step is
   ``mu_eff * N`` with N the measured sum of pad normal forces and ``mu_eff`` = mu while
   sliding, mu_static while stuck (stuck: |v| < ``V_STICK`` and friction below its limit;
   it slides again once friction reaches its limit), written to the per-simulation
   ``dof_frictionloss``;
3. the controller sees ``v + w(t)`` (band-limited white noise, one realisation shared
   by every simulation) and its output becomes ``ctrl``, the requested total normal force.

Start of the grasp (t = 0): the bar slips at v0 and the controller's first output is
``u0 = K_P (v0 + w(0))``. Before t = 0 the contact is settled for ``SETTLE_TIME`` with
the actuator charged (activation = u0) and the bar held at slip 0, velocity v0, so the
pad penetration and the solver's warm start are those of the sliding grasp. The clock and
the slip are then set to 0. Without lag, or with ``plant.lag_start == "command"``, the
fingers go on squeezing with u0. With lag and ``lag_start == "zero"`` (the default) the
actuator state is then set to 0, as the 1-D model's f_n(0) = 0: the lag builds the force
up from nothing, and the first step's friction limit is 0.

MNF is defined on the *applied* normal force: the actuator force after its lag, the
paper's f_n (equal to the command when tau = 0). ``extras`` adds ``mnf_command`` (max of
the controller's output), ``mnf_contact`` (max of the measured pad normal force sum,
from the contact sensors) and ``dropped`` (the bar slipped past the pads).
"""

from __future__ import annotations

import numpy as np

from slipmj.core.controllers import ControllerKind, PIController
from slipmj.core.noise import BandLimitedWhiteNoise
from slipmj.core.results import RECORD_DT, RunResult
from slipmj.gripper.plant_arrays import PlantArrays
from slipmj.gripper.stepping import SingleStepper

#: Contact settling before t = 0 (s): 100 contact time constants at the default step.
SETTLE_TIME = 0.02  # (s)
#: Below this slip speed, with friction under its limit, the bar counts as stuck.
V_STICK = 1e-4  # (m/s)
#: Friction within this fraction of its limit counts as saturated (sliding).
SATURATION_TOL = 1e-3  # (-)
#: Speeds above this are a blown-up simulation.
V_DIVERGED = 1e3  # (m/s)
#: A deterministic run (no noise) whose every simulation has been stuck this long, with
#: the actuator force settled on its (then constant) command, can change no more: the
#: batch ends there instead of stepping on to ``duration``. Creep of a held bar is 0 with
#: noslip (README), so the metrics are those at ``duration``.
SETTLED_HOLD = 0.02  # (s)
#: Simulations per batch of a large sweep (sorted by expected stop time, see
#: ``_by_expected_stop``); large enough that mujoco.batch runs at full speed.
SUB_BATCH = 1024
#: The actuator force counts as settled within this fraction of the command.
SETTLED_FORCE_TOL = 1e-9  # (-)


class ClosedLoop:
    """The controller and the bar's friction law between physics steps, on a stepper.

    Construction settles the grasp (see the module doc);
    each :meth:`advance` runs one control + physics step and returns False once the run
    is over; :meth:`result` gives the metrics as a RunResult.

    Args:
      backend: a :class:`~slipmj.gripper.stepping.BatchStepper` or ``SingleStepper``.
      kind, kp, ki: the controller and its gains, ``(n,)``.
      params: the per-simulation plants.
      duration: run length, s; dt: physics = control step, s.
      record: keep time series every ``RECORD_DT``.
    """

    def __init__(self, backend, kind, kp, ki, params: PlantArrays, duration: float,
                 dt: float, record: bool):
        self.be, self.p, self.dt = backend, params, dt
        self.controller = PIController.of_kind(kind, kp, ki)
        n = self.controller.n
        self.nstep = int(round(duration / dt))
        noise = BandLimitedWhiteNoise(params.noise_psd, params.noise_dt, duration, params.seed)
        self.noise = noise(np.arange(self.nstep + 1) * dt)  # w(t_k), shared, (nstep+1,)
        self.k = 0
        self.stuck = np.zeros(n, bool)
        self.stuck_since = np.full(n, np.nan)
        self.dropped = np.zeros(n, bool)
        self.runaway = np.zeros(n, bool)
        self.record_every = max(1, int(round(RECORD_DT / dt)))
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

    def _settle(self):
        be, p = self.be, self.p
        u0 = self.controller.reset(p.v0 + self.noise[0])
        be.ctrl[:] = u0
        be.act[:] = u0  # the actuator force is already built (no lag transient)
        be.applied[:] = p.disturbance
        be.frictionloss[:] = p.mu * u0
        for _ in range(max(1, int(round(SETTLE_TIME / self.dt)))):
            be.slip[:] = 0.0
            be.velocity[:] = p.v0
            be.step()
        be.slip[:] = 0.0
        be.velocity[:] = p.v0
        be.reset_clock()
        self.normal = self._normal()
        # lag_start zero: the actuator's force starts from 0 at t = 0 and the lag builds it
        # up; the contact (settled under u0 above) then carries no load either.
        zero = (p.tau > 0) & p.lag_zero
        f0 = np.where(zero, 0.0, u0)
        be.act[:] = np.where(zero, 0.0, be.act)
        self.normal = np.where(zero, 0.0, self.normal)
        self.mnf = f0.copy()
        self.mnf_command = u0.copy()
        self.mnf_contact = self.normal.copy()
        self._record(0, p.v0, np.zeros_like(u0), f0, self.normal)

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
        limit = np.where(self.stuck, p.mu_static, p.mu) * self.normal
        be.frictionloss[:] = limit
        be.step()
        self.k += 1
        t = self.k * self.dt
        v, x = be.velocity.copy(), be.slip.copy()
        force = be.force.copy()  # applied during the step just taken
        self.normal = self._normal()
        saturated = np.abs(be.friction) >= (1.0 - SATURATION_TOL) * limit
        slow = np.abs(v) < V_STICK
        enter = ~self.stuck & slow & ~saturated
        leave = self.stuck & saturated
        self.stuck = (self.stuck | enter) & ~leave
        self.stuck_since = np.where(enter, t, np.where(leave, np.nan, self.stuck_since))
        u = self.controller.step(v + self.noise[self.k], self.dt)
        be.ctrl[:] = u
        np.maximum(self.mnf, force, out=self.mnf)
        np.maximum(self.mnf_command, u, out=self.mnf_command)
        np.maximum(self.mnf_contact, self.normal, out=self.mnf_contact)
        self.dropped |= x > be.index.usable_slip
        self.runaway |= ~np.isfinite(v) | (np.abs(v) > V_DIVERGED)
        if self.series is not None and self.k % self.record_every == 0:
            self._record(self.k // self.record_every, v, x, force, self.normal)
        if self.k % self.record_every == 0 and self._settled(t, force, u):
            self._hold_to_end()
            return False
        return True

    def _settled(self, t, force, u) -> bool:
        """True once nothing can change any more (see ``SETTLED_HOLD``)."""
        if self.p.noise_psd > 0 or not self.stuck.all():
            return False
        held = t - self.stuck_since >= SETTLED_HOLD
        steady = np.abs(force - u) <= SETTLED_FORCE_TOL * np.maximum(u, 1.0)
        return bool(np.all(held & steady))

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
        c, be = self.controller, self.be
        diverged = self.runaway | be.bad_warnings()
        tsd = np.where(diverged, np.nan, be.slip.copy())
        mnf = np.where(diverged, np.nan, self.mnf)
        stop = np.where(self.stuck & ~diverged & ~self.dropped, self.stuck_since, np.nan)
        finite = (np.isfinite(stop) | (c.ki > 0)) & ~self.dropped & ~diverged
        extras = {
            "mnf_command": self.mnf_command.copy(),
            "mnf_contact": self.mnf_contact.copy(),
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
            controller=ControllerKind(kind), kp=c.kp.copy(), ki=c.ki.copy(), mnf=mnf, tsd=tsd,
            stop_time=stop, finite_slip=finite, diverged=diverged, method=method,
            duration=float(duration), extras=extras, **series,
        )
