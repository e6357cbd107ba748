"""One entry point for both models: the exact 1-D Coulomb model and the MuJoCo gripper.

"Backend" in slipmj means only this choice of model: ``"1d"`` or ``"mujoco"``. How the
1-D model is solved is its :class:`~slipmj.core.choices.Method`; how MuJoCo is stepped is
the gripper's business (:mod:`slipmj.gripper.stepping`). :func:`estimate` says what a
call would cost, and :func:`simulate` refuses work past the limits of
:mod:`slipmj.core.budget` before it starts.
"""

from __future__ import annotations

import functools
import hashlib
import math

import numpy as np

from slipmj.core import budget
from slipmj.core.budget import FLOAT, Estimate
from slipmj.core.choices import Backend, Method
from slipmj.core.controllers import ControllerKind
from slipmj.core.noise import sample_count
from slipmj.core.plant import NOMINAL_DURATION, Plant
from slipmj.core.results import RECORD_DT, RunResult
from slipmj.core.user_controllers import ControllerSpec, controller_spec
from slipmj.errors import InputError, NotApplicableError, UnavailableError
from slipmj.onedim import closed_form, integrator, piecewise_exact


def simulate(
    backend: Backend | str,
    kind: ControllerKind | ControllerSpec | str,
    kp,
    ki,
    plant: Plant = Plant(),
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
      kind: "pi", "mpi", or a user's controller: a
        :class:`~slipmj.core.user_controllers.ControllerSpec` or its name
        (``path/to/file.py:ClassName``, ``package.module:ClassName``). In the 1-D model a
        user's controller runs on the integrator, stepped every ``dt`` (default
        :data:`~slipmj.onedim.integrator.SAMPLED_DT`).
      kp, ki: gains, N s/m and N/m, scalars or ``(n,)``.
      plant: the physical setup.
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
        or PI's tail bound, :mod:`slipmj.gripper.loop`); False steps all to ``duration``.

    Raises:
      LimitError: the run would not fit in memory or not finish in
        :data:`~slipmj.core.budget.MAX_SECONDS` (see :func:`estimate`), unless ``force``.
    """
    backend, method = Backend(backend), Method(method)
    spec = controller_spec(kind)
    kind = spec.kind or spec
    if not (isinstance(duration, (int, float)) and math.isfinite(duration) and duration > 0):
        raise InputError(f"duration: expected a number > 0 s, got {duration!r}")
    if dt is not None and not (math.isfinite(dt) and dt > 0):
        raise InputError(f"dt: expected a number > 0 s, got {dt!r}")
    if gripper is not None and backend is not Backend.MUJOCO:
        raise InputError("gripper: the gripper's settings apply to the mujoco backend only")
    n = np.broadcast(np.atleast_1d(kp), np.atleast_1d(ki)).size
    step = dt if dt is not None or gripper is None else gripper.timestep
    budget.check(estimate(backend, n, plant, duration, record=record, method=method, dt=step,
                          ki=ki, controller=spec), force=force)
    if backend is Backend.MUJOCO:
        return _gripper()[2].simulate(
            kind, kp, ki, plant, duration, record=record, timestep=dt, progress=progress,
            nthread=nthread, settings=gripper, end_early=end_early,
        )
    method = resolve_method(method, plant, ki, kind)
    if method in (Method.CLOSED_FORM, Method.PIECEWISE_EXACT):
        t_eval = None
        if record:
            t_eval = np.linspace(0.0, duration, _record_count(duration))
        solver = closed_form if method is Method.CLOSED_FORM else piecewise_exact
        result = solver.solve(kind, kp, ki, plant, duration, t_eval=t_eval)
        if progress is not None:
            progress(1.0)
        return result
    return integrator.simulate(
        kind,
        kp,
        ki,
        plant,
        duration,
        dt=dt or (integrator.DEFAULT_DT if spec.kind else integrator.SAMPLED_DT),
        record=record,
        record_dt=RECORD_DT if record else None,
        progress=progress,
    )


def resolve_method(method: Method | str, plant: Plant, ki, controller="pi") -> Method:
    """The 1-D solver ``method`` means here: ``auto`` is the closed form where it applies,
    else the piecewise-exact solver (exact too, with lag, noise and disturbance); a user's
    controller, a Stribeck law or viscous friction have no exact solution: the
    integrator."""
    method = Method(method)
    if controller_spec(controller).kind is None:
        if method not in (Method.AUTO, Method.INTEGRATOR):
            raise NotApplicableError(f"the {method.value} solver covers only the built-in "
                                     "pi and mpi; a user's controller runs on the integrator")
        return Method.INTEGRATOR
    if method is Method.AUTO:
        if closed_form.applies(plant, ki):
            return Method.CLOSED_FORM
        return Method.PIECEWISE_EXACT if piecewise_exact.applies(plant, ki) else \
            Method.INTEGRATOR
    if method is Method.PIECEWISE_EXACT and not piecewise_exact.applies(plant, ki):
        raise NotApplicableError("the piecewise-exact solver needs Coulomb friction without "
                                 "a viscous term; use the integrator")
    return method


def _record_count(duration: float) -> int:
    """Samples of a recorded series over ``duration`` s (every RECORD_DT, both ends)."""
    return int(round(duration / RECORD_DT)) + 1


def _gripper():
    """slipmj.gripper's loop, model and simulate modules, imported lazily: the 1-D model
    needs no MuJoCo."""
    try:
        from slipmj.gripper import loop, model, simulate
    except ImportError as err:
        if err.name != "mujoco":
            raise
        raise UnavailableError("the mujoco backend needs the mujoco package "
                               "(pip install 'mujoco>=4.0')") from None
    return loop, model, simulate


#: MuJoCo costs, measured on the project's shared 2-core machine (``slipmj bench --only
#: mujoco``: 150-230 us of Python per step of a sub-batch, 2.7-3.3 us per
#: simulation-step, rounded up), and the memory of one simulation's MjData (resident;
#: most of its arena is never touched). The estimate steps every simulation to the end:
#: an upper bound, as runs that are done end early (mean 2.18 s of 10 s for the paper's
#: PI grid, 0.086 s for MPI).
_MJ_SECONDS_PER_STEP = 2.5e-4
_MJ_SECONDS_PER_SIMULATION_STEP = 4e-6
MJ_BYTES_PER_SIMULATION = 64 * 2**10


@functools.lru_cache(maxsize=8)
def mujoco_timestep(scene: str | None = None) -> float:
    """The scene's timestep, s (what MuJoCo runs use without ``dt``); None = the bar."""
    return float(_gripper()[1].load_model(scene=scene).opt.timestep)


