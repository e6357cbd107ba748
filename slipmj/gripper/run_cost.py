"""What a MuJoCo run will cost before it runs: when each simulation ends, and what a
step of the closed loop costs on this machine.

A batch of simulations is stepped until its last one has ended (:mod:`slipmj.gripper.loop`
ends each on its own, and steps only the live ones), so its time is

    T = a * (steps of the batch's longest run) + b * (its simulation-steps)

with ``a`` the cost of one call of the batch's step whatever the number of live
simulations (the loop's Python work: controller, friction law, stuck test, sensors;
MuJoCo's fixed cost) and ``b`` the cost of one simulation-step (MuJoCo's physics of one
simulation, split over the batch's threads). Both depend on the scene and its settings:
the free-box rungs cost 3-4 times the bar per step (more contacts, noslip passes, the
per-contact stuck test).

* :func:`expected_ends`: when each simulation ends, from the exact 1-D model and the
  loop's end rules for the run's model (:class:`EndRules`, :func:`end_rules`: a run
  ends once it is stuck and at rest, after its 1-D stop time plus the loop's hold; a PI
  run that never stops on the bar's per-step loop is continued once the pads have
  settled, after about ``CONTINUED_AFTER`` fast time constants; a run whose slip passes
  the object's usable slip is released there). Where the early ends do not apply (a
  user's controller, noise, soft pads that creep) or the closed form does not (lag, a
  friction law, plants that differ), every simulation is taken to run to the end or to
  its release. What the 1-D model cannot know (an off-centre load that turns, drops
  sooner or settles later) a short run of a few of the gains on the model itself
  measures (:mod:`slipmj.gripper.end_probe`).
* :func:`step_cost`: ``a`` and ``b`` measured here and now for the model and settings of
  the run (the closed loop stepped for :data:`CALIBRATION_STEPS` steps at two batch
  sizes, sliding), once per model, settings and thread count in a process.

Units: s.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from slipmj.core import slide_tail, sliding_pi
from slipmj.core.controllers import Controller, PIController
from slipmj.core.plant import Plant
from slipmj.gripper.loop import (
    DECAY_INTERVALS,
    DECAY_TAIL,
    END_CHECK_DT,
    SETTLED_HOLD,
    continued_end_applies,
)

#: Contact settings whose held object creeps, so that it never comes to rest and its run
#: is stepped to the end (docs/ladder.md: the regularised soft pads, 34.7 mm/s).
CREEPING_CONTACTS = ("soft-regularised",)


@dataclass(frozen=True)
class EndRules:
    """Which of the loop's ends can end a run early (:mod:`slipmj.gripper.loop`):
    ``settled`` (a run that stops ends once held at rest), ``continued`` (a PI run that
    never stops, on the bar's per-step loop: continued in closed form), ``decaying`` (such
    a run on a free object: ended on its slow mode's geometric sum) and
    ``usable_slip``, the slip at which the object leaves the grasp and its run ends (m;
    inf: none known); ``turns``: the load can turn a free object in the grasp (its
    centre of mass is off the line through the pads), which the 1-D model does not
    describe, so its ends are measured (:mod:`slipmj.gripper.end_probe`). The
    defaults: the bar's loop, no release."""

    settled: bool = True
    continued: bool = True
    usable_slip: float = math.inf
    turns: bool = False
    decaying: bool = False

    @staticmethod
    def of(
        settings,
        timestep: float,
        free: bool,
        usable_slip: float,
        *,
        lever_arm: float = 0.0,
        end_early: bool = True,
        record: bool = False,
    ) -> EndRules:
        """The rules of a run on ``settings`` at ``timestep`` (s) holding an object on a
        free joint (``free``) or a slide joint, which leaves the grasp after
        ``usable_slip`` (m) and whose centre of mass lies ``lever_arm`` (m) off the line
        through the pads (:func:`lever_arm`); ``end_early`` and ``record`` as the
        run's. Pads that creep never settle; the continued end is never taken while
        recording."""
        early = end_early and settings.contact not in CREEPING_CONTACTS
        continued = early and not record and continued_end_applies(settings, timestep, free)
        turns = free and abs(lever_arm) > CENTRED_WITHIN
        decaying = early and not record and free
        return EndRules(early, continued, float(usable_slip), turns, decaying)


#: A centre of mass this close to the line through the pads counts as on it (m): the
#: shipped scenes' centred objects sit on it to round-off, the off-centre rungs 10 mm off.
CENTRED_WITHIN = 1e-6  # (m)


def lever_arm(loaded) -> float:
    """How far the held object's centre of mass lies off the line through the pads'
    centres, in the pads' plane across the slip, at the scene's keyframe (m): the arm of
    the load's torque about the pads' normal, which turns a free object in the grasp."""
    import mujoco

    model, index = loaded.model, loaded.index
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, index.keyframe)
    mujoco.mj_kinematics(model, data)
    arm = data.xipos[index.object_body] - data.geom_xpos[list(index.pad_geoms)].mean(axis=0)
    across = np.cross(index.direction, index.pad_normals[0])
    return float(arm @ across / np.linalg.norm(across))


