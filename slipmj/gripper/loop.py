"""The control loop of a MuJoCo run: the controller and the friction law between steps.

:class:`ClosedLoop` drives a stepper (:mod:`slipmj.gripper.stepping`: a batch of
simulations or one ``MjData``) with one vectorised controller: any object with
``reset(velocity) -> force`` and ``step(velocity, dt) -> force`` on ``(n,)`` arrays
(m/s in, N out), today :class:`~slipmj.core.controllers.PIController`, the same object
the 1-D model uses.

Every control step (= every physics step, ``timestep``), for each simulation:

1. write every pad contact's friction coefficient chosen after the previous step (and
   the scene's impratio while stuck, if it has one) and step the physics. The object is
   held only by MuJoCo's contact friction;
2. read, through the scene (:mod:`slipmj.gripper.scene`), the slip velocity v (the
   object's joint velocity along the slip direction, for a free object relative to the
   pads; reading the state avoids an extra forward pass), the applied total actuator
   force, and from the pads' netforce contact sensors (one per pad, over all its contact
   points) the total normal force N and the total friction F along the slip of the step
   just taken;
3. stuck or sliding: a slide object from F against the cone of the coefficient that step
   used (:func:`slipmj.gripper.friction.update_stuck`), a free object from its contacts'
   cone uses and sliding speeds (:func:`slipmj.gripper.friction.update_stuck_free`);
   then the coefficient for the next step (:func:`slipmj.gripper.friction.coefficient`:
   mu_static stuck, mu sliding);
4. the controller sees ``v + w(t)`` (band-limited white noise, one realisation shared by
   every simulation) and its output becomes ``ctrl``, the requested total normal force;
   MuJoCo clamps it to the actuator's ctrlrange.

Sampling and sensing (``GripperSettings``; docs/ladder-physics.md): with a
``control_period`` of N timesteps, steps 1-3 run every physics step and step 4 only every
N-th: the controller samples at t_k = k N dt and its output is held (zero-order hold)
until the next sample, the command from the sample at t_k acting from t_k on, as the
per-step loop's one step of delay (N = 1 is that loop, bit for bit). With
``slip_sensor="tactile"`` the controller's v is the scene's tactile sensors' reading
(:meth:`~slipmj.gripper.stepping.BatchStepper.tactile_velocity`: the taxels' speeds along
the slip, one physics step old), never the state; the friction law keeps reading the
state, as physics does. ``extras['sensor_delay']`` = the sensor's lag (0, or one physics
step for the tactile sensor) + half the control period (the hold's mean delay), s. A
free object sticks where its friction ends inside its cones in a step that stopped its
contacts (:func:`slipmj.gripper.friction.update_stuck_free`): its cones alone cannot
tell, since a box that slides while it turns has a contact inside its cone at the
turn's centre. The free-object scenes solve the friction to a stated noslip tolerance
(``scene.yaml``, ``solvers.noslip``) so that the cones are the solver's converged answer.

Converged near rest: a free object's noslip sweeps are capped per step (the scene's
``noslip_iterations``: 30-300, which a sliding object meets in 8-20 sweeps) and raised
to the scene's near-stop cap (20,000) on the steps that may stop it: where its contact
speed reaches zero within ``NEAR_STOP_STEPS`` steps at the last step's deceleration, and
for ``NEAR_STOP_HOLD`` after it stuck. An object that comes to rest without that
deceleration (the off-centre block's swing dying out on its cones' edge) needs more
sweeps than the sliding cap: the block 10 and 15 mm off-centre 390-8,500 a step. Capped
there, it crept on the solver's residue (6.6e-8 m/s and 2.8e-6 rad/s on the 15 mm block,
PI 44.5/450.2, to the end of the run). So from the first step whose sweeps reach the
sliding cap while its contacts are slower than ``V_CONVERGED``, each step gets the
near-stop cap until they are faster again: that run then comes to rest at 1.3e-10 m/s
and 5.6e-9 rad/s, as with ten times the sweeps (``solver="tight"`` at the same step: the
same slip to 1e-9 m). The rule gives up, and the run goes back to the sliding cap and
creeps on it as before (``noslip_capped_steps`` counts those steps), where the object
has not come to rest (``V_FROZEN_FREE``) within ``CONVERGE_TIME`` or the near-stop cap
fell short on ``UNRESOLVED_STEPS`` steps in a row: near critical damping the centred
block's approach to a stop (PI 63/495, 64/500) needs 5,000 to more than 20,000 sweeps a
step for seconds, and an over-damped creep never comes to rest (the decaying end takes
it before its sweeps reach the cap).

Start of the grasp (t = 0): the bar slips at v0 and the controller's first output is
``u0 = K_P (v0 + w(0))``. Before t = 0 the contact is settled for ``SETTLE_TIME`` with
the actuator charged (activation = u0, clamped to the ctrlrange) and the bar held at
slip 0, velocity v0, so the pads' penetration and the solver's warm start are those of
the sliding grasp. The clock and the slip are then set to 0. Without lag, or with
``plant.lag_start == "command"``, the fingers go on squeezing with u0. With lag and
``lag_start == "zero"`` (the default) the actuator state is set to 0, as the 1-D
model's f_n(0) = 0, and the fingers are put back to just touching the bar (at rest), so
the released contact does not throw them off; the lag builds the force up from nothing.

Each simulation ends on its own, and only the live ones are stepped
(``BatchStepper.step(live)``):

* **released** (every scene): the object leaves the grasp on the first step whose slip
  through the grasp passes the scene's usable slip (the object's trailing end past the
  pads' leading end, computed from the geometry, :class:`slipmj.gripper.scene.SceneIndex`;
  a free object's slip is taken along its own axis, so a turned one leaves when its end
  passes the pads, :meth:`~slipmj.gripper.stepping.BatchStepper.slip_in_grasp`). The run
  ends on that step: ``dropped`` is set, ``extras['release_slip']`` is that slip there (m),
  and MNF and TSD are those up to the release, never a fall;

* **settled** (the built-in PI and MPI): stuck for ``SETTLED_HOLD``, at rest
  (|v| < ``V_FROZEN``), the actuator force on a command that no longer changes, and no
  noise: nothing can change any more (a held bar does not creep, README), so the metrics
  are those at ``duration`` to round-off (measured: at most 2e-11 relative on TSD, 1e-9 on
  MNF with a lag, ``SETTLED_FORCE_TOL``). A free object must also be held with margin:
  its contacts at rest (``V_FROZEN_FREE``, ``W_FROZEN``) and every contact's cone use of
  the step at most ``1 - HOLD_MARGIN`` at mu_static, so its own contact forces hold it
  inside every cone; its creep (1e-12 m/s) cannot use up that margin, and its metrics
  are those at ``duration`` within 1e-6 (tests check MNF and TSD against runs stepped to
  the end). A user's controller might change its command while the object is held, so
  its runs are stepped to the end;
* **continued** (``end_early``, not while recording series): for the built-in linear PI
  without lag, noise or a friction law other than Coulomb, on the bar, once MuJoCo's own
  steps are the sliding loop's affine recurrence (:mod:`slipmj.core.sliding_pi`: over the
  last end-check interval every step's acceleration was that of the driving force and
  the friction ``mu`` times the *applied* force, to ``CONTINUE_TOL`` of the driving
  force: the pads' contact force has settled on the actuator's) and the recurrence says
  the bar slides to ``duration`` (never sticks), stays on the pads, is never pushed with
  a command outside the actuator's range and has its largest force behind it, the rest of
  the run is that recurrence in closed form: the slip and velocity at ``duration``.
  The over-damped PI runs that never stop (two thirds of the paper's grid) end here, in
  about 0.1-0.7 s of simulated time instead of up to ``duration``. MNF is then MuJoCo's
  own and TSD that of the run stepped to ``duration`` within 1e-6 relative (measured:
  1e-10 or less; tests check both against full-length runs), the stop time the same
  (none).
  ``extras['continued']`` marks those runs; ``contact_force_rms_dev``,
  ``mnf_contact`` and ``contact_points`` count only the steps taken.

* **decaying** (``end_early``, not while recording): for the built-in linear PI without
  lag, noise or a friction law other than Coulomb, on a free object, where the continued
  end does not apply. An over-damped PI run that never stops slides ever slower towards
  the slip where ``mu K_I`` times it holds the weight: once its fast modes have died, the
  whole closed loop (the object on its cones, the pads, the sampled controller, the tactile
  sensor: linear while every contact slides the same way) is one geometric mode, each
  end-check interval's slip the fraction q of the one before; near critical damping a
  second mode lives as long as the solver stays converged, and the increments are two
  modes, ``A q^j + B r^j``. Where the last ``DECAY_INTERVALS`` increments are one or two
  such modes (:mod:`slipmj.core.slide_tail`: one ratio to 1e-6 of ``1 - q``, or the
  two-mode recurrence to 1e-7 of each increment), the applied force falls at every
  check (the largest is behind), the rest of the slip (the modes' sum to ``duration``)
  is at most ``DECAY_TAIL`` of the slip so far and keeps the object in the grasp, the
  run ends there with that sum added: the slip at
  ``duration``, the stop time none (it never stops), MNF MuJoCo's own. Measured on the
  block (PI 100/500): q = 0.97327557 per 5 ms (5.417 /s; the 1-D slow root 5.420 /s),
  MuJoCo's increments on it to 8 digits until noslip reaches its per-step cap (1.45 s,
  3e-5 m/s); the run ends at 0.73 s instead of 10 s, its TSD that of the run stepped to
  1.4 s within 1.4e-13 (tests). Stepped on past the cap, unconverged noslip lets the
  block creep: 1.3e-5 m more TSD by 10 s and a stop reported at 8.4 s with the shipped
  solver, 1.1e-6 m and no stop with the tight one: a solver setting, which the decaying
  end does not carry. An object that turns a little while it slides (the jaws' box,
  1e-6 rad/s) ends the same way where its slip is geometric; ``max_rotation``, like the
  counts of a continued run, covers the steps taken.

* **resting** (``end_early``, not while recording; the built-in controllers, no noise):
  a free object can come to rest on its cones without the stop the stuck test looks for
  (a swing that dies out slowly leaves the off-centre block at its kinetic limit, every
  contact on its cone, creeping at 6e-11 m/s and turning at 2.4e-9 rad/s: it never
  sticks, as the paper's creeping PI never stops), or stick with a contact on the edge of
  its static cone (PI 46.9/410.8 on that block), so not held with margin. Either ends
  where its slip over each of
  the last ``DECAY_INTERVALS`` end checks was no more than the one before (to the
  solver's noise at rest, ``REST_PACE_NOISE``: stuck on its cone's edge, PI 48/408.6,
  the 10 mm block creeps 5e-12 m/s, each check's slip within 1 % of the last), its slip and
  contact speeds are below ``V_FROZEN_FREE`` (over a 10 s run 1e-8 m more at most, 1e-6
  of the grid's least TSD), its turn over the rest of the run at its present rate stays
  under ``REST_TURN`` or ``REST_TURN_SHARE`` of its largest rotation so far,
  the actuator force is on its command, and the command's drift at its present pace
  stays below the largest force so far. Its metrics are those of now, its stop time
  its own (none where it never stuck), as the run stepped to the end has them (tests).

``end_early=False`` steps every simulation to ``duration`` unless it is released (neither
the settled end nor the continued, decaying or resting end applies); ``end_at_release=False``
steps a released object on through its fall too (its MNF and TSD then count the fall:
a reference for the release's test, and what the loop did before it ended there).

Metrics: MNF is the maximum of the *applied* normal force: the actuator force after its
lag and the actuator's clamp (the paper's f_n; the command itself when tau = 0 and the
command is within range). TSD is the trapezoid rule of the slip-velocity samples, which
for MuJoCo's Euler step is ``slip + dt (v0 - v_end) / 2`` exactly: MuJoCo's own slip is a
right Riemann sum of v and under-counts by ``v0 dt / 2`` (0.5 mm at 1 ms, 6 % of the
grid's smallest TSD); the trapezoid removes that bias. ``extras`` adds:

* ``tsd_euler``: the bar's slip as MuJoCo integrates it (the joint position), m;
* ``ended_at``: when the simulation stopped being stepped, s (``duration`` if it ran
  to the end); ``continued``: its end computed, by the sliding recurrence on the bar or
  by the decaying slide's geometric sum on a free object (above);
* ``mnf_command``: max of the controller's output (beyond the ctrlrange where it
  saturated; ``saturated`` marks those, and the simulate functions warn);
* ``mnf_contact``: max of the *measured* normal force, the pads' contact-sensor sum
  averaged over each recording interval (``RECORD_DT``), the series
  ``contact_normal_force`` being those interval means;
* ``contact_force_rms_dev``: rms over the sliding steps (v > 1 mm/s) of
  (contact normal force - applied force) / applied force, step by step: how much the
  contact force chatters (0 with the noslip solver);
* ``dropped`` (the object left the grasp: the run ended there), ``release_slip`` (its
  slip on that step, m; NaN where held), ``timestep``;
* ``max_rotation``: a free object's largest rotation from its start orientation, rad
  (NaN for a slide joint); ``contact_points``: the mean number of pad contact points over
  the sliding steps (NaN if none); ``contact_points_min``: the fewest over the run's
  steps (pads walking off a turned object's face); ``pad_off_steps``: the steps on which
  some pad touched the object at no point while the actuators pressed it and the object
  was held (a pad that bounced off, or walked off a turned object's face); ``sensor_delay`` and
  ``control_period``, s;
* ``max_cone_use``: a free object's largest contact cone use in its last step (-): below
  1 where its contact forces hold it, 1 where it slides; NaN where it dropped or for a
  slide object;
* ``noslip_capped_steps``: steps whose solver iterations passed the scene's noslip cap
  (its sweeps did not reach the tolerance; MuJoCo counts the main solver's iterations in
  the same number, so this is an upper bound); 0 for the bar's single pass.

With a control period above one step, the tactile sensor or a free object, the continued
end (the per-step loop on the bar's state only) is not used; the settled end (a held
free object: held with margin, above), the decaying end (a free object) and the release
are, and each is exact.
"""

