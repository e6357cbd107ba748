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

* :func:`expected_ends`: when each simulation ends, from the exact 1-D model (the loop's
  early ends are the physics' own: a run ends once it is stuck and at rest, after its
  1-D stop time plus the loop's hold, or, for PI runs that never stop, continued once
  the pads have settled, after about ``CONTINUED_AFTER`` fast time constants). Where the
  early ends do not apply (a user's controller, noise, soft pads that creep, recorded
  series) or the closed form does not (lag, a friction law, plants that differ), every
  simulation is taken to run to the end: an upper bound. Of the runs that stop, the
  share whose object then comes to rest on the model is measured (:func:`step_cost`'s
  probe; a load that turns keeps the others going to the end).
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

from slipmj.core import sliding_pi
from slipmj.core.controllers import Controller, PIController
from slipmj.core.plant import Plant
from slipmj.gripper.loop import END_CHECK_DT, SETTLED_HOLD

#: Contact settings whose held object creeps, so that it never comes to rest and its run
#: is stepped to the end (docs/ladder.md: the regularised soft pads, 34.7 mm/s).
CREEPING_CONTACTS = ("soft-regularised",)


def early_ends(settings, timestep: float, end_early: bool = True) -> tuple[bool, bool]:
    """Which of the loop's early ends apply to a run on ``settings`` at ``timestep``:
    ``(settled, tail)`` (:mod:`slipmj.gripper.loop`: the continued end, ``tail``, is
    the per-step PI on the state; pads that creep never settle)."""
    if not end_early or settings.contact in CREEPING_CONTACTS:
        return False, False
    per_step = settings.control_steps(timestep) == 1 and settings.slip_sensor == "state"
    return True, per_step


def expected_ends(
    controller: Controller,
    kp,
    ki,
    plant: Plant,
    duration: float,
    *,
    settled: bool = True,
    tail: bool = True,
) -> np.ndarray:
    """When each simulation is expected to end, s, ``(n,)`` (module doc).

    Args:
      controller: the run's controller; kp, ki: its gains, ``(n,)`` each.
      plant: the plant of every simulation.
      duration: the run's length, s.
      settled, tail: which early ends apply (:func:`early_ends`).
    """
    kp, ki = np.broadcast_arrays(np.atleast_1d(np.asarray(kp, float)), np.atleast_1d(ki))
    full = np.full(kp.shape, float(duration))
    if not settled or not controller.builtin or plant.noise_psd > 0:
        return full
    from slipmj.onedim import closed_form

    if not closed_form.applies(plant, ki):
        return full
    stop = np.asarray(closed_form.solve(controller, kp, ki, plant, duration).stop_time, float)
    # stuck at its stop, then held SETTLED_HOLD, seen at the next end check
    ends = np.where(np.isfinite(stop), stop + SETTLED_HOLD + END_CHECK_DT, np.inf)
    if tail and controller.name == "pi":
        s_fast, _, _ = sliding_pi.pi_modes(kp, ki, plant.mass, plant.mu)
        with np.errstate(divide="ignore", invalid="ignore"):
            tail = CONTINUED_AFTER / np.abs(s_fast)
        ends = np.where(np.isfinite(ends), ends, tail)
    return np.minimum(np.nan_to_num(ends, nan=duration, posinf=duration), duration)


#: A PI run that never stops is continued in closed form once the pads' contact force
#: has settled on the actuator's: after about this many of the loop's fast time
#: constants ``1 / |s_fast|`` (measured on the paper grid) (-).
CONTINUED_AFTER = 9.0  # (-)


@dataclass(frozen=True)
class StepCost:
    """The cost model of the module doc: ``batch_step`` (a) and ``sim_step`` (b), s;
    ``measured``: from a calibration on this machine (False: the shipped defaults)."""

    batch_step: float
    sim_step: float
    measured: bool = False
    #: the share of runs that stop and then end settled (measured; 1: every one does,
    #: as the loop's rule says; a held object that goes on turning or creeping does not)
    settled_share: float = 1.0

    def batch_seconds(self, steps: int, sim_steps: int) -> float:
        """One batch stepped ``steps`` times, for ``sim_steps`` simulation-steps in all."""
        return self.batch_step * steps + self.sim_step * sim_steps


#: Without a calibration: about the bar scene's costs on the project's 2-core machine,
#: idle (the ladder's L0, 64 simulations a batch: 0.7 ms per batch step); low for the
#: free-box rungs (3-4 times the bar per step). Used only for work too small for a
#: calibration to matter (slipmj.simulation.CALIBRATE_ABOVE).
DEFAULT_COST = StepCost(batch_step=6e-4, sim_step=4e-6)
#: Steps timed per batch size in a calibration (after a warm-up of a few steps).
CALIBRATION_STEPS = 40
#: Batch sizes of a calibration (two sizes separate ``a`` from ``b``).
CALIBRATION_SIZES = (4, 32)
#: Calibrations of this process: (model digest, settings, step, threads) -> StepCost.
_MEASURED: dict = {}


def step_cost(settings, nthread: int) -> StepCost:
    """``a`` and ``b`` of the closed loop on ``settings``' model (its own step), measured
    now: PI over the paper's gain range, the nominal plant, sliding, no early end; each
    size timed twice and the quicker kept. Cached per model content, settings and
    threads."""
    from slipmj.gripper import model as mm
    from slipmj.gripper import scene as sc

    key = (sc.resolve(settings.scene).digest(), settings, nthread)
    if key in _MEASURED:
        return _MEASURED[key]
    loaded = mm.load(settings=settings)
    loaded.model.opt.gravity[:] = Plant().gravity * loaded.index.direction
    times = []
    for n in CALIBRATION_SIZES:
        times.append(min(_time_steps(loaded, n, nthread) for _ in range(2)))
    (n1, n2), (t1, t2) = CALIBRATION_SIZES, times
    b = max(0.0, (t2 - t1) / (n2 - n1))
    a = max(0.0, t1 - b * n1)
    share = _settled_share(loaded, nthread)
    cost = StepCost(batch_step=a, sim_step=b, measured=True, settled_share=share)
    _MEASURED[key] = cost
    return cost


