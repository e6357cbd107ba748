"""Closed-loop PI / MPI slip control on the MuJoCo gripper, many gain pairs at once.

:func:`simulate` runs one simulation per gain pair in ``mujoco.batch`` (threads across
simulations); :func:`simulate_variants` gives each simulation its own plant;
:func:`simulate_single` runs one gain pair on one ``MjData`` and gives the same numbers
bit for bit. All three drive :class:`slipmj.gripper.loop.ClosedLoop` (its module doc
says what happens in a step and at the start of the grasp) and take a
:class:`~slipmj.gripper.settings.GripperSettings` (finger mass, contact solver, time
step), applied when the model is built.

What the model cannot represent is said, never returned as a quiet number: a command
beyond the actuator's range is clamped (MNF is the applied force) with a warning; a
plant the solver cannot hold (a bar too light for its contacts, see
:mod:`slipmj.gripper.sanity`) is refused; durations shorter than one step are refused.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence

import mujoco
import numpy as np

from slipmj.core.controllers import Controller, gain_arrays
from slipmj.core.plant import NOMINAL_DURATION, Plant
from slipmj.core.results import RunResult
from slipmj.errors import InputError
from slipmj.gripper import model as mm
from slipmj.gripper import run_cost, sanity
from slipmj.gripper.loop import SUB_BATCH, ClosedLoop
from slipmj.gripper.plant_arrays import PlantArrays
from slipmj.gripper.settings import GripperSettings
from slipmj.gripper.stepping import BatchStepper, SingleStepper, default_nthread


def _prepare(kp, ki, plants, timestep, duration, settings):
    kp, ki = gain_arrays(kp, ki, check_values=False)  # the controller checks its values
    if not (duration > 0 and math.isfinite(duration)):
        raise InputError(f"duration: expected a number > 0 s, got {duration!r}")
    params = PlantArrays.of(plants, kp.shape[0])
    loaded = mm.load(settings=(settings or GripperSettings()).with_timestep(timestep))
    model, settings = loaded.model, loaded.settings
    if round(duration / model.opt.timestep) < 1:  # zero steps would report the start as a result
        raise InputError(
            f"duration: expected at least one MuJoCo timestep "
            f"({model.opt.timestep:g} s), got {duration!r} s"
        )
    index = loaded.index
    sanity.check_plants(params, settings, mm.finger_mass(model, settings, index.scene))
    # refuses a control period off the step grid; the loop's speed limit is its own step
    steps = settings.control_steps(model.opt.timestep)
    sanity.check_loop(kp, ki, params, steps * model.opt.timestep)
    # the load that slips the object: gravity along the scene's slip direction
    model.opt.gravity[:] = params.gravity * index.direction
    return kp, ki, params, loaded


def _finish(result: RunResult, params: PlantArrays, settings: GripperSettings, index) -> RunResult:
    """Adds the settings to the extras; warns where a command saturated, a bar went up,
    the pads pressed otherwise than reported or a geom other than the pads touched the
    object."""
    # each finger's mass as run: the setting, or the model's own
    result.extras["finger_mass"] = float(np.mean(sorted(set(index.finger_masses))))
    result.extras["contact"] = settings.contact
    result.extras["scene"] = settings.scene
    result.extras["slip_sensor"] = settings.slip_sensor
    sanity.warn_saturation(result)
    sanity.flag_backwards(result, params)
    sanity.warn_pad_force(result, settings, params)
    sanity.warn_strays(result, [label for _, label in index.strays])
    return result


def simulate_variants(
    controller: Controller | str,
    kp,
    ki,
    plants: Plant | Sequence[Plant],
    duration: float = NOMINAL_DURATION,
    *,
    record: bool = False,
    nthread: int | None = None,
    timestep: float | None = None,
    progress: Callable[[float], None] | None = None,
    settings: GripperSettings | None = None,
    end_early: bool = True,
    stats: dict | None = None,
) -> RunResult:
    """Like :func:`simulate`, with a plant per simulation.

    Args:
      plants: one Plant for all, or ``n`` Plants (one per gain pair): mass, mu,
        mu_static, v0, tau and disturbance may differ; gravity, noise_psd, noise_dt and
        seed must be equal (InputError otherwise).
      stats: if given, a dict that gets the work done: ``batch_steps`` (calls of
        ``Batch.step``), ``sim_steps`` (simulation-steps, settling included),
        ``step_seconds`` (wall time inside MuJoCo's step, s), ``seconds`` (all of it).
    """
    t0 = time.perf_counter()
    controller = Controller.of(controller)
    kp, ki, params, loaded = _prepare(kp, ki, plants, timestep, duration, settings)
    model, settings = loaded.model, loaded.settings
    nthread = default_nthread() if nthread is None else int(nthread)
    rules = run_cost.EndRules.of(
        settings,
        float(model.opt.timestep),
        loaded.index.free,
        loaded.index.usable_slip,
        end_early=end_early,
        record=record,
    )
    order = _by_expected_end(controller, kp, ki, params, duration, rules)
    parts = [order[i : i + SUB_BATCH] for i in range(0, order.size, SUB_BATCH)]
    results = []
    for j, idx in enumerate(parts):
        sub = params.subset(idx)
        loop = closed_loop(
            loaded,
            controller,
            kp[idx],
            ki[idx],
            sub,
            duration,
            nthread,
            record=record,
            end_early=end_early,
        )
        backend = loop.be
        every = max(1, loop.nstep // 100)
        while loop.advance():
            if progress is not None and loop.k % every == 0:
                progress((j + loop.k / loop.nstep) / len(parts))
        results.append(loop.result(controller, "mujoco-batch", duration))
        if stats is not None:
            for key, value in backend.stats.items():
                stats[key] = stats.get(key, 0) + value
    result = _merge(results, np.concatenate(parts))
    result.extras.update({k: getattr(params, k) for k in PlantArrays.PER_SIM})
    result.extras["nthread"] = nthread
    if stats is not None:
        stats["seconds"] = stats.get("seconds", 0.0) + time.perf_counter() - t0
    return _finish(result, params, settings, loaded.index)


def closed_loop(
    loaded: mm.Loaded,
    controller: Controller,
    kp,
    ki,
    params: PlantArrays,
    duration: float,
    nthread: int,
    *,
    record: bool = False,
    end_early: bool = True,
) -> ClosedLoop:
    """The closed loop of one batch of a run on ``loaded`` (its gravity set by
    :func:`_prepare`): the gains ``kp``, ``ki`` and plants ``params`` over ``duration``
    s, stepped on ``nthread`` threads; what :func:`simulate_variants` steps, and what the
    estimate's probe of when runs end steps (:mod:`slipmj.gripper.end_probe`)."""
    model, settings = loaded.model, loaded.settings
    return ClosedLoop(
        BatchStepper(model, loaded.index, params, kp.size, nthread),
        controller.build(kp, ki),
        params,
        duration,
        model.opt.timestep,
        record,
        # the continued end is the Coulomb recurrence's: not for the regularised soft
        # pads (they creep; soft pads with Coulomb friction pass its test, and the test
        # decides per run); "settled" stays exact (nothing can change any more)
        end_early=end_early and settings.contact not in run_cost.CREEPING_CONTACTS,
        end_settled=end_early,
        settings=settings,
    )


def _by_expected_end(
    controller: Controller, kp, ki, params: PlantArrays, duration, rules: run_cost.EndRules
) -> np.ndarray:
    """Simulation indices sorted by when each is expected to end.

    Each simulation ends on its own (:mod:`slipmj.gripper.loop`), but a sub-batch is
    stepped until its last one has ended, and fewer live simulations keep MuJoCo's
    threads less busy for the same Python work per step: so simulations that end at
    similar times go together: the estimate's ends (:func:`slipmj.gripper.run_cost.
    expected_ends` under the run's ``rules``: the 1-D stop, the continued end, the
    release). The order
    changes no result, only the run time; where the closed form does not apply (lag,
    noise, plants that differ) the order stays as given.
    """
    n = kp.size
    same = all(np.all(getattr(params, k) == getattr(params, k)[0]) for k in PlantArrays.PER_SIM)
    if n <= SUB_BATCH or not same or not controller.builtin:
        return np.arange(n)
    plant = Plant(  # the lag-free, noise-free plant of the first: an order, not a result
        mass=params.mass[0],
        gravity=params.gravity,
        mu=params.mu[0],
        mu_static=params.mu_static[0],
        v0=params.v0[0],
        disturbance=params.disturbance[0],
    )
    expected = run_cost.expected_ends(controller, kp, ki, plant, duration, rules)
    return np.argsort(expected, kind="stable")


def _merge(results: list[RunResult], order: np.ndarray) -> RunResult:
    """One RunResult from sub-batch results whose rows are ``order`` of the original."""
    back = np.empty_like(order)
    back[order] = np.arange(order.size)
    merged = RunResult.concat(results)
    return merged if np.array_equal(back, np.arange(order.size)) else merged.take(back)


def simulate(
    controller: Controller | str,
    kp,
    ki,
    plant: Plant = Plant(),
    duration: float = NOMINAL_DURATION,
    *,
    record: bool = False,
    nthread: int | None = None,
    timestep: float | None = None,
    progress: Callable[[float], None] | None = None,
    settings: GripperSettings | None = None,
    end_early: bool = True,
) -> RunResult:
    """PI or MPI on the MuJoCo gripper, one simulation per gain pair, in one batch.

    Args:
      controller: PI, MPI (:mod:`slipmj.core.controllers`) or a user's
        :class:`~slipmj.core.controllers.Controller`, or its name.
      kp, ki: gains, N s/m and N/m, scalars or ``(n,)``.
      plant: the plant (all simulations).
      duration: length of each run, s.
      record: also return t ``(nt,)`` and velocity, slip, normal_force ``(n, nt)``
        sampled every ~``RECORD_DT`` (and ``extras['contact_normal_force']``).
      nthread: batch threads; default min(2, CPUs).
      timestep: physics = control step, s; default the settings' (else scene.xml's,
        1e-3 s).
      progress: called with the fraction done, about 100 times.
      settings: finger mass, contact solver, time step (default: the packaged model).
      end_early: let each simulation end once it is done (settled, or PI continued;
        False: every simulation is stepped to ``duration``).

    Returns:
      A RunResult; ``mnf`` is the max of the applied (clamped) actuator force, ``tsd``
      the slip at the end, ``stop_time`` the start of the final stuck interval or NaN;
      extras (:mod:`slipmj.gripper.loop`): ``tsd_euler``, ``mnf_command``,
      ``saturated``, ``mnf_contact``, ``contact_force_rms_dev``, ``dropped``,
      ``ended_at``, ``continued`` (all ``(n,)``), and ``finger_mass``, ``contact``,
      ``timestep``. Each simulation ends once it is done (settled, or a PI run that
      never stops continued in closed form: its MNF and TSD then those of the full run
      within 1e-6 relative, see the loop's doc).

    Warns:
      UserWarning: some command exceeded the actuator's range (it was clamped).
    """
    return simulate_variants(
        controller,
        kp,
        ki,
        plant,
        duration,
        record=record,
        nthread=nthread,
        timestep=timestep,
        progress=progress,
        settings=settings,
        end_early=end_early,
    )


def simulate_single(
    controller: Controller | str,
    kp: float,
    ki: float,
    plant: Plant = Plant(),
    duration: float = NOMINAL_DURATION,
    *,
    record: bool = False,
    timestep: float | None = None,
    callback: Callable[[mujoco.MjModel, mujoco.MjData], None] | None = None,
    settings: GripperSettings | None = None,
    end_early: bool = True,
) -> RunResult:
    """One gain pair with a plain ``mj_step`` loop (same numbers as :func:`simulate`).

    Args:
      callback: called as ``callback(model, data)`` after every physics step, e.g. to
        sync a viewer (the settling steps before t = 0 included).

    With ``record=True``, ``extras['qpos']`` holds the joint positions ``(nt, nq)`` at
    the recorded times (what :mod:`slipmj.render` draws).
    """
    # The gains as (1,) arrays (new names: the parameters are typed as the scalars they are).
    kps, kis, params, loaded = _prepare(kp, ki, plant, timestep, duration, settings)
    model, settings = loaded.model, loaded.settings
    if kps.shape[0] != 1:
        raise InputError(f"simulate_single runs one gain pair, got {kps.shape[0]}")
    backend = SingleStepper(model, loaded.index, params, callback)
    controller = Controller.of(controller)
    loop = ClosedLoop(
        backend,
        controller.build(kps, kis),
        params,
        duration,
        model.opt.timestep,
        record,
        end_early=end_early and settings.contact not in run_cost.CREEPING_CONTACTS,  # as above
        end_settled=end_early,
        settings=settings,
    )
    while loop.advance():
        pass
    return _finish(
        loop.result(controller, "mujoco-single", duration), params, settings, loaded.index
    )