from __future__ import annotations

import numpy as np

from slipmj.core import slide_tail, sliding_pi
from slipmj.core.controllers import Controller, PIController
from slipmj.core.noise import BandLimitedWhiteNoise
from slipmj.core.results import RECORD_DT, RunResult
from slipmj.gripper import friction
from slipmj.gripper.plant_arrays import PlantArrays
from slipmj.gripper.settings import GripperSettings
from slipmj.gripper.stepping import SingleStepper

#: Contact settling before t = 0 (s): 10 contact time constants (2 steps each) at the
#: scene's 1 ms step, 20 steps.
SETTLE_TIME = 0.02  # (s)
#: Speeds above this are a blown-up simulation.
V_DIVERGED = 1e3  # (m/s)
#: A simulation of a deterministic run (no noise) that has been stuck this long, at rest
#: (|v| < ``V_FROZEN``), with the actuator force settled on a command that no longer
#: changes, can change no more: it ends there instead of being stepped on to
#: ``duration``. A held bar does not creep (README), so its metrics are those at
#: ``duration``.
SETTLED_HOLD = 0.02  # (s)
#: A stuck bar moves at 1e-19 m/s or less 20 ms after its stop (measured).
V_FROZEN = 1e-12  # (m/s)
#: Simulations per batch of a large sweep (sorted by when they are expected to end, see
#: ``slipmj.gripper.simulate``); large enough that mujoco.batch runs at full speed.
SUB_BATCH = 1024
#: The continued end's test of MuJoCo's steps (-): over an end-check interval, every
#: step's ``|m dv / dt - (F - mu f)|`` at most this fraction of the driving force F (f:
#: the applied actuator force). It is ``mu |N - f| / F`` for the contact's normal force
#: N; the continued TSD then moves by about 1e-3 of it (measured), 1e-10 here.
CONTINUE_TOL = 1e-7  # (-)
#: How often the loop looks for simulations that are done (s): a multiple of
#: ``RECORD_DT``; a simulation runs at most this much longer than it needs to, and the
#: check's own cost stays a few % of the step's.
END_CHECK_DT = 5e-3  # (s)
#: The actuator force counts as settled within this fraction of the command.
SETTLED_FORCE_TOL = 1e-9  # (-)