#: Gain pairs whose MPI runs stop within 0.06 s on the nominal plant (N s/m, N/m): the
#: probe of whether stopped runs end settled on a model.
_PROBE_KP = (40.0, 55.0, 55.0, 70.0, 85.0, 100.0, 100.0, 100.0)
_PROBE_KI = (500.0, 80.0, 500.0, 250.0, 140.0, 10.0, 80.0, 500.0)


def _settled_share(loaded, nthread: int) -> float:
    """The share of the probe's MPI runs that end settled soon after their 1-D stop: 1
    where a stopped object comes to rest (the bar, a centred free box), less where a
    held object goes on turning or creeping (an off-centre load) and so is stepped to the
    end. Runs for the probe's latest stop + the hold + a few end checks."""
    from slipmj.core.controllers import MPI
    from slipmj.gripper.loop import ClosedLoop
    from slipmj.gripper.plant_arrays import PlantArrays
    from slipmj.gripper.stepping import BatchStepper

    model, settings = loaded.model, loaded.settings
    dt = float(model.opt.timestep)
    settled, _ = early_ends(settings, dt)
    if not settled:
        return 0.0
    kp, ki = np.array(_PROBE_KP), np.array(_PROBE_KI)
    stops = expected_ends(MPI, kp, ki, Plant(), 10.0, tail=False)
    duration = float(stops.max()) + 4 * END_CHECK_DT
    n = kp.size
    params = PlantArrays.of(Plant(), n)
    loop = ClosedLoop(
        BatchStepper(model, loaded.index, params, n, nthread),
        MPI.build(kp, ki),
        params,
        duration,
        dt,
        False,
        settings=settings,
    )
    while loop.advance():
        pass
    return float(np.mean(~loop.live))


def _time_steps(loaded, n: int, nthread: int) -> float:
    """Wall seconds per batch step of the closed loop over ``n`` simulations."""
    from slipmj.gripper.loop import ClosedLoop
    from slipmj.gripper.plant_arrays import PlantArrays
    from slipmj.gripper.stepping import BatchStepper

    kp = np.linspace(10.0, 100.0, n)
    ki = np.linspace(10.0, 500.0, n)[::-1]
    params = PlantArrays.of(Plant(), n)
    model, settings = loaded.model, loaded.settings
    backend = BatchStepper(model, loaded.index, params, n, nthread)
    dt = float(model.opt.timestep)
    warm = 5
    duration = (warm + CALIBRATION_STEPS) * dt
    loop = ClosedLoop(
        backend,
        PIController(kp, ki),
        params,
        duration,
        dt,
        False,
        end_early=False,
        end_settled=False,
        settings=settings,
    )
    for _ in range(warm):
        loop.advance()
    t0 = time.perf_counter()
    steps = 0
    while loop.advance():
        steps += 1
    return (time.perf_counter() - t0) / max(1, steps)


def run_seconds(
    ends: np.ndarray, timestep: float, cost: StepCost, sub_batch: int, duration: float
) -> tuple[float, int, int]:
    """(seconds, batch steps, simulation-steps) of stepping simulations predicted to end
    at ``ends`` (s, ``(n,)``) at ``timestep``, in sub-batches of ``sub_batch`` grouped by
    their ends (as :func:`slipmj.gripper.simulate.simulate_variants` groups them). Of the
    runs that stop before ``duration``, the share ``1 - cost.settled_share`` is stepped to the
    end: each such run counts its expected steps, and a batch holding ``k`` stopped runs
    lasts the whole run unless all ``k`` settle (probability ``settled_share ** k``)."""
    ends = np.asarray(ends, float)
    stopped = ends < duration
    expected = np.where(
        stopped, cost.settled_share * ends + (1.0 - cost.settled_share) * duration, ends
    )
    steps = np.maximum(1, np.ceil(expected / timestep - 1e-9)).astype(np.int64)
    settled = np.maximum(1, np.ceil(ends / timestep - 1e-9)).astype(np.int64)
    order = np.argsort(ends, kind="stable")
    steps, stopped, settled = steps[order], stopped[order], settled[order]
    full = max(1, int(np.ceil(duration / timestep - 1e-9)))
    seconds, batch_steps, sim_steps = 0.0, 0, 0
    for i in range(0, steps.size, sub_batch):
        part = steps[i : i + sub_batch]
        longest, total = int(part.max()), int(part.sum())
        if cost.settled_share < 1.0:
            all_settle = cost.settled_share ** int(stopped[i : i + sub_batch].sum())
            longest = int(
                round(all_settle * settled[i : i + sub_batch].max() + (1 - all_settle) * full)
            )
        seconds += cost.batch_seconds(longest, total)
        batch_steps += longest
        sim_steps += total
    return seconds, batch_steps, sim_steps


def full_length_seconds(n: int, steps: int, cost: StepCost, sub_batch: int) -> float:
    """Seconds of ``n`` simulations all stepped ``steps`` times (an upper bound)."""
    batches = math.ceil(n / sub_batch) if n else 0
    return cost.batch_seconds(batches * steps, n * steps)