@functools.lru_cache(maxsize=8)
def mujoco_model_digest(scene: str | None = None) -> str:
    """SHA-256 of the model files: a stored MuJoCo result is only reused for the model
    that made it. None: the packaged bar scene's MJCF (the digest it always had); a scene
    (short name or file): its description and the MJCF files it compiles from."""
    model = _gripper()[1]
    digest = hashlib.sha256()
    if scene is None:
        for name in (model.SCENE_FILE, model.GRIPPER_FILE):
            digest.update((model.MODEL_FILES / name).read_bytes())
    else:
        from slipmj.gripper import scene as sc

        digest.update(sc.resolve(scene).digest_bytes())
    return digest.hexdigest()


def estimate(backend: Backend | str, n: int, plant: Plant = Plant(),
             duration: float = NOMINAL_DURATION, *, record: bool = False,
             method: Method | str = Method.AUTO, dt: float | None = None,
             ki=1.0, controller="pi") -> Estimate:
    """What :func:`simulate` of ``n`` gain pairs would cost, without simulating.

    ``ki`` (the gains, or any value with their sign) and ``controller`` only pick the 1-D
    method.
    """
    backend = Backend(backend)
    if backend is Backend.ONE_D:
        method = resolve_method(method, plant, ki, controller)
        nt = _record_count(duration) if record else 0
        if method is Method.CLOSED_FORM:
            return closed_form.estimate(n, duration, nt)
        if method is Method.PIECEWISE_EXACT:
            return piecewise_exact.estimate(n, plant, duration, nt)
        default = integrator.DEFAULT_DT if controller_spec(controller).kind else \
            integrator.SAMPLED_DT
        return integrator.estimate(n, plant, duration, dt=dt or default,
                                   record=record, record_dt=RECORD_DT if record else None)
    loop = _gripper()[0]
    h = dt if dt is not None else mujoco_timestep()
    steps = max(1, int(round(duration / h)))
    settle = max(1, int(round(loop.SETTLE_TIME / h)))
    batches = math.ceil(n / loop.SUB_BATCH)
    # the noise value of every step (and its index arrays), each batch's MjData, series
    memory = 4 * FLOAT * (steps + 1) + MJ_BYTES_PER_SIMULATION * min(n, loop.SUB_BATCH)
    if plant.noise_psd > 0:
        memory += FLOAT * sample_count(plant.noise_dt, duration)
    if record:
        every = max(1, int(round(RECORD_DT / h)))
        memory += 4 * FLOAT * n * (steps // every + 1)
    seconds = (steps + settle) * (batches * _MJ_SECONDS_PER_STEP
                                  + n * _MJ_SECONDS_PER_SIMULATION_STEP)
    what = f"{n:,} simulation(s) x {steps:.3g} steps (MuJoCo, timestep {h:g} s over {duration:g} s)"
    return Estimate(what, seconds, memory)
