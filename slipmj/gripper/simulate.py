"""Closed-loop PI / MPI slip control on the MuJoCo gripper, many gain pairs at once.

:func:`simulate` runs one simulation per gain pair in ``mujoco.batch`` (threads across
simulations); :func:`simulate_variants` gives each simulation its own plant;
:func:`simulate_single` runs one gain pair on one ``MjData`` and gives the same numbers
bit for bit. All three drive :class:`slipmj.gripper.loop.ClosedLoop` (its module doc
says what happens in a step and at the start of the grasp).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence

import mujoco
import numpy as np

from slipmj.core.controllers import ControllerKind
from slipmj.core.plant import NOMINAL_DURATION, Plant
from slipmj.core.results import RunResult
from slipmj.errors import InputError
from slipmj.gripper import model as mm
from slipmj.gripper.loop import SUB_BATCH, ClosedLoop
from slipmj.gripper.plant_arrays import PlantArrays
from slipmj.gripper.stepping import BatchStepper, SingleStepper, default_nthread


def _prepare(kp, ki, plants, timestep, duration):
    kp = np.atleast_1d(np.asarray(kp, dtype=float))
    ki = np.atleast_1d(np.asarray(ki, dtype=float))
    kp, ki = (np.array(g) for g in np.broadcast_arrays(kp, ki))
    if kp.ndim != 1:
        raise InputError(f"gains: expected scalars or 1-D arrays, got shape {kp.shape}")
    if not (duration > 0 and math.isfinite(duration)):
        raise InputError(f"duration: expected a number > 0 s, got {duration!r}")
    params = PlantArrays.of(plants, kp.shape[0])
    model = mm.load_model(timestep=timestep)
    if round(duration / model.opt.timestep) < 1:  # zero steps would report the start as a result
        raise InputError(f"duration: expected at least one MuJoCo timestep "
                         f"({model.opt.timestep:g} s), got {duration!r} s")
    model.opt.gravity[:] = (0.0, 0.0, -params.gravity)
    return kp, ki, params, model


def simulate_variants(
    kind: ControllerKind | str,
    kp,
    ki,
    plants: Plant | Sequence[Plant],
    duration: float = NOMINAL_DURATION,
    *,
    record: bool = False,
    nthread: int | None = None,
    timestep: float | None = None,
    progress: Callable[[float], None] | None = None,
) -> RunResult:
    """Like :func:`simulate`, with a plant per simulation.

    Args:
      plants: one Plant for all, or ``n`` Plants (one per gain pair): mass, mu,
        mu_static, v0, tau and disturbance may differ; gravity, noise_psd, noise_dt and
        seed must be equal (InputError otherwise).
    """
    kp, ki, params, model = _prepare(kp, ki, plants, timestep, duration)
    nthread = default_nthread() if nthread is None else int(nthread)
    order = _by_expected_stop(kind, kp, ki, params, duration)
    parts = [order[i : i + SUB_BATCH] for i in range(0, order.size, SUB_BATCH)]
    results = []
    for j, idx in enumerate(parts):
        sub = _subset(params, idx)
        backend = BatchStepper(model, sub, idx.size, nthread)
        loop = ClosedLoop(backend, kind, kp[idx], ki[idx], sub, duration, model.opt.timestep, record)
        every = max(1, loop.nstep // 100)
        while loop.advance():
            if progress is not None and loop.k % every == 0:
                progress((j + loop.k / loop.nstep) / len(parts))
        results.append(loop.result(kind, "mujoco-batch", duration))
    result = _merge(results, np.concatenate(parts), duration)
    result.extras.update({k: getattr(params, k) for k in PlantArrays.PER_SIM})
    result.extras["nthread"] = nthread
    return result


def _by_expected_stop(kind, kp, ki, params: PlantArrays, duration) -> np.ndarray:
    """Simulation indices sorted by when the 1-D model expects them to stop.

    A batch ends once all its simulations have settled, so sub-batches of simulations
    that stop at similar times end early together; those that never stop (over-damped
    PI) share the full-length batches. The order changes no result, only the run time.
    The closed form (no lag, no noise) is only a guess here; if it does not apply the
    order stays as given.
    """
    n = kp.size
    same = all(np.all(getattr(params, k) == getattr(params, k)[0]) for k in PlantArrays.PER_SIM)
    if n <= SUB_BATCH or not same:
        return np.arange(n)
    from slipmj.onedim import closed_form

    plant = Plant(mass=params.mass[0], gravity=params.gravity, mu=params.mu[0],
                  mu_static=params.mu_static[0], v0=params.v0[0],
                  disturbance=params.disturbance[0])
    if not closed_form.applies(plant, ki):
        return np.arange(n)
    guess = closed_form.solve(kind, kp, ki, plant, duration).stop_time
    return np.argsort(np.nan_to_num(guess, nan=np.inf), kind="stable")


def _subset(params: PlantArrays, idx) -> PlantArrays:
    per_sim = {k: getattr(params, k)[idx] for k in PlantArrays.PER_SIM}
    return dataclasses.replace(params, **per_sim, lag_zero=params.lag_zero[idx])


def _merge(results: list[RunResult], order: np.ndarray, duration: float) -> RunResult:
    """One RunResult from sub-batch results whose rows are ``order`` of the original."""
    if len(results) == 1 and np.array_equal(order, np.arange(order.size)):
        return results[0]
    back = np.empty_like(order)
    back[order] = np.arange(order.size)

    def cat(arrays):
        return np.concatenate(arrays)[back]

    first = results[0]
    fields = {k: cat([getattr(r, k) for r in results])
              for k in ("kp", "ki", "mnf", "tsd", "stop_time", "finite_slip", "diverged")}
    extras = {k: cat([r.extras[k] for r in results])
              for k in first.extras if np.ndim(first.extras[k]) >= 1}
    extras["timestep"] = first.extras["timestep"]
    extras["simulated_until"] = max(r.extras["simulated_until"] for r in results)
    series = {}
    if first.t is not None:
        series = {"t": first.t, **{k: cat([getattr(r, k) for r in results])
                                   for k in ("velocity", "slip", "normal_force")}}
    return RunResult(controller=first.controller, method=first.method, duration=float(duration),
                     extras=extras, **fields, **series)


def simulate(
    kind: ControllerKind | str,
    kp,
    ki,
    plant: Plant = Plant(),
    duration: float = NOMINAL_DURATION,
    *,
    record: bool = False,
    nthread: int | None = None,
    timestep: float | None = None,
    progress: Callable[[float], None] | None = None,
) -> RunResult:
    """PI or MPI on the MuJoCo gripper, one simulation per gain pair, in one batch.

    Args:
      kind: "pi" or "mpi".
      kp, ki: gains, N s/m and N/m, scalars or ``(n,)``.
      plant: the plant (all simulations).
      duration: length of each run, s.
      record: also return t ``(nt,)`` and velocity, slip, normal_force ``(n, nt)``
        sampled every ~``RECORD_DT`` (and ``extras['contact_normal_force']``).
      nthread: batch threads; default min(2, CPUs).
      timestep: physics = control step, s; default that of scene.xml (1e-4 s).
      progress: called with the fraction done, about 100 times.

    Returns:
      A RunResult; ``mnf`` is the max of the applied actuator force (see the module doc),
      ``tsd`` the slip at the end, ``stop_time`` the start of the final stuck interval or
      NaN; extras: ``mnf_command``, ``mnf_contact``, ``dropped`` (all ``(n,)``).
    """
    return simulate_variants(kind, kp, ki, plant, duration, record=record, nthread=nthread,
                             timestep=timestep, progress=progress)


def simulate_single(
    kind: ControllerKind | str,
    kp: float,
    ki: float,
    plant: Plant = Plant(),
    duration: float = NOMINAL_DURATION,
    *,
    record: bool = False,
    timestep: float | None = None,
    callback: Callable[[mujoco.MjModel, mujoco.MjData], None] | None = None,
) -> RunResult:
    """One gain pair with a plain ``mj_step`` loop (same numbers as :func:`simulate`).

    Args:
      callback: called as ``callback(model, data)`` after every physics step, e.g. to
        sync a viewer (the settling steps before t = 0 included).

    With ``record=True``, ``extras['qpos']`` holds the joint positions ``(nt, nq)`` at
    the recorded times (what :mod:`slipmj.render` draws).
    """
    kp, ki, params, model = _prepare(kp, ki, plant, timestep, duration)
    if kp.shape[0] != 1:
        raise InputError(f"simulate_single runs one gain pair, got {kp.shape[0]}")
    backend = SingleStepper(model, params, callback)
    loop = ClosedLoop(backend, kind, kp, ki, params, duration, model.opt.timestep, record)
    while loop.advance():
        pass
    return loop.result(kind, "mujoco-single", duration)