#: The scenes' objects as the rules need them: (model digest, settings) -> (free,
#: usable slip, lever arm), read from the compiled model once per process.
_OBJECTS: dict = {}


def end_rules(settings, *, end_early: bool = True, record: bool = False) -> EndRules:
    """:meth:`EndRules.of` for a run on ``settings`` (at its own timestep), the object
    read from its compiled model (once per model and settings in a process)."""
    from slipmj.gripper import model as mm
    from slipmj.gripper import scene as sc

    key = (sc.resolve(settings.scene).digest(), settings)
    if key not in _OBJECTS:
        loaded = mm.load(settings=settings)
        index = loaded.index
        _OBJECTS[key] = (bool(index.free), float(index.usable_slip), lever_arm(loaded))
    free, usable, arm = _OBJECTS[key]
    return EndRules.of(
        settings,
        float(settings.timestep),
        free,
        usable,
        lever_arm=arm,
        end_early=end_early,
        record=record,
    )


#: The kinds of a predicted end (:func:`predicted_ends`): stepped to the run's end, ended
#: settled after its stop, continued in closed form, released (the object left the grasp).
TO_THE_END, SETTLED, CONTINUED, RELEASED = 0, 1, 2, 3


def expected_ends(
    controller: Controller,
    kp,
    ki,
    plant: Plant,
    duration: float,
    rules: EndRules = EndRules(),
) -> np.ndarray:
    """When each simulation is expected to end, s, ``(n,)`` (module doc): its 1-D stop
    plus the loop's hold where ``rules.settled``, a PI run's continued end where
    ``rules.continued``, and where its 1-D slip reaches ``rules.usable_slip`` (its
    release), whichever comes first; ``duration`` where none applies.

    Args:
      controller: the run's controller; kp, ki: its gains, ``(n,)`` each.
      plant: the plant of every simulation.
      duration: the run's length, s.
      rules: which ends apply (:func:`end_rules`).
    """
    return predicted_ends(controller, kp, ki, plant, duration, rules)[0]