#: A command this fraction of the top of the pads' range above it is at the top, not
#: beyond it: the force map's products round (an imported hand whose actuator ends at
#: 100 N computes its top as 99.99999999999999 N, and K_P = 100 at 1 m/s asks 100 N).
RANGE_TOL = 1e-9  # (-)
#: A held free box creeps: 9.9e-12 m/s 20 ms after MPI 20/30's stop on the patch scene
#: (Newton's solver holding 8 coupled contacts at impratio 1e4; measured). Below this it
#: counts as at rest: over a 10 s run it could slip 1e-8 m more, 1e-6 of the grid's least
#: TSD (m/s).
V_FROZEN_FREE = 1e-9  # (m/s)
#: A held free object turning slower than this counts as at rest (rad/s): 1e-8 rad more
#: over 10 s.
W_FROZEN = 1e-9  # (rad/s)
#: A held free object ends its run only if MuJoCo's own contact forces hold it with this
#: margin: every contact's cone use at most 1 - HOLD_MARGIN (-). Its creep (1e-12 m/s)
#: could not use up the margin in a 10 s run.
HOLD_MARGIN = 1e-3  # (-)
#: A free object's next step may stop it where its contact speed would reach zero within
#: this many steps at the last step's deceleration: there noslip gets the scene's
#: near-stop cap, so that the stop is solved to the tolerance (-).
NEAR_STOP_STEPS = 3.0  # (-)
#: ... and for this long after it stuck (the stop's residue falls 100-fold a step), s.
NEAR_STOP_HOLD = 2e-3  # (s)
#: The decaying end (module doc): the slip increments over this many end-check
#: intervals in a row are one or two geometric modes (:mod:`slipmj.core.slide_tail`; MuJoCo's
#: own increments follow one mode to 4e-8 of 1 - q on the block) (-).
DECAY_INTERVALS = 7
#: ... and the rest of the slip, the modes' sum, is at most this fraction of the slip so
#: far (-): the sum's error (1e-6 of it or less, the modes' tolerances) is then 1e-8 of TSD.
DECAY_TAIL = 1e-2  # (-)
#: The resting end (module doc): a free object at rest on its cones turns by at most this
#: over the rest of its run (rad), or by ``REST_TURN_SHARE`` of its largest rotation so
#: far where that is more: ``max_rotation`` moves by that or less, as TSD by 1e-6 of itself
#: (the off-centre blocks turn 0.2-1.2 rad; at rest on its cones' edge the 10 mm one,
#: PI 38.1/500, turns on at a steady 2.8e-8 rad/s, its noslip converged in 8,500 sweeps a
#: step: 2.6e-7 rad over the rest of a 10 s run, 4e-7 of its 0.67 rad).
REST_TURN = 1e-7  # (rad)
#: ... the share of its largest rotation so far (-).
REST_TURN_SHARE = 1e-6  # (-)
#: A free object slower than this (its largest contact speed) whose step ran noslip to
#: the sliding cap gets the near-stop cap until it is faster again (m/s): noslip converges
#: in 8-20 sweeps while it slides faster (the block, measured), so only a stop or a rest
#: on the cones' edge needs more.
V_CONVERGED = 1e-3  # (m/s)
#: ... and its slip over an end check may exceed the one before by this pace times the
#: interval (m/s): the solver's noise at rest (stuck on its cone's edge the 10 mm
#: off-centre block creeps 5.02-5.08e-12 m/s from one check to the next, measured).
REST_PACE_NOISE = 1e-12  # (m/s)
#: ... for at most this long unless it has come to rest (s), then the sliding cap again
#: until it is faster: the rests it resolves come within 0.25 s of the first capped step
#: (the off-centre blocks, 390-8,500 sweeps a step, measured); the approach to a stop near
#: critical damping does not (the centred block, PI 63/495: 5,500 sweeps a step on
#: average for seconds), nor does an over-damped creep (which the decaying end takes).
CONVERGE_TIME = 0.3  # (s)
#: ... or until this many steps in a row ran to the near-stop cap unconverged (-): the
#: centred block under PI 64/500 from 0.36 s on, every step.
UNRESOLVED_STEPS = 10
#: Slip speed above which a step counts as sliding for ``contact_force_rms_dev``.
V_SLIDING = 1e-3  # (m/s)


