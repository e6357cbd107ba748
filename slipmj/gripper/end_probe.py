"""When a run's simulations end on the model itself: the estimate's probe.

The exact 1-D model says when each run stops, slides on or leaves the grasp
(:func:`slipmj.gripper.run_cost.predicted_ends`), and for a centred object it is the
plant (on the shipped rungs the sums of the runs' ends agree within 1-25 %). Where the
load's centre of mass lies off the line through the pads
(:attr:`~slipmj.gripper.run_cost.EndRules.turns`) it cannot know what the turning does:
an off-centre block turns and leaves the grasp sooner, or comes to rest later, or goes
on turning to the end and is stepped to it (docs/ladder.md). A run's time is set by when
its runs end (each batch is stepped until its latest one ends), so the estimate
measures it: the probe steps a few of a chunk's gains (at most :data:`PROBE_RUNS`) on
the run's own model, loop and end rules (:func:`slipmj.gripper.simulate.closed_loop`)
for a short horizon H (:data:`PROBE_HORIZON`, or the run's length if shorter; sooner
once every probed run has ended) and sets each probed run's measured end m beside its
1-D prediction p:

* ended within H: its scale is m / p;
* still going at H though predicted to end before H / 2: it is taken to run to the end
  (scale D / p, D the run's length): twice its predicted time has passed, and a held
  object that turns or creeps never settles;
* still going, predicted later: it lasts at least H (scale max(1, H / p)).

Every gain of the chunk then takes the scale of its nearest probed gain with the same
kind of predicted end (released, settled, continued, to the end; nearest in log K_P and
log K_I over the chunk's span; any kind where none is probed): its end is p times that
scale, at most D. The probed gains are, for each kind of predicted end present, the one
nearest that kind's centre, then those farthest from the gains already picked.

The runs still going at H are stepped on, and what their steps cost is timed over the
horizon's last :data:`LATE_SHARE` (:meth:`Probe.late_cost`): the estimate counts the
steps after H at that cost (a block that turns costs more per step than one that
slides: its noslip sweeps run to their cap).

The probe costs at most H of stepping for a few runs, once per model, controller, plant
and gains in a process; :attr:`Probe.seconds` is its wall time (the estimate reports
it; docs/measure_estimates.py prints it beside the run's).

Units: s, N s/m, N/m.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from slipmj.core.controllers import Controller
from slipmj.core.plant import Plant
from slipmj.gripper import run_cost
from slipmj.gripper import scene as sc

#: Gains a probe steps (at most; a chunk with fewer: all of them) (-).
PROBE_RUNS = 6
#: The probe's horizon (s): past the latest release and settling measured on the
#: ladder's rungs (0.46 s: the 15 mm off-centre block at K_P 55, K_I 500, which slides
#: and turns to 0.44 s where the 1-D model stops it at 0.12 s); a run predicted to end
#: by half of it and still going is taken to go on to the end.
PROBE_HORIZON = 0.6  # (s)
#: The share of the horizon at its end over which a step of the runs still going is
#: timed (-).
LATE_SHARE = 0.1  # (-)


@dataclass(frozen=True)
class Probe:
    """The probed gains ``kp``, ``ki`` (``(k,)``), their 1-D ``predicted`` ends and
    ``measured`` ones (``ended_at``; NaN where still stepped at the ``horizon``), s, for a
    run of ``duration`` s; ``seconds``: the probe's wall time, s."""

    kp: np.ndarray
    ki: np.ndarray
    predicted: np.ndarray
    measured: np.ndarray
    horizon: float
    duration: float
    seconds: float
    #: wall seconds of the median batch step over the last :data:`LATE_SHARE` of the
    #: horizon and the runs live then (their mean), where some were still stepped at the horizon:
    #: what a step of the runs that go on costs (a turning block's noslip sweeps cost
    #: more than a sliding one's); None where all had ended
    late_step: float | None = None
    late_live: float = 0.0

    def late_cost(self, cost: run_cost.StepCost) -> run_cost.StepCost:
        """``cost`` with the simulation-step cost the runs still going at the horizon
        were measured at (the batch step's own kept), at least ``cost``'s."""
        if self.late_step is None or self.late_live <= 0:
            return cost
        sim_step = (self.late_step - cost.batch_step) / self.late_live
        return run_cost.StepCost(cost.batch_step, max(cost.sim_step, sim_step), True)

    def scales(self) -> np.ndarray:
        """Each probed gain's measured end over its predicted one (module doc), ``(k,)``."""
        p = np.maximum(self.predicted, 1e-9)
        ended = np.isfinite(self.measured)
        to_the_end = ~ended & (self.predicted <= 0.5 * self.horizon)
        return np.where(
            ended,
            self.measured / p,
            np.where(to_the_end, self.duration / p, np.maximum(1.0, self.horizon / p)),
        )


def horizon(duration: float) -> float:
    """How long a probe steps its runs, s."""
    return min(float(duration), PROBE_HORIZON)


#: Probes of this process: (model digest, settings, controller, plant, duration, end
#: rules, gains) -> Probe.
_PROBES: dict = {}


