"""One entry point for both models: the exact 1-D Coulomb model and the MuJoCo gripper.

"Backend" in slipmj means only this choice of model: ``"1d"`` or ``"mujoco"``. How the
1-D model is solved is its :class:`~slipmj.core.choices.Method`; how MuJoCo is stepped is
the gripper's business (:mod:`slipmj.gripper.stepping`).

Every way to simulate is one :class:`Solver` of the table :data:`SOLVERS` (as
``scipy.integrate.solve_ivp`` keeps its ``METHODS``): where it applies, what a call
costs, and how it runs. :func:`simulate` and :func:`estimate` both pick the solver with
:func:`choose_solver`, so what is estimated is what runs; :func:`simulate` refuses work
past the limits of :mod:`slipmj.core.budget` before it starts.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from slipmj.core import budget
from slipmj.core.budget import FLOAT, Estimate
from slipmj.core.choices import Backend, Method
from slipmj.core.controllers import PI, Controller
from slipmj.core.noise import sample_count
from slipmj.core.plant import NOMINAL_DURATION, Plant
from slipmj.core.results import RECORD_DT, RunResult
from slipmj.errors import InputError, NotApplicableError, UnavailableError
from slipmj.onedim import closed_form, integrator, piecewise_exact


@dataclass(frozen=True)
class Options:
    """How a solver runs, beyond the gains and plants (see :func:`simulate`'s arguments)."""

    record: bool = False
    dt: float | None = None
    progress: Callable[[float], None] | None = None
    nthread: int | None = None
    gripper: Any = None  # a GripperSettings (MuJoCo only)
    end_early: bool = True
    #: (kp, ki), ``(n,)`` each, for an estimate: MuJoCo's then knows when runs end
    gains: Any = None
    #: MuJoCo's estimate measures the step's cost here (True), uses the shipped figures
    #: (False), or measures only work that the shipped figures put past
    #: ``CALIBRATE_ABOVE`` (None)
    calibrate: bool | None = None


@dataclass(frozen=True)
class Solver:
    """One way to simulate, as :data:`SOLVERS` lists them.

    Attributes:
      name: the :class:`~slipmj.core.choices.Method` value of a 1-D solver, or "mujoco".
      backend: the model it simulates.
      why_not: ``why_not(plant, controller, ki)``: None where the solver applies (exactly,
        for the exact ones), else the reason in words.
      estimate: ``estimate(n, plant, duration, controller, options)`` -> Estimate of a
        call on ``n`` gain pairs, without simulating.
      run: ``run(controller, kp, ki, plants, duration, options)`` -> RunResult;
        ``plants`` is one Plant, or (MuJoCo) one per simulation.
    """

    name: str
    backend: Backend
    why_not: Callable[[Plant, Controller, Any], str | None]
    estimate: Callable[[int, Plant, float, Controller, Options], Estimate]
    run: Callable[..., RunResult]

    def applies(self, plant: Plant, controller: Controller | str, ki=1.0) -> bool:
        return self.why_not(plant, Controller.of(controller), ki) is None


# -- the 1-D solvers ------------------------------------------------------------------


def _record_count(duration: float) -> int:
    """Samples of a recorded series over ``duration`` s (every RECORD_DT, both ends)."""
    return int(round(duration / RECORD_DT)) + 1


def _built_in_only(name: str, controller: Controller) -> str | None:
    if controller.builtin:
        return None
    return (
        f"the {name} solver covers only the built-in pi and mpi; a user's controller "
        "runs on the integrator"
    )


def _closed_form_why_not(plant: Plant, controller: Controller, ki) -> str | None:
    try:
        closed_form.check_applicable(plant, ki)
    except NotApplicableError as err:
        return _built_in_only("closed-form", controller) or str(err)
    return _built_in_only("closed-form", controller)


def _piecewise_why_not(plant: Plant, controller: Controller, ki) -> str | None:
    if not piecewise_exact.applies(plant, ki):
        return (
            _built_in_only("piecewise-exact", controller)
            or "the piecewise-exact solver "
            "needs Coulomb friction without a viscous term; use the integrator"
        )
    return _built_in_only("piecewise-exact", controller)


def _exact_run(module):
    def run(controller, kp, ki, plant, duration, options: Options) -> RunResult:
        t_eval = np.linspace(0.0, duration, _record_count(duration)) if options.record else None
        result = module.solve(controller, kp, ki, plant, duration, t_eval=t_eval)
        if options.progress is not None:
            options.progress(1.0)
        return result

    return run


def _integrator_dt(controller: Controller, options: Options) -> float:
    """The step: the caller's, else RK4's for the built-in laws and the control period of
    a user's (sampled) class."""
    return options.dt or (integrator.DEFAULT_DT if controller.builtin else integrator.SAMPLED_DT)


def _integrator_estimate(n, plant, duration, controller, options: Options) -> Estimate:
    return integrator.estimate(
        n,
        plant,
        duration,
        dt=_integrator_dt(controller, options),
        record=options.record,
        record_dt=RECORD_DT if options.record else None,
    )


def _integrator_run(controller, kp, ki, plant, duration, options: Options) -> RunResult:
    return integrator.simulate(
        controller,
        kp,
        ki,
        plant,
        duration,
        dt=_integrator_dt(controller, options),
        record=options.record,
        record_dt=RECORD_DT if options.record else None,
        progress=options.progress,
    )


# -- MuJoCo ---------------------------------------------------------------------------


def _gripper():
    """slipmj.gripper's loop, model and simulate modules, imported lazily: the 1-D model
    needs no MuJoCo."""
    try:
        from slipmj.gripper import loop, model, simulate
    except ImportError as err:
        if err.name != "mujoco":
            raise
        raise UnavailableError(
            "the mujoco backend needs the mujoco package (pip install 'mujoco>=4.1')"
        ) from None
    return loop, model, simulate


#: Memory of one simulation's MjData (resident; most of its arena is never touched).
MJ_BYTES_PER_SIMULATION = 64 * 2**10
#: A MuJoCo estimate past this many seconds with the shipped step costs is made again
#: with the costs measured on this machine (slipmj.gripper.run_cost.step_cost, about a
#: second per model and settings): short work is not worth measuring.
CALIBRATE_ABOVE = 20.0  # (s)


def mujoco_timestep(dt: float | None = None, gripper=None) -> float:
    """The timestep a MuJoCo run steps at, s: ``dt`` (the call's or the experiment's),
    else the gripper settings' own, else the scene's (its MJCF's ``option/timestep``,
    read without compiling the model). The one place this order is written.

    Raises:
      ModelError: the scene's own timestep is not a number > 0 (one line naming it).
    """
    if dt is not None:
        return float(dt)
    if gripper is not None and gripper.timestep is not None:
        return float(gripper.timestep)
    return _gripper()[1].scene_timestep(gripper.scene if gripper is not None else None)


def mujoco_model_digest(gripper=None) -> str:
    """SHA-256 of everything the MuJoCo model of ``gripper``'s scene (None: the default
    bar scene) is compiled from: its description and every MJCF and asset file, read now
    (:meth:`slipmj.gripper.scene.Scene.digest`), so a stored result is only reused for
    the model that made it."""
    from slipmj.gripper import scene as sc

    return sc.resolve(gripper.scene if gripper is not None else None).digest()


def _mujoco_step(options: Options) -> float:
    return mujoco_timestep(options.dt, options.gripper)


def _mujoco_estimate(n, plant, duration, controller, options: Options) -> Estimate:
    """Time and memory of ``n`` MuJoCo simulations (slipmj.gripper.run_cost): the step
    the run will take (:func:`mujoco_timestep`: a scene's own, however small, counts),
    when each simulation ends (from the exact 1-D model where ``options.gains`` are
    given, else at ``duration``), what a step costs on this machine (measured where the
    work is large, :data:`CALIBRATE_ABOVE`), plus the grasp's settling and the model's
    load check."""
    loop = _gripper()[0]
    from slipmj.gripper import run_cost
    from slipmj.gripper import scene as sc
    from slipmj.gripper.settings import GripperSettings
    from slipmj.gripper.stepping import default_nthread

    h = mujoco_timestep(options.dt, options.gripper)
    settings = (options.gripper or GripperSettings()).with_timestep(h)
    steps = max(1, int(round(duration / h)))  # Python ints: a tiny step cannot wrap
    settle = max(1, int(round(loop.SETTLE_TIME / h)))
    check = max(sc.CHECK_STEPS, int(round(sc.CHECK_TIME / h)))
    nthread = options.nthread or default_nthread()
    loadable = check <= sc.MAX_CHECK_STEPS  # a step the load check refuses: not loaded
    predicted = options.gains is not None and n <= MAX_PREDICTED
    ends, rules, probe = None, None, None
    if predicted:
        early, record = options.end_early, options.record
        # the object's release and free joint are read from the compiled model; where it
        # cannot be loaded here (the run will say why), no release and no continued end
        rules = (
            run_cost.end_rules(settings, end_early=early, record=record)
            if loadable
            else run_cost.EndRules.of(settings, h, True, math.inf, end_early=early, record=record)
        )
        kp, ki = options.gains
        ends = run_cost.expected_ends(controller, kp, ki, plant, duration, rules)

    def seconds(cost) -> float:
        batches = -(-n // loop.SUB_BATCH)  # each settles the grasp once, for all it holds
        fixed = cost.batch_seconds(settle * batches, settle * n)
        fixed += cost.batch_seconds(check, check)  # the load check: one simulation
        if ends is None:
            return fixed + run_cost.full_length_seconds(n, steps, cost, loop.SUB_BATCH)
        late = None if probe is None else (probe.horizon, probe.late_cost(cost))
        return fixed + run_cost.run_seconds(ends, h, cost, loop.SUB_BATCH, late)[0]

    cost = run_cost.DEFAULT_COST
    total = seconds(cost)
    wanted = options.calibrate or (options.calibrate is None and total > CALIBRATE_ABOVE)
    # far past the limit, measuring changes nothing; a step the load check refuses
    # cannot be measured (loading the model says why, in one line)
    if wanted and total <= 10 * budget.MAX_SECONDS and loadable:
        cost = run_cost.step_cost(settings, nthread)
        if rules is not None and rules.turns:  # and when a load that turns ends its runs
            from slipmj.gripper import end_probe

            ends, probe = end_probe.probed_ends(
                controller, kp, ki, plant, duration, settings, rules, nthread,
                record=options.record, end_early=options.end_early,
            )  # fmt: skip
        total = seconds(cost)
    # the noise value of every step (and its index arrays), each batch's MjData, series
    memory = 4 * FLOAT * (steps + 1) + MJ_BYTES_PER_SIMULATION * min(n, loop.SUB_BATCH)
    if plant.noise_psd > 0:
        memory += FLOAT * sample_count(plant.noise_dt, duration)
    if options.record:
        every = max(1, int(round(RECORD_DT / h)))
        memory += 4 * FLOAT * n * (steps // every + 1)
    noise = ""
    if plant.noise_psd > 0:
        noise = f", {sample_count(plant.noise_dt, duration):.3g} noise samples (noise_dt "
        noise += f"{plant.noise_dt:g} s)"
    measured = ", step cost measured" if cost.measured else ""
    if probe is not None:
        measured += (
            f", ends probed ({probe.kp.size} runs over {probe.horizon:g} s, {probe.seconds:.2g} s)"
        )
    what = (
        f"{n:,} simulation(s) x {steps:.3g} steps (MuJoCo, timestep {h:g} s over "
        f"{duration:g} s{noise}{measured})"
    )
    return Estimate(what, total, memory)


#: Most simulations whose ends an estimate predicts one by one (beyond: to the end).
MAX_PREDICTED = 4_000_000


def _mujoco_run(controller, kp, ki, plants, duration, options: Options) -> RunResult:
    return _gripper()[2].simulate_variants(
        controller,
        kp,
        ki,
        plants,
        duration,
        record=options.record,
        timestep=options.dt,
        progress=options.progress,
        nthread=options.nthread,
        settings=options.gripper,
        end_early=options.end_early,
    )


def _always(plant, controller, ki) -> None:
    return None


#: Every solver, by name; a backend's ``auto`` takes the first of :data:`AUTO_ORDER`
#: that applies.
SOLVERS: dict[str, Solver] = {
    s.name: s
    for s in (
        Solver(
            Method.CLOSED_FORM.value,
            Backend.ONE_D,
            _closed_form_why_not,
            lambda n, plant, duration, controller, o: closed_form.estimate(
                n, duration, _record_count(duration) if o.record else 0
            ),
            _exact_run(closed_form),
        ),
        Solver(
            Method.PIECEWISE_EXACT.value,
            Backend.ONE_D,
            _piecewise_why_not,
            lambda n, plant, duration, controller, o: piecewise_exact.estimate(
                n, plant, duration, _record_count(duration) if o.record else 0
            ),
            _exact_run(piecewise_exact),
        ),
        Solver(
            Method.INTEGRATOR.value, Backend.ONE_D, _always, _integrator_estimate, _integrator_run
        ),
        Solver("mujoco", Backend.MUJOCO, _always, _mujoco_estimate, _mujoco_run),
    )
}
AUTO_ORDER = {
    Backend.ONE_D: (
        Method.CLOSED_FORM.value,
        Method.PIECEWISE_EXACT.value,
        Method.INTEGRATOR.value,
    ),
    Backend.MUJOCO: ("mujoco",),
}


def choose_solver(
    backend: Backend | str,
    method: Method | str,
    plant: Plant,
    ki,
    controller: Controller | str = PI,
) -> Solver:
    """The solver that runs ``controller`` on ``plant`` (``ki``: the gains, or any value
    with their sign). ``auto``: the closed form where it applies, else the piecewise-exact
    solver (exact too, with lag, noise and disturbance), else the integrator (a user's
    controller, a Stribeck law, viscous friction); MuJoCo has one solver and ignores
    ``method``.

    Raises:
      NotApplicableError: the ``method`` asked for does not apply here (it says why).
    """
    backend, method, controller = Backend(backend), Method(method), Controller.of(controller)
    if backend is Backend.MUJOCO or method is Method.AUTO:
        for name in AUTO_ORDER[backend]:
            if SOLVERS[name].why_not(plant, controller, ki) is None:
                return SOLVERS[name]
        raise AssertionError("the last solver of AUTO_ORDER applies everywhere")
    solver = SOLVERS[method.value]
    why = solver.why_not(plant, controller, ki)
    if why is not None:
        raise NotApplicableError(why)
    return solver


def resolve_method(
    method: Method | str, plant: Plant, ki, controller: Controller | str = PI
) -> Method:
    """The 1-D :class:`Method` ``method`` means here (:func:`choose_solver`)."""
    return Method(choose_solver(Backend.ONE_D, method, plant, ki, controller).name)


# -- the front door -------------------------------------------------------------------


def _plant_groups(plants: Plant | Sequence[Plant], n: int) -> list[tuple[Plant, np.ndarray]]:
    """``(plant, indices)`` for each distinct plant of ``plants`` (one, or ``n``)."""
    if isinstance(plants, Plant):
        return [(plants, np.arange(n))]
    plants = list(plants)
    if len(plants) != n or not all(isinstance(p, Plant) for p in plants):
        raise InputError(
            f"plant: expected one Plant or {n} of them (one per simulation), "
            f"got {len(plants)} item(s)"
        )
    groups: dict[Plant, list[int]] = {}
    for i, p in enumerate(plants):
        groups.setdefault(p, []).append(i)
    return [(p, np.array(idx)) for p, idx in groups.items()]


def _rows(gains, idx: np.ndarray, n: int):
    """The gains of simulations ``idx``; a value that is not one per simulation (a sign,
    a grid axis) as it is."""
    gains = np.asarray(gains, dtype=float)
    return gains[idx] if gains.shape == (n,) else gains


def simulate(
    backend: Backend | str,
    controller: Controller | str,
    kp,
    ki,
    plant: Plant | Sequence[Plant] = Plant(),
    duration: float = NOMINAL_DURATION,
    *,
    record: bool = False,
    method: Method | str = Method.AUTO,
    dt: float | None = None,
    progress=None,
    force: bool = False,
    nthread: int | None = None,
    gripper=None,
    end_early: bool = True,
) -> RunResult:
    """Runs a controller for every gain pair ``(kp[i], ki[i])`` on one model.

    Args:
      backend: "1d" or "mujoco".
      controller: :data:`~slipmj.core.controllers.PI`, ``MPI`` or a user's
        :class:`~slipmj.core.controllers.Controller`, or its name ("pi", "mpi",
        ``path/to/file.py:ClassName``, ``package.module:ClassName``). In the 1-D model a
        user's controller runs on the integrator, stepped every ``dt`` (default
        :data:`~slipmj.onedim.integrator.SAMPLED_DT`).
      kp, ki: gains, N s/m and N/m, scalars or ``(n,)``.
      plant: the physical setup: one Plant, or ``n`` Plants (one per simulation; the 1-D
        model solves each distinct plant with its own solver, MuJoCo runs them in one
        batch, which needs the same gravity and noise settings).
      duration: run length, s.
      record: also return time series sampled every :data:`~slipmj.core.results.RECORD_DT`.
      method: for the 1-D model only, see :class:`~slipmj.core.choices.Method`.
      dt: integration step (1-D integrator) or MuJoCo timestep, s; None = default (the
        exact solvers take no step).
      progress: optional callable ``progress(fraction_done)``.
      force: skip the size and time limits (:mod:`slipmj.core.budget`).
      nthread: MuJoCo only: threads of its batch (None: the machine's cores, up to 2).
      gripper: MuJoCo only, a :class:`~slipmj.gripper.settings.GripperSettings` (finger
        mass, contact solver, timestep; ``dt`` wins over its timestep).
      end_early: MuJoCo only: each simulation ends once it is done (stuck and at rest,
        or a PI run that never stops continued in closed form,
        :mod:`slipmj.gripper.loop`); False steps all to ``duration``.

    Raises:
      LimitError: the run would not fit in memory or not finish in
        :data:`~slipmj.core.budget.MAX_SECONDS` (see :func:`estimate`), unless ``force``.
      NotApplicableError: ``method`` does not apply to this plant or controller.
    """
    backend, controller = Backend(backend), Controller.of(controller)
    if not (isinstance(duration, (int, float)) and math.isfinite(duration) and duration > 0):
        raise InputError(f"duration: expected a number > 0 s, got {duration!r}")
    if dt is not None and not (math.isfinite(dt) and dt > 0):
        raise InputError(f"dt: expected a number > 0 s, got {dt!r}")
    if gripper is not None and backend is not Backend.MUJOCO:
        raise InputError("gripper: the gripper's settings apply to the mujoco backend only")
    n = np.broadcast(np.atleast_1d(kp), np.atleast_1d(ki)).size
    options = Options(
        record=record,
        dt=dt,
        progress=progress,
        nthread=nthread,
        gripper=gripper,
        end_early=end_early,
    )
    groups = _plant_groups(plant, n)
    if not force:  # (an estimate may measure MuJoCo's step cost: not when forced)
        gains = np.broadcast_arrays(np.atleast_1d(kp), np.atleast_1d(ki))
        one_plant = dataclasses.replace(options, gains=gains) if len(groups) == 1 else options
        budget.check(_estimate(backend, n, groups, duration, method, ki, controller, one_plant))
    if backend is Backend.MUJOCO:  # one batch, whatever the plants
        return SOLVERS["mujoco"].run(controller, kp, ki, plant, duration, options)
    if len(groups) == 1:
        solver = choose_solver(backend, method, groups[0][0], ki, controller)
        return solver.run(controller, kp, ki, groups[0][0], duration, options)
    kp, ki = (np.broadcast_to(np.atleast_1d(np.asarray(g, float)), (n,)) for g in (kp, ki))
    parts, order = [], np.concatenate([idx for _, idx in groups])
    for k, (p, idx) in enumerate(groups):
        within = None if progress is None else (lambda f, k=k: progress((k + f) / len(groups)))
        solver = choose_solver(backend, method, p, ki[idx], controller)
        parts.append(
            solver.run(
                controller,
                kp[idx],
                ki[idx],
                p,
                duration,
                Options(record=record, dt=dt, progress=within),
            )
        )
    back = np.empty_like(order)
    back[order] = np.arange(n)
    return RunResult.concat(parts).take(back)


def _estimate(
    backend: Backend,
    n: int,
    groups,
    duration: float,
    method,
    ki,
    controller: Controller,
    options: Options,
) -> Estimate:
    if backend is Backend.MUJOCO:
        return SOLVERS["mujoco"].estimate(n, groups[0][0], duration, controller, options)
    est = Estimate("")
    for plant, idx in groups:  # idx None: every simulation (nothing made for them)
        rows = ki if idx is None else _rows(ki, idx, n)
        solver = choose_solver(backend, method, plant, rows, controller)
        one = solver.estimate(n if idx is None else idx.size, plant, duration, controller, options)
        est = est.then(one, est.what or one.what)
    return est


def estimate(
    backend: Backend | str,
    n: int,
    plant: Plant | Sequence[Plant] = Plant(),
    duration: float = NOMINAL_DURATION,
    *,
    record: bool = False,
    method: Method | str = Method.AUTO,
    dt: float | None = None,
    ki=1.0,
    controller: Controller | str = PI,
    gripper=None,
    kp=None,
    nthread: int | None = None,
    calibrate: bool | None = None,
) -> Estimate:
    """What :func:`simulate` of ``n`` gain pairs would cost, without simulating: the
    estimate of the very solver it would run (:func:`choose_solver`).

    ``ki`` (the gains, or any value with their sign) and ``controller`` pick the 1-D
    solver; a user's controller runs on the integrator at its control period. MuJoCo:
    with ``kp`` and ``ki`` the run's ``(n,)`` gains, the estimate knows when each run
    ends early; ``calibrate`` (see :class:`Options`) and ``nthread`` as for the run.
    """
    gains = None
    if kp is not None and np.size(kp) == n and np.size(ki) == n:
        gains = (np.asarray(kp, float).ravel(), np.asarray(ki, float).ravel())
    options = Options(
        record=record, dt=dt, gripper=gripper, gains=gains, calibrate=calibrate, nthread=nthread
    )
    # one plant: no index array of n (an estimate makes nothing the size of the work)
    groups = [(plant, None)] if isinstance(plant, Plant) else _plant_groups(plant, n)
    return _estimate(
        Backend(backend),
        n,
        groups,
        duration,
        method,
        ki,
        Controller.of(controller),
        options,
    )