def continued_end_applies(settings: GripperSettings, timestep: float, free: bool) -> bool:
    """Whether the continued end can apply on ``settings`` at ``timestep`` (s) to an object
    on a free joint (``free``) or a slide joint: the recurrence is the per-step PI read
    from the state, on the bar; a sampled or tactile loop is another system, and a free
    object is not that plant (it may turn), so only the settled end (exact on any rung) is
    kept there. The loop and the estimate (:mod:`slipmj.gripper.run_cost`) both ask here."""
    per_step = settings.control_steps(timestep) == 1 and settings.slip_sensor != "tactile"
    return per_step and not free


def beyond_top(command: np.ndarray, top: float) -> np.ndarray:
    """Where a command (N) asks more than the pads can be made to press (``top``, N),
    past rounding (``RANGE_TOL``): a saturated run."""
    return np.asarray(command) > top + RANGE_TOL * abs(top)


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
      end_early: continue PI's sliding runs in closed form once MuJoCo's steps
        are the recurrence (never while recording).
      end_at_release: end a simulation on the step its object leaves the grasp.
      end_settled: end simulations once settled (only with the built-in controllers;
        False: step all to ``duration``, as a benchmark of the stepping itself wants).
    """

    def __init__(
        self,
        backend,
        controller,
        params: PlantArrays,
        duration: float,
        dt: float,
        record: bool,
        end_early: bool = True,
        end_settled: bool = True,
        end_at_release: bool = True,
        settings: GripperSettings | None = None,
    ):
        self.be, self.p, self.dt = backend, params, dt
        self.controller = controller
        settings = settings or GripperSettings()
        # the controller's own rate (ZOH) and sensor (module doc, "Sampling and sensing")
        self.every = settings.control_steps(dt)
        self.control_dt = self.every * dt
        self.tactile = settings.slip_sensor == "tactile"
        self.sensor_delay = (dt if self.tactile else 0.0) + 0.5 * self.control_dt
        n = backend.velocity.shape[0]
        self.nstep = int(round(duration / dt))
        noise = BandLimitedWhiteNoise(params.noise_psd, params.noise_dt, duration, params.seed)
        self.noise = noise(np.arange(self.nstep + 1) * dt)  # w(t_k), shared, (nstep+1,)
        self.k = 0
        self.stuck = np.zeros(n, bool)
        self.stuck_since = np.full(n, np.nan)
        # the coefficient of the next (then: last) step; the bar starts sliding at v0
        self.mu_used = friction.coefficient(self.stuck, np.abs(params.v0), params, np.zeros(n))
        self.y_floor = friction.y_floor(params.mass)
        self.dropped = np.zeros(n, bool)
        self.runaway = np.zeros(n, bool)
        self.record_every = max(1, int(round(RECORD_DT / dt)))
        self.check_every = self.record_every * max(1, int(round(END_CHECK_DT / RECORD_DT)))
        self.contact_sum = np.zeros(n)  # N summed over the current recording interval
        self.dev2_sum = np.zeros(n)  # for contact_force_rms_dev
        self.sliding_steps = np.zeros(n)
        self.points_sum = np.zeros(n)  # pad contact points summed over the sliding steps
        self.free = bool(backend.index.free)
        # the free objects' stop rule reads converged cones: the scenes whose noslip is
        # solved to a stated tolerance, with its near-stop cap; another free scene (no
        # tolerance stated) keeps the summed cone rule
        self.stop_rule = self.free and backend.index.noslip_near_stop is not None
        self.max_rotation = np.zeros(n)  # rad
        self.points_min = np.full(n, np.inf)  # the fewest pad contact points while live
        self.pad_off_steps = np.zeros(n, int)  # steps a pad pressed by the drive left the object
        self.speed_before = np.full(n, np.inf)  # a free object's contact speed, m/s
        self.near_stop = np.zeros(n, bool)  # the next step may stop it (noslip's cap)
        # s: when a slow object's noslip reached the sliding cap and it began to get the
        # near-stop cap (module doc, "Converged near rest"); NaN where it does not
        self.converge_since = np.full(n, np.nan)
        self.unresolved = np.zeros(n, bool)  # slow, and converging did not resolve it
        self.near_cap_short = np.zeros(n, int)  # steps in a row the near-stop cap fell short
        self.cap_near_stop = self.near_stop
        self.release_slip = np.full(n, np.nan)  # m, where the object left the grasp
        # steps whose noslip sweeps reached the model's cap (not converged to its
        # tolerance); a cap of 1 (the bar: one exact pass) is not counted
        self.noslip_cap = int(backend.model.opt.noslip_iterations)
        self.capped_steps = np.zeros(n, int)
        self._never_capped = np.zeros(n, bool)
        self.u = np.zeros(n)  # the command held until the next control sample, N
        # per watched geom (not a pad), whether it touched the object while held
        self.strays = np.zeros((n, len(backend.index.strays)), bool)
        self.series = None
        self.qpos = None  # (nt, nq) joint positions, recorded on a single MjData for rendering
        self.live = np.ones(n, bool)
        self._all_live = True  # then every simulation is stepped (no ids to pass)
        self.ended_at = np.full(n, float(duration))
        self.continued = np.zeros(n, bool)
        self.slip_end = np.zeros(n)  # a continued run's slip and velocity at duration
        self.velocity_end = np.zeros(n)
        self.last_check = np.zeros(n)  # the command at the previous end check, N
        self.ended_index = np.full(n, -1)  # last recorded sample of an ended simulation
        # A user's controller may change its command while the bar is held (a time
        # dependence), so only the built-in law's runs end settled.
        self.end_settled = end_settled and isinstance(controller, PIController)
        self.end_at_release = end_at_release
        self.continuable = None  # (n,) bool: where the continued end applies
        self.decaying = None  # (n,) bool: where the decaying end applies (a free object)
        if end_early and not record and isinstance(controller, PIController):
            # the built-in linear PI without lag, noise or another friction law: the bar's
            # sliding recurrence, or a free object's slide of geometric modes
            linear = sliding_pi.applies(
                monotonic=controller.monotonic,
                tau=params.tau,
                viscous=params.viscous,
                stribeck=params.stribeck,
                noise_psd=params.noise_psd,
            )
            mask = linear if linear.any() else None
            if continued_end_applies(settings, dt, self.free):
                self.continuable = mask
            elif self.free:
                self.decaying = mask
        # the resting end (module doc): a free object's built-in run without noise
        self.resting = (
            end_early and not record and self.free and self.end_settled and params.noise_psd == 0
        )
        # the slip and applied force at the last DECAY_INTERVALS + 1 end checks, oldest first
        self.slip_checks = np.full((n, DECAY_INTERVALS + 1), np.nan)
        self.force_checks = np.full((n, DECAY_INTERVALS + 1), np.nan)
        self.drive = params.mass * params.gravity + params.disturbance  # F, N
        self.residual = np.zeros(n)  # the interval's largest recurrence residual / F
        if record:
            nt = self.nstep // self.record_every + 1
            self.series = {k: np.zeros((n, nt)) for k in ("velocity", "slip", "force", "contact")}
            self.t = np.arange(nt) * self.record_every * dt
            if isinstance(backend, SingleStepper):
                self.qpos = np.zeros((nt, backend.model.nq))
        self._settle()

    def _normal(self):
        return self.be.normal()

    def _write_friction(self):
        if self.be.index.lifted:
            self.be.set_friction(*friction.tangent_coefficients(self.mu_used, self.y_floor))
        else:  # both tangents carry the slip's coefficient (a free object may move across)
            self.be.set_friction(self.mu_used, self.mu_used)
        self.be.set_impratio(self.stuck)
        self.be.set_noslip_cap(self.near_stop)
        self.cap_near_stop = self.near_stop.copy()  # what the coming step is solved with

    def _settle(self):
        be, p = self.be, self.p
        u0 = np.asarray(self.controller.reset(p.v0 + self.noise[0]), dtype=float)
        f0 = np.minimum(u0, be.index.grip_max)  # what the actuator can apply
        be.set_ctrl(u0)
        self.u = u0
        be.set_act(f0)  # the actuator force is already built (no lag transient)
        be.preload_springs(f0)  # finger springs (if any) carry it already
        be.set_disturbance(p.disturbance)
        self._write_friction()  # mu: the bar slides at v0
        # a linkage that rings longer than the pads' contact (the load check measured it)
        settle = max(SETTLE_TIME, be.index.settle_time)
        for _ in range(max(1, int(round(settle / self.dt)))):
            be.hold(p.v0)
            be.step()
        be.hold(p.v0)
        be.reset_clock()
        normal = self._normal()
        # lag_start zero: the actuator's force starts from 0 at t = 0 and the lag builds it
        # up. The fingers go back to touching without penetration, at rest: left where
        # the settle under u0 put them, the released contact would throw them off.
        zero = (p.tau > 0) & p.lag_zero
        if zero.any():
            be.set_act(np.where(zero, 0.0, be.act))
            be.release_fingers(zero)
            normal = np.where(zero, 0.0, normal)
            f0 = np.where(zero, 0.0, f0)
        self.mnf = f0.copy()
        self.mnf_command = u0.copy()
        self.least_command = u0.copy()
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
        be, p, live = self.be, self.p, self.live
        self._write_friction()
        mu_step = self.mu_used  # the coefficient of this step
        be.step(None if self._all_live else live)
        self.k += 1
        t = self.k * self.dt
        v = be.velocity.copy()
        force = be.force.copy()  # applied during the step just taken
        normal = self._normal()
        if self.continuable is not None:  # the bar's acceleration against the recurrence's
            c = self.controller
            accel = (v - c.last_velocity) * (p.mass / self.dt)
            miss = np.abs(accel - (self.drive - mu_step * force)) / self.drive
            np.maximum(self.residual, miss, out=self.residual)
        # noslip not converged in this step (never on the bar's one exact pass: no work)
        capped = self._capped(live) if self.noslip_cap > 1 else self._never_capped
        # a free object: stuck once its contacts are at rest (its cones cannot tell, see
        # friction.update_stuck_at_rest); a slide object: its friction against the cone
        if be.per_contact and not self.stop_rule:  # cones not solved to a tolerance
            self.stuck, entered, left = friction.update_stuck(
                self.stuck, be.cone_friction(self.mu_used), normal, self.mu_used
            )
        elif be.per_contact:
            total_use = be.cone_friction(self.mu_used) / np.where(
                normal > 0, self.mu_used * normal, 1.0
            )
            speed = be.contact_speed()
            self.stuck, entered, left = friction.update_stuck_free(
                self.stuck, speed, self.speed_before, normal, total_use
            )
            # the next step may stop the object: its speed reaches zero within
            # NEAR_STOP_STEPS steps at this step's deceleration (or it stuck moments ago)
            slowing = self.speed_before - speed
            self.near_stop = (slowing > 0) & (speed < NEAR_STOP_STEPS * slowing)
            self.speed_before = speed
            # a slow object whose step ran noslip to the sliding cap is solved with the
            # near-stop cap until it moves fast again (at rest on its cones' edge the
            # off-centre block needs 390-8,500 sweeps; capped at 300 it creeps on the
            # solver's residue), unless it has not come to rest within CONVERGE_TIME or
            # the near-stop cap fell short UNRESOLVED_STEPS steps in a row (module doc,
            # "Converged near rest")
            slow = speed < V_CONVERGED
            since = self.converge_since  # NaN where it is not converging
            start = capped & slow & np.isnan(since) & ~self.unresolved
            since = np.where(start, t, since)
            short = capped & self.cap_near_stop
            self.near_cap_short = np.where(short, self.near_cap_short + 1, 0)
            with np.errstate(invalid="ignore"):
                over = (t - since > CONVERGE_TIME) & (speed > V_FROZEN_FREE)  # at rest: stays
            over |= self.near_cap_short >= UNRESOLVED_STEPS
            self.unresolved = (self.unresolved | over) & slow
            self.converge_since = np.where(slow & ~self.unresolved, since, np.nan)
            self.near_stop |= np.isfinite(self.converge_since)
        else:
            self.stuck, entered, left = friction.update_stuck(
                self.stuck, np.abs(be.friction()), normal, self.mu_used
            )
        if entered.any() or left.any():
            self.stuck_since = np.where(entered, t, np.where(left, np.nan, self.stuck_since))
        if self.stop_rule:  # and the stop's settling steps: converge them too
            self.near_stop |= self.stuck & (t - self.stuck_since < NEAR_STOP_HOLD)
        self.mu_used = friction.coefficient(self.stuck, np.abs(v), p, normal)
        if self.k % self.every == 0:  # a control sample; between samples the command holds
            measured = be.tactile_velocity() if self.tactile else v
            self.u = u = self.controller.step(measured + self.noise[self.k], self.control_dt)
            be.set_ctrl(u)
        else:
            u = self.u
        if self.free:
            np.maximum(self.max_rotation, be.rotation(), out=self.max_rotation)
        # an ended simulation is not stepped: its force, velocity and contact stay as they
        # were, but the controller's state moves on; its command must not count
        np.maximum(self.mnf, force, out=self.mnf)
        np.maximum(
            self.mnf_command,
            u if self._all_live else np.where(live, u, -np.inf),
            out=self.mnf_command,
        )
        if be.index.mapped:  # a spring's preload may set a floor under the pads' force
            np.minimum(
                self.least_command,
                u if self._all_live else np.where(live, u, np.inf),
                out=self.least_command,
            )
        if self.strays.shape[1]:
            self.strays |= be.stray_contacts() & (live & ~self.dropped)[:, None]
        self.contact_sum += normal
        sliding = (v > V_SLIDING) & (force > 0) & live
        dev = (normal - force) / np.where(sliding, force, 1.0)
        self.dev2_sum += np.where(sliding, dev * dev, 0.0)
        self.sliding_steps += sliding
        points = be.contact_points()
        self.points_sum += np.where(sliding, points, 0.0)
        np.minimum(self.points_min, np.where(live, points, np.inf), out=self.points_min)
        # a pad off the object while the actuators press it: it bounced (a held object's
        # pads never leave it; a dropped one's do, and that is counted as dropped)
        self.pad_off_steps += be.pads_off() & (force > 0) & live & ~self.dropped
        if self.noslip_cap > 1:
            self.capped_steps += capped
        # the object leaves the grasp: the run ends on that step (module doc, "Ending")
        slip = be.slip
        through = be.slip_in_grasp()  # along the object: a turned one leaves sooner
        released = live & ~self.dropped & (through > be.index.usable_slip)
        if released.any():
            self.dropped |= released
            self.release_slip[released] = through[released]
            if self.end_at_release:
                self._end(released, t)
                live = self.live
                if not live.any():
                    self.k = self.nstep
                    return False
        if self.k % self.record_every == 0:
            # a blown-up state stays blown up: checking once an interval is enough
            self.runaway |= ~np.isfinite(v) | (np.abs(v) > V_DIVERGED)
            measured = self.contact_sum / self.record_every  # the interval's mean
            self.contact_sum[:] = 0.0
            np.maximum(self.mnf_contact, measured, out=self.mnf_contact)
            x = slip.copy()
            if self.series is not None:
                self._record(self.k // self.record_every, v, x, force, measured)
            if self.k % self.check_every == 0:  # a multiple of record_every
                be.refresh_map()  # a linkage's force map at its pose (where it moves)
                self._end_where_done(t, v, force, u, x)
                if not self.live.any():
                    self.k = self.nstep
                    return False
        return True

    def _capped(self, live: np.ndarray) -> np.ndarray:
        """Where the step just taken ran noslip's sweeps to the cap it had (the near-stop
        cap or the sliding one): not converged to the scene's tolerance, ``(n,)`` bool.
        Only for a cap above 1 (the bar's one pass is exact)."""
        ix = self.be.index
        cap = self.noslip_cap
        if ix.noslip_near_stop is not None:
            cap = np.where(self.cap_near_stop, ix.noslip_near_stop, ix.noslip_sliding)
        return live & (self.be.solver_iterations() > cap)

    def _end_where_done(self, t, v, force, u, x) -> None:
        """Ends the live simulations that are done (see the module doc)."""
        live = self.live
        scale = np.maximum(np.abs(u), 1.0)
        done = np.zeros_like(live)
        speed = spin = held = on_command = None  # what the resting end reads too
        if self.p.noise_psd == 0 and self.end_settled:
            held = self.stuck & (t - self.stuck_since >= SETTLED_HOLD)
            on_command = np.abs(force - u) <= SETTLED_FORCE_TOL * scale
            steady = on_command & (np.abs(u - self.last_check) <= SETTLED_FORCE_TOL * scale)
            if self.free:  # held with margin by its own contact forces, at rest
                be = self.be
                speed, spin = be.contact_speed(), be.angular_speed()
                rest = (
                    (speed < V_FROZEN_FREE)
                    & (spin < W_FROZEN)
                    & (be.max_cone_use(self.mu_used) <= 1.0 - HOLD_MARGIN)
                )
            else:
                rest = np.abs(v) < V_FROZEN
            done = live & held & steady & rest
        self.last_check = u.copy()
        if self.continuable is not None:
            done |= self._continue_where_sliding(v, x, live & ~done)
        if self.decaying is not None or self.resting:
            self._remember_checks(x)
        if self.decaying is not None:
            done |= self._sum_where_decaying(x, live & ~done)
        if self.resting:  # (it implies the settled branch above ran, on a free object)
            done |= self._end_where_resting(live & ~done, held, on_command, speed, spin)
        # a blown-up or failed simulation gives NaN metrics whenever it ends: end it now
        done |= live & self.runaway
        failed = getattr(self.be, "failed", None)
        if failed is not None:
            done |= live & failed
        if done.any():
            self._end(done, t)

    def end_now(self, done: np.ndarray) -> None:
        """Stops stepping the simulations ``done`` (``(n,)`` bool) here: the step cost's
        calibration (:mod:`slipmj.gripper.run_cost`) times the loop as a run steps it once
        its first simulations have ended, only the live ones stepped."""
        self._end(np.asarray(done, bool), self.k * self.dt)

    def _end(self, done: np.ndarray, t: float) -> None:
        """Stops stepping the simulations ``done`` at time ``t`` (s)."""
        self.live = self.live & ~done
        self._all_live = False
        self.ended_at[done] = t
        self.ended_index[done] = self.k // self.record_every

    def _continue_where_sliding(self, v, x, live) -> np.ndarray:
        """Where the rest of the run is the sliding recurrence (the module doc,
        "continued"): those runs' end state and largest command, stored; True there."""
        p, c = self.p, self.controller
        ended = np.zeros_like(live)
        if self.k >= self.nstep:  # nothing left to continue
            return ended
        candidates = self.continuable & live & ~self.stuck & (v > 0)
        candidates &= self.residual <= CONTINUE_TOL
        self.residual[:] = 0.0
        ids = np.flatnonzero(candidates)
        if ids.size == 0:
            return ended
        rest = sliding_pi.continue_sliding(
            c.kp[ids],
            c.ki[ids],
            p.mass[ids],
            p.mu[ids],
            self.drive[ids],
            self.dt,
            v[ids],
            c.integral[ids],
            x[ids],
            self.nstep - self.k,
        )
        # the bar slides to the end, stays on the pads, and the actuator applies every
        # command as it is (no clamp); and the largest force is behind it, so that MNF
        # stays MuJoCo's own, bit for bit
        ok = rest.ok & (rest.slip <= self.be.index.usable_slip)
        ok &= (rest.command_min > 0.0) & (rest.command_max <= self.be.index.grip_max)
        ok &= rest.command_max <= self.mnf[ids]
        ids = ids[ok]
        ended[ids] = True
        self.continued[ids] = True
        self.slip_end[ids] = rest.slip[ok]
        self.velocity_end[ids] = rest.velocity[ok]
        return ended

    def _remember_checks(self, x) -> None:
        """This end check's slip ``x`` (m) and applied force, the oldest forgotten."""
        self.slip_checks = np.roll(self.slip_checks, -1, axis=1)
        self.force_checks = np.roll(self.force_checks, -1, axis=1)
        self.slip_checks[:, -1] = x
        self.force_checks[:, -1] = self.be.force

    def _end_where_resting(self, live, held, on_command, speed, spin) -> np.ndarray:
        """Where a free object rests on its cones without having stuck (the module doc,
        "resting"): True there; its metrics are those of now. ``held``, ``on_command``,
        ``speed`` and ``spin`` are the settled end's (stuck for its hold; the actuator
        force on its command; the contact speed, m/s, and the angular speed, rad/s)."""
        be = self.be
        left = (self.nstep - self.k) * self.dt  # s
        step = np.diff(self.slip_checks, axis=1)  # the intervals' slip, m
        grow = REST_PACE_NOISE * END_CHECK_DT  # what the solver's noise may add, m
        with np.errstate(invalid="ignore"):
            slowing = np.all(np.abs(step[:, 1:]) <= np.abs(step[:, :-1]) + grow, axis=1)
        ok = live & ~self.dropped & slowing  # stuck or not: at its cone's edge it may be
        # a stuck one held as long as the settled end holds it (that end's time, if it has
        # the margin)
        ok &= ~self.stuck | held
        ok &= np.abs(step[:, -1]) / END_CHECK_DT <= V_FROZEN_FREE
        turn = np.maximum(REST_TURN, REST_TURN_SHARE * self.max_rotation)  # rad
        ok &= (speed <= V_FROZEN_FREE) & (spin * left <= turn) & on_command
        # the command's drift at this pace over the rest stays under the largest force
        drift = np.abs(np.diff(self.force_checks[:, -2:], axis=1))[:, 0]
        ok &= be.force + drift * (left / END_CHECK_DT) < self.mnf
        return ok

    def _sum_where_decaying(self, x, live) -> np.ndarray:
        """Where the rest of a free object's slide is one or two geometric modes (the
        module doc, "decaying"): its slip and velocity at ``duration`` stored; True there."""
        be = self.be
        ended = np.zeros_like(live)
        steps_left = self.nstep - self.k
        if steps_left <= 0:
            return ended
        candidates = self.decaying & live & ~self.stuck & ~self.dropped
        ids = np.flatnonzero(candidates)
        if ids.size == 0:
            return ended
        intervals, part = divmod(steps_left, self.check_every)
        rest = slide_tail.rest_of_slide(
            np.diff(self.slip_checks[ids], axis=1), intervals, part / self.check_every
        )
        ok = rest.ok & np.all(np.diff(self.force_checks[ids], axis=1) < 0, axis=1)  # max behind
        ok &= rest.slip <= DECAY_TAIL * x[ids]
        ok &= be.slip_in_grasp()[ids] + rest.slip <= be.index.usable_slip
        ended[ids[ok]] = True
        self.continued[ids[ok]] = True
        self.slip_end[ids[ok]] = x[ids[ok]] + rest.slip[ok]
        self.velocity_end[ids[ok]] = be.velocity[ids[ok]] * rest.speed_factor[ok]
        return ended

    def _fill_ended(self) -> None:
        """The recorded series of an ended simulation keep their last values to the end."""
        if self.series is None:
            return
        for i in np.flatnonzero(self.ended_index >= 0):
            last = self.ended_index[i]
            for values in self.series.values():
                values[i, last + 1 :] = values[i, last]
        if self.qpos is not None and self.ended_index[0] >= 0:
            self.qpos[self.ended_index[0] + 1 :] = self.qpos[self.ended_index[0]]

    def result(self, controller: Controller, method: str, duration: float) -> RunResult:
        self._fill_ended()
        c, be, p = self.controller, self.be, self.p
        n = self.mnf.shape[0]
        kp = np.asarray(getattr(c, "kp", np.full(n, np.nan)), dtype=float).copy()
        ki = np.asarray(getattr(c, "ki", np.full(n, np.nan)), dtype=float).copy()
        slip = np.where(self.continued, self.slip_end, be.slip)
        v_end = np.where(self.continued, self.velocity_end, be.velocity)
        self.runaway |= ~np.isfinite(v_end) | (np.abs(v_end) > V_DIVERGED)
        diverged = self.runaway | be.bad_warnings()
        self.dropped |= be.slip_in_grasp() > be.index.usable_slip
        worst_cone = be.max_cone_use(self.mu_used) if be.per_contact else np.full(n, np.nan)
        # Euler: slip_N = dt sum_{k=1..N} v_k, so the trapezoid of v_0..v_N is this
        tsd = np.where(diverged, np.nan, slip + 0.5 * self.dt * (p.v0 - v_end))
        mnf = np.where(diverged, np.nan, self.mnf)
        stop = np.where(self.stuck & ~diverged & ~self.dropped, self.stuck_since, np.nan)
        finite = (np.isfinite(stop) | (ki > 0)) & ~self.dropped & ~diverged
        extras = {
            "tsd_euler": np.where(diverged, np.nan, slip),
            "mnf_command": self.mnf_command.copy(),
            # beyond the force the actuators can make the pads press (below it too, where
            # a spring's preload sets a floor: mapped scenes)
            "saturated": beyond_top(self.mnf_command, be.index.grip_max)
            | (
                be.index.mapped
                & (self.least_command < be.index.grip_min - SETTLED_FORCE_TOL * self.mnf_command)
            ),
            # which watched geoms (not pads) touched the object while it was held
            "stray_contact": self.strays.any(axis=1),
            "stray_geoms": self.strays.copy(),
            "mnf_contact": self.mnf_contact.copy(),
            "contact_force_rms_dev": np.sqrt(self.dev2_sum / np.maximum(self.sliding_steps, 1)),
            "dropped": self.dropped.copy(),
            "timestep": self.dt,
            "ended_at": self.ended_at.copy(),
            "continued": self.continued.copy(),
            "max_rotation": self.max_rotation.copy() if self.free else np.full(n, np.nan),
            "release_slip": self.release_slip.copy(),
            "max_cone_use": np.where(self.dropped | diverged, np.nan, worst_cone),
            "contact_points_min": np.where(np.isfinite(self.points_min), self.points_min, np.nan),
            "pad_off_steps": self.pad_off_steps.copy(),
            "noslip_capped_steps": self.capped_steps.copy(),
            "contact_points": np.where(
                self.sliding_steps > 0,
                self.points_sum / np.maximum(self.sliding_steps, 1),
                np.nan,
            ),
            # per simulation (not scalars), so results.csv carries them for the claims table
            "sensor_delay": np.full(n, self.sensor_delay),
            "control_period": np.full(n, self.control_dt),
        }
        series = {}
        if self.series is not None:
            s = self.series
            series = dict(t=self.t, velocity=s["velocity"], slip=s["slip"], normal_force=s["force"])
            extras["contact_normal_force"] = s["contact"]
        if self.qpos is not None:
            extras["qpos"] = self.qpos
        return RunResult(
            controller=Controller.of(controller),
            kp=kp,
            ki=ki,
            mnf=mnf,
            tsd=tsd,
            stop_time=stop,
            finite_slip=finite,
            diverged=diverged,
            method=method,
            duration=float(duration),
            extras=extras,
            **series,
        )