def predicted_ends(
    controller: Controller,
    kp,
    ki,
    plant: Plant,
    duration: float,
    rules: EndRules = EndRules(),
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`expected_ends` and the kind of each end (:data:`TO_THE_END`,
    :data:`SETTLED`, :data:`CONTINUED`, :data:`RELEASED`), ``(n,)`` each."""
    kp, ki = np.broadcast_arrays(np.atleast_1d(np.asarray(kp, float)), np.atleast_1d(ki))
    ends = np.full(kp.shape, float(duration))
    kinds = np.full(kp.shape, TO_THE_END)
    if not controller.builtin or plant.noise_psd > 0:
        return ends, kinds
    from slipmj.onedim import closed_form

    if not closed_form.applies(plant, ki):
        return ends, kinds
    if rules.settled:
        stop = np.asarray(closed_form.solve(controller, kp, ki, plant, duration).stop_time, float)
        # stuck at its stop, then held SETTLED_HOLD, seen at the next end check
        stops = np.isfinite(stop) & (stop + SETTLED_HOLD + END_CHECK_DT < duration)
        ends = np.where(stops, stop + SETTLED_HOLD + END_CHECK_DT, ends)
        kinds = np.where(stops, SETTLED, kinds)
        if rules.continued and controller.name == "pi":
            s_fast, _, _ = sliding_pi.pi_modes(kp, ki, plant.mass, plant.mu)
            with np.errstate(divide="ignore", invalid="ignore"):
                tail = CONTINUED_AFTER / np.abs(s_fast)
            goes_on = ~np.isfinite(stop) & np.isfinite(tail) & (tail < duration)
            ends = np.where(goes_on, tail, ends)
            kinds = np.where(goes_on, CONTINUED, kinds)
        if rules.decaying and controller.name == "pi" and plant.tau == 0:
            decayed = decaying_end(kp, ki, plant)
            goes_on = ~np.isfinite(stop) & (decayed < ends)
            ends = np.where(goes_on, decayed, ends)
            kinds = np.where(goes_on, CONTINUED, kinds)
    if math.isfinite(rules.usable_slip):  # released on the step its slip passes the pads
        leaves = closed_form.time_to_slip(controller, kp, ki, plant, rules.usable_slip, duration)
        sooner = leaves < ends
        ends = np.where(sooner, leaves, ends)
        kinds = np.where(sooner, RELEASED, kinds)
    return ends, kinds


#: A PI run that never stops is continued in closed form once the pads' contact force
#: has settled on the actuator's: after about this many of the loop's fast time
#: constants ``1 / |s_fast|`` (measured on the paper grid) (-).
CONTINUED_AFTER = 9.0  # (-)


def decaying_end(kp, ki, plant: Plant) -> np.ndarray:
    """When the loop's decaying end (:mod:`slipmj.gripper.loop`) ends a PI run that never
    stops, s, ``(n,)`` (inf where the loop is not over-damped: it stops instead), from the
    1-D sliding loop ``x(t) = x* + c_s e^(s_s t) + c_f e^(s_f t)`` from ``x = 0`` at ``v0``
    (``x* = drive / (mu K_I)``): the end-check interval's slip is ``alpha q^j + beta r^j``
    (``q, r = e^(s Delta)``). It ends once the modes' rest is under ``DECAY_TAIL x*``,
    where the fast mode is still large enough to be fitted (:mod:`slipmj.core.slide_tail`)
    or has left the ratios; in between, once it has. The actuator's top is not modelled
    (a saturated start shifts the end a little)."""
    kp, ki = np.broadcast_arrays(np.asarray(kp, float), np.asarray(ki, float))
    s_fast, s_slow, disc = sliding_pi.pi_modes(kp, ki, plant.mass, plant.mu)
    ends = np.full(kp.shape, math.inf)
    ok = (disc > 0) & (ki > 0) & (s_slow < 0)
    if not ok.any():
        return ends
    s_f, s_s, k_i = s_fast[ok], s_slow[ok], ki[ok]
    x_star = (plant.mass * plant.gravity + plant.disturbance) / (plant.mu * k_i)
    c_s = (plant.v0 + s_f * x_star) / (s_s - s_f)
    c_f = -x_star - c_s
    step = END_CHECK_DT
    q, r = np.exp(s_s * step), np.exp(s_f * step)
    alpha, beta = c_s * (q - 1.0), c_f * (r - 1.0)  # the increments alpha q^j + beta r^j, m
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        # the rest |alpha| q^(j+1) / (1 - q) under DECAY_TAIL x*
        j_tail = np.log(DECAY_TAIL * x_star * (1.0 - q) / (np.abs(alpha) * q)) / np.log(q)
        # and the fast mode's under it too (near critical damping they nearly cancel)
        j_fast = np.log(DECAY_TAIL * x_star * (1.0 - r) / (np.abs(beta) * r)) / np.log(r)
        j_tail = np.fmax(np.nan_to_num(j_tail, nan=0.0), np.nan_to_num(j_fast, nan=0.0))
        j_tail = np.ceil(np.maximum(j_tail, DECAY_INTERVALS))
        # there: is the fast mode seen (the two-mode fit), or gone from the ratios?
        d = [alpha * q ** (j_tail + k) + beta * r ** (j_tail + k) for k in range(3)]
        seen = np.abs(d[1] ** 2 - d[0] * d[2]) > slide_tail.SECOND_MODE_SEEN * d[1] ** 2
        # the fast mode's spread of the ratios: (beta / alpha) (r / q)^j |r - q| (1 - r / q)
        first = np.abs(beta / alpha) * np.abs(r - q) * (1.0 - r / q)
        j_one = np.log(slide_tail.RATIO_TOL * (1.0 - q) / first) / np.log(r / q)
        j_one = np.nan_to_num(j_one, nan=0.0) + DECAY_INTERVALS
    j = np.where(seen, j_tail, np.maximum(j_tail, j_one))
    ends[ok] = np.where(np.isfinite(j), np.ceil(j) * step, math.inf)
    return ends


@dataclass(frozen=True)
class StepCost:
    """The cost model of the module doc: ``batch_step`` (a) and ``sim_step`` (b), s;
    ``measured``: from a calibration on this machine (False: the shipped defaults)."""

    batch_step: float
    sim_step: float
    measured: bool = False

    def batch_seconds(self, steps: int, sim_steps: int) -> float:
        """One batch stepped ``steps`` times, for ``sim_steps`` simulation-steps in all."""
        return self.batch_step * steps + self.sim_step * sim_steps


#: Without a calibration: about the bar scene's costs on the project's 2-core machine,
#: idle (the ladder's L0, 64 simulations a batch: 0.7 ms per batch step); low for the
#: free-box rungs (3-4 times the bar per step). Used only for work too small for a
#: calibration to matter (slipmj.simulation.CALIBRATE_ABOVE).
DEFAULT_COST = StepCost(batch_step=6e-4, sim_step=4e-6)
#: Steps timed per batch size in a calibration (at least; whole end-check intervals, after
#: a warm-up of one).
CALIBRATION_STEPS = 40
#: Timings of each batch size; the quickest is kept: on a shared machine a short timing
#: is often cut into by other work, and the quickest is the one least cut into (-).
CALIBRATION_REPEATS = 5
#: Batch sizes of a calibration (two sizes separate ``a`` from ``b``).
CALIBRATION_SIZES = (4, 32)
#: Calibrations of this process: (model digest, settings, step, threads) -> StepCost.
_MEASURED: dict = {}


def step_cost(settings, nthread: int) -> StepCost:
    """``a`` and ``b`` of the closed loop on ``settings``' model (its own step), measured
    now: PI over the paper's gain range, the nominal plant, sliding, no early end; each
    size timed :data:`CALIBRATION_REPEATS` times and the quickest kept. Cached per model
    content, settings and threads."""
    from slipmj.gripper import model as mm
    from slipmj.gripper import scene as sc

    key = (sc.resolve(settings.scene).digest(), settings, nthread)
    if key in _MEASURED:
        return _MEASURED[key]
    loaded = mm.load(settings=settings)
    loaded.model.opt.gravity[:] = Plant().gravity * loaded.index.direction
    times = []
    for n in CALIBRATION_SIZES:
        times.append(min(_time_steps(loaded, n, nthread) for _ in range(CALIBRATION_REPEATS)))
    (n1, n2), (t1, t2) = CALIBRATION_SIZES, times
    b = max(0.0, (t2 - t1) / (n2 - n1))
    a = max(0.0, t1 - b * n1)
    cost = StepCost(batch_step=a, sim_step=b, measured=True)
    _MEASURED[key] = cost
    return cost


def _time_steps(loaded, n: int, nthread: int) -> float:
    """Wall seconds per batch step of the closed loop over ``n`` simulations."""
    from slipmj.gripper.loop import ClosedLoop
    from slipmj.gripper.plant_arrays import PlantArrays
    from slipmj.gripper.stepping import BatchStepper

    # one simulation more, ended after the warm-up: a run steps only its live ones once
    # its first have ended (most of its steps), which costs what stepping all does not
    # (measured: less on the bar, more on a free object)
    kp = np.linspace(10.0, 100.0, n + 1)
    ki = np.linspace(10.0, 500.0, n + 1)[::-1]
    params = PlantArrays.of(Plant(), n + 1)
    model, settings = loaded.model, loaded.settings
    backend = BatchStepper(model, loaded.index, params, n + 1, nthread)
    dt = float(model.opt.timestep)
    # the loop as a run has it, end checks on (none ends this soon after the start): the
    # warm-up holds one check, whose first call pays one-off costs, and the timed steps
    # whole check intervals, so that the checks count as often as in a run
    every = max(1, int(round(END_CHECK_DT / dt)))
    warm = every
    timed = every * max(1, math.ceil(CALIBRATION_STEPS / every))
    loop = ClosedLoop(backend, PIController(kp, ki), params, (warm + timed) * dt, dt, False,
                      settings=settings)  # fmt: skip
    for _ in range(warm):
        loop.advance()
    loop.end_now(np.arange(n + 1) == n)
    t0 = time.perf_counter()
    steps = 0
    while loop.advance():
        steps += 1
    return (time.perf_counter() - t0) / max(1, steps)


def run_seconds(
    ends: np.ndarray,
    timestep: float,
    cost: StepCost,
    sub_batch: int,
    late: tuple[float, StepCost] | None = None,
):
    """(seconds, batch steps, simulation-steps) of stepping simulations that end at
    ``ends`` (s, ``(n,)``) at ``timestep``, in sub-batches of ``sub_batch`` grouped by
    their ends (as :func:`slipmj.gripper.simulate.simulate_variants` groups them): each
    sub-batch is stepped until its latest run ends. ``late``: ``(t, cost)``, the steps
    after ``t`` s cost ``cost`` (:meth:`slipmj.gripper.end_probe.Probe.late_cost`)."""
    steps = np.maximum(1, np.ceil(np.asarray(ends, float) / timestep - 1e-9)).astype(np.int64)
    steps = np.sort(steps, kind="stable")
    split = int(steps.max()) if late is None else int(round(late[0] / timestep))
    after = cost if late is None else late[1]
    seconds, batch_steps, sim_steps = 0.0, 0, 0
    for i in range(0, steps.size, sub_batch):
        part = steps[i : i + sub_batch]
        longest, total = int(part.max()), int(part.sum())
        early = np.minimum(part, split)
        first, first_total = int(early.max()), int(early.sum())
        seconds += cost.batch_seconds(first, first_total)
        seconds += after.batch_seconds(longest - first, total - first_total)
        batch_steps += longest
        sim_steps += total
    return seconds, batch_steps, sim_steps


def full_length_seconds(n: int, steps: int, cost: StepCost, sub_batch: int) -> float:
    """Seconds of ``n`` simulations all stepped ``steps`` times (an upper bound)."""
    batches = math.ceil(n / sub_batch) if n else 0
    return cost.batch_seconds(batches * steps, n * steps)