def probed_ends(
    controller: Controller,
    kp,
    ki,
    plant: Plant,
    duration: float,
    settings,
    rules: run_cost.EndRules,
    nthread: int,
    *,
    record: bool = False,
    end_early: bool = True,
) -> tuple[np.ndarray, Probe]:
    """When each of a chunk's runs ends (module doc), s, ``(n,)``, and the probe that
    measured it.

    Args:
      controller, kp, ki, plant, duration: the chunk's (gains ``(n,)``, N s/m and N/m).
      settings: the run's GripperSettings at its timestep; rules: its end rules
        (:func:`slipmj.gripper.run_cost.end_rules`); nthread: threads to step on.
      record, end_early: as the run's.
    """
    kp, ki = (np.asarray(g, float).ravel() for g in (kp, ki))
    predicted, kinds = run_cost.predicted_ends(controller, kp, ki, plant, duration, rules)
    points = _log_gains(kp, ki)
    picked = pick(points, kinds, PROBE_RUNS)
    key = (
        sc.resolve(settings.scene).digest(),
        settings,
        controller,
        plant,
        float(duration),
        rules,
        record,
        end_early,
        tuple(kp[picked]),
        tuple(ki[picked]),
    )
    probe = _PROBES.get(key)
    if probe is None:
        probe = _measure(controller, kp[picked], ki[picked], plant, duration, settings, nthread,
                         predicted[picked], record=record, end_early=end_early)  # fmt: skip
        _PROBES[key] = probe
    scale = probe.scales()[nearest(points, kinds, picked)]
    return np.minimum(float(duration), predicted * scale), probe


def _log_gains(kp, ki) -> np.ndarray:
    """The gains as points in log K_P, log K_I, each scaled to the chunk's span, ``(n, 2)``
    (a gain of 0 counts as the chunk's least positive one)."""
    cols = []
    for g in (kp, ki):
        positive = g[g > 0]
        floor = positive.min() if positive.size else 1.0
        x = np.log(np.maximum(g, floor))
        span = x.max() - x.min()
        cols.append((x - x.min()) / span if span > 0 else np.zeros_like(x))
    return np.column_stack(cols)


def pick(points: np.ndarray, kinds: np.ndarray, most: int) -> np.ndarray:
    """Indices of the gains to probe, sorted (module doc): per kind of predicted end, the
    one nearest the kind's centre; then the farthest from those picked, up to ``most``."""
    n = points.shape[0]
    chosen: list[int] = []
    for kind in np.unique(kinds):
        members = np.flatnonzero(kinds == kind)
        centre = points[members].mean(axis=0)
        chosen.append(int(members[np.argmin(np.linalg.norm(points[members] - centre, axis=1))]))
    chosen = chosen[:most]
    while len(chosen) < min(most, n):
        gap = np.min(np.linalg.norm(points[:, None, :] - points[chosen][None], axis=2), axis=1)
        gap[chosen] = -1.0
        chosen.append(int(np.argmax(gap)))
    return np.array(sorted(chosen), dtype=int)


def nearest(points: np.ndarray, kinds: np.ndarray, picked: np.ndarray) -> np.ndarray:
    """For each gain, the position in ``picked`` of its nearest probed gain with the same
    kind of predicted end (of any kind where none is probed), ``(n,)``."""
    dist = np.linalg.norm(points[:, None, :] - points[picked][None], axis=2)
    other = kinds[:, None] != kinds[picked][None]
    same_probed = ~other.all(axis=1)
    dist = np.where(other & same_probed[:, None], np.inf, dist)
    return np.argmin(dist, axis=1)


def _measure(
    controller, kp, ki, plant, duration, settings, nthread, predicted, *, record, end_early
) -> Probe:
    """Steps the probed gains on the run's loop up to the horizon; their ends."""
    from slipmj.gripper import simulate

    t0 = time.perf_counter()
    h = horizon(duration)
    kp, ki, params, loaded = simulate._prepare(kp, ki, plant, None, duration, settings)
    loop = simulate.closed_loop(loaded, controller, kp, ki, params, duration, nthread,
                                record=record, end_early=end_early)  # fmt: skip
    last = int(round(h / float(loaded.model.opt.timestep)))
    late_from = last - max(1, int(LATE_SHARE * last))
    steps, live_sum = [], 0
    while loop.k < last:  # (it stops by itself once all have ended)
        t = time.perf_counter()
        if not loop.advance():
            break
        if loop.k > late_from:
            steps.append(time.perf_counter() - t)
            live_sum += int(loop.live.sum())
    late_step, late_live = None, 0.0
    if loop.k == last and loop.live.any() and steps:
        # the median step: a step that other work cut into on a shared machine takes
        # many times its own time, and those are few
        late_step = float(np.median(steps))
        late_live = live_sum / len(steps)
    measured = np.where(loop.live, np.nan, loop.ended_at)
    seconds = time.perf_counter() - t0
    return Probe(kp, ki, predicted, measured, h, float(duration), seconds, late_step, late_live)
