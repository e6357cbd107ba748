"""Speed of the MuJoCo gripper, measured side by side in one run.

Two parts, all rates in simulation-steps per second (one ``mj_step`` of one
simulation = 1) or gain pairs per second:

:func:`bench_sweep`, the figure that matters: a uniform sample of the paper's grid (every
``stride``-th of its 44,681 pairs, 10 s runs) through the real sweep path
(:func:`slipmj.gripper.simulate.simulate`: sorted sub-batches, each simulation ending
once it is done, only live ones stepped), for PI and MPI: pairs per second, the
projected time of the full grid, the share of the time outside MuJoCo's step (the
Python controller and bookkeeping), and the ratio to *brute force*: every pair stepped
for the whole 10 s at ``mujoco.rollout``'s speed (open loop, all in C) on the same
scene, measured in the same run, at the same timestep and at the 0.1 ms step of the
earlier model.

:func:`bench`, the stepping itself on ``nsim`` simulations:

* ``batch_steps_per_s``: the loop of :func:`slipmj.gripper.simulate.simulate` (closed loop: MPI
  and the contact friction law in NumPy between ``mujoco.batch`` steps), after the settling;
* ``rollout_steps_per_s``: ``mujoco.rollout`` (open loop, controls fixed in advance, all
  in C) from the same settled states, the pairs' friction held at the sliding mu;
* ``loop_steps_per_s``: a Python loop of ``mj_step`` per simulation with the package's
  PIController (the loop of :func:`~slipmj.gripper.simulate.simulate_single`), measured on
  ``min(nsim, loop_sims)`` simulations and scaled;
* ``loop_scalar_steps_per_s``: the leanest such loop, a scalar Python PI without NumPy.

``slipmj bench --only mujoco`` prints them.
"""

from __future__ import annotations

import copy
import time

import mujoco
import numpy as np

from slipmj.core.controllers import PIController
from slipmj.core.grids import paper_grid
from slipmj.core.plant import Plant
from slipmj.gripper import friction
from slipmj.gripper import loop as mj_loop
from slipmj.gripper import model as mm
from slipmj.gripper.loop import ClosedLoop
from slipmj.gripper.plant_arrays import PlantArrays
from slipmj.gripper.settings import GripperSettings
from slipmj.gripper.stepping import BatchStepper, SingleStepper

#: The paper's grid: K_P 10..100 step 1 (91) x K_I 10..500 step 1 (491).
PAPER_GRID_PAIRS = 91 * 491  # 44,681
PAPER_DURATION = 10.0  # (s)


def bench(
    nsim: int = 1000,
    duration: float = 0.5,
    nthread: int = 2,
    *,
    loop_sims: int = 20,
    settings: GripperSettings | None = None,
) -> dict:
    """Measures the four stepping rates on the scene at its default time step.

    Args:
      nsim: simulations in the batch and the rollout.
      duration: simulated time per run, s (plus the settling before t = 0 for batch).
      nthread: threads for batch and rollout.
      loop_sims: simulations for the naive loop (scaled: per-step cost is per simulation).
      settings: the gripper's settings (default: the packaged model).

    Returns:
      dict with the four rates, their ratios and the setup.
    """
    settings = settings or GripperSettings()
    loaded = mm.load(settings=settings)
    model = loaded.model
    dt = model.opt.timestep
    nstep = int(round(duration / dt))
    plant = Plant()

    # Batch, closed loop: settle every grasp (untimed), then time the control loop.
    loop, initial = _settled_batch(loaded, nsim, nthread, duration)
    backend, (kp, ki) = loop.be, (loop.controller.kp, loop.controller.ki)
    u0 = backend.ctrl.copy()
    done = backend.stats["sim_steps"]  # the settling's
    t0 = time.perf_counter()
    while loop.advance():
        pass
    batch_rate = (backend.stats["sim_steps"] - done) / (time.perf_counter() - t0)

    rollout_rate = _rollout_rate(loaded, initial, u0, nstep, nthread, plant)

    # Per-simulation Python loop: simulate_single's mj_step loop with the package's
    # PIController, one simulation after the other (settling untimed).
    nloop = min(nsim, loop_sims)
    elapsed, looped = 0.0, 0
    one_plant = PlantArrays.of(plant, 1)
    for i in range(nloop):
        own = mm.load(settings=settings)  # each run changes its model's friction
        single = SingleStepper(own.model, own.index, one_plant, None)
        one = ClosedLoop(
            single,
            PIController(kp[i : i + 1], ki[i : i + 1], monotonic=True),
            one_plant,
            duration,
            dt,
            record=False,
            end_early=False,
            end_settled=False,
        )
        t0 = time.perf_counter()
        while one.advance():
            pass
        elapsed += time.perf_counter() - t0
        looped += int(round(one.ended_at[0] / dt))  # a settled run ends early
    loop_rate = looped / elapsed

    # The leanest Python loop: scalar Python PI and friction coefficient, no NumPy.
    bar, pairs = backend.index.obj_dof, list(backend.index.pairs)
    d = mujoco.MjData(model)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS  # initial's
    t0 = time.perf_counter()
    for i in range(nloop):
        mujoco.mj_setState(model, d, initial[i], spec)
        h, last, peak = 0.0, plant.v0, kp[i] * plant.v0
        for _ in range(nstep):
            model.pair_friction[pairs, 1] = plant.mu  # the sliding coefficient, every step
            mujoco.mj_step(model, d)
            v = d.qvel[bar]
            h += 0.5 * dt * (last + v)
            last = v
            peak = max(peak, ki[i] * h + kp[i] * v)
            d.ctrl[0] = max(peak, 0.0)
    scalar_rate = nloop * nstep / (time.perf_counter() - t0)

    return {
        "nsim": nsim,
        "nthread": nthread,
        "timestep": dt,
        "nstep": nstep,
        "batch_steps_per_s": batch_rate,
        "rollout_steps_per_s": rollout_rate,
        "loop_steps_per_s": loop_rate,
        "loop_scalar_steps_per_s": scalar_rate,
        "batch_over_rollout": batch_rate / rollout_rate,
        "batch_over_loop": batch_rate / loop_rate,
        "batch_over_scalar_loop": batch_rate / scalar_rate,
        "us_per_step_batch": 1e6 / batch_rate,
    }


def _settled_batch(loaded: mm.Loaded, nsim: int, nthread: int, duration: float):
    """``nsim`` MPI grasps (random gains, the nominal plant) settled in a batch, as
    :func:`slipmj.gripper.simulate.simulate` starts them: their ClosedLoop, which steps
    every simulation to ``duration``, and their t = 0 states ``(nsim, nstate)``
    (``mjSTATE_FULLPHYSICS``), for the methods that start from the same states."""
    rng = np.random.default_rng(0)
    kp, ki = rng.uniform(10, 100, nsim), rng.uniform(10, 500, nsim)
    params = PlantArrays.of(Plant(), nsim)
    model = loaded.model
    backend = BatchStepper(model, loaded.index, params, nsim, nthread)
    loop = ClosedLoop(
        backend,
        PIController(kp, ki, monotonic=True),
        params,
        duration,
        model.opt.timestep,
        record=False,
        end_early=False,
        end_settled=False,
    )
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    initial = np.empty((nsim, mujoco.mj_stateSize(model, spec)))
    for i in range(nsim):
        mujoco.mj_getState(model, backend.batch.get_data(i), initial[i], spec)
    return loop, initial


def _rollout_rate(loaded: mm.Loaded, initial, u0, nstep: int, nthread: int, plant: Plant) -> float:
    """Simulation-steps per second of ``mujoco.rollout``, open loop from ``initial``:
    each grasp's first command held, the pairs' friction of the sliding start (one model,
    so one value: mu). Brute force's speed."""
    from mujoco import rollout

    model = copy.copy(loaded.model)  # its pair friction is changed here
    index = loaded.index
    mu_y, mu_z = friction.tangent_coefficients(
        np.array([plant.mu]), friction.y_floor(np.array([plant.mass]))
    )
    pairs = list(index.pairs)
    model.pair_friction[pairs, 0], model.pair_friction[pairs, 1] = mu_y[0], mu_z[0]
    control = np.repeat(u0[:, None, None], nstep, axis=1)
    datas = [mujoco.MjData(model) for _ in range(nthread)]
    with rollout.Rollout(nthread=nthread) as runner:
        runner.rollout(model, datas, initial[:2], control[:2, :2])  # start the pool
        t0 = time.perf_counter()
        runner.rollout(model, datas, initial, control)
        return initial.shape[0] * nstep / (time.perf_counter() - t0)


#: Every this many pairs of the paper grid make the sweep's sample (6,383 pairs).
SWEEP_STRIDE = 7
#: The coarser sample of ``--quick`` (951 pairs).
QUICK_STRIDE = 47
#: The earlier model's timestep (s), brute force's second reference.
FINE_TIMESTEP = 1e-4  # (s)


def bench_sweep(
    stride: int = SWEEP_STRIDE,
    nthread: int = 2,
    *,
    settings: GripperSettings | None = None,
    rollout_nsim: int = 256,
    rollout_duration: float = 0.2,
) -> dict:
    """The paper grid's PI and MPI sweeps on a uniform sample, against brute force.

    Args:
      stride: every ``stride``-th pair of :func:`slipmj.core.grids.paper_grid` (its
        44,681 pairs in K_P-major order, so the sample covers every K_P row).
      nthread: threads of the batches and the rollouts.
      settings: the gripper (default: the packaged model, its 1 ms step).
      rollout_nsim, rollout_duration: size of the rollouts that measure brute force's
        rate (s of simulated time each).

    Returns:
      ``sweep_{pi,mpi}_*``: ``pairs``, ``seconds``, ``pairs_per_s``,
      ``projected_grid_min`` (44,681 pairs at that rate), ``mean_simulated_s`` (how long
      a simulation ran before it ended, of 10 s), ``us_per_sim_step`` (all the time over
      the simulation-steps done), ``python_share`` (the time outside MuJoCo's step),
      ``speedup_vs_brute_force`` and ``speedup_vs_brute_force_fine`` (brute force's grid
      time over the projected one); ``brute_force_grid_min`` at the scene's step and
      ``brute_force_fine_grid_min`` at ``FINE_TIMESTEP``, with the rollout rates they
      come from (``brute_force[_fine]_rollout_steps_per_s``).
    """
    from slipmj.gripper.simulate import simulate_variants

    settings = settings or GripperSettings()
    loaded = mm.load(settings=settings)
    dt = loaded.model.opt.timestep
    fine = mm.load(settings=settings.replace(timestep=FINE_TIMESTEP))
    kp, ki = paper_grid()
    kp, ki = kp[::stride], ki[::stride]
    plant = Plant()
    figures = {"timestep": dt, "nthread": nthread, "grid_pairs": PAPER_GRID_PAIRS}
    brute = {}
    for name, one in (("", loaded), ("_fine", fine)):
        step = one.model.opt.timestep
        nstep = max(2, int(round(rollout_duration / step)))
        settled, initial = _settled_batch(one, rollout_nsim, nthread, rollout_duration)
        rate = _rollout_rate(one, initial, settled.be.ctrl.copy(), nstep, nthread, plant)
        steps = PAPER_DURATION / step + int(round(mj_loop.SETTLE_TIME / step))
        brute[name] = PAPER_GRID_PAIRS * steps / rate
        figures[f"brute_force{name}_rollout_steps_per_s"] = rate
        figures[f"brute_force{name}_grid_min"] = brute[name] / 60.0
    figures["fine_timestep"] = FINE_TIMESTEP
    for kind in ("pi", "mpi"):
        stats: dict[str, float] = {}
        r = simulate_variants(
            kind, kp, ki, plant, PAPER_DURATION, nthread=nthread, settings=settings, stats=stats
        )
        seconds = stats["seconds"]
        projected = PAPER_GRID_PAIRS * seconds / kp.size
        figures.update(
            {
                f"sweep_{kind}_pairs": int(kp.size),
                f"sweep_{kind}_seconds": seconds,
                f"sweep_{kind}_pairs_per_s": kp.size / seconds,
                f"sweep_{kind}_projected_grid_min": projected / 60.0,
                f"sweep_{kind}_mean_simulated_s": float(np.mean(r.extras["ended_at"])),
                f"sweep_{kind}_us_per_sim_step": 1e6 * seconds / stats["sim_steps"],
                f"sweep_{kind}_python_share": 1.0 - stats["step_seconds"] / seconds,
                f"sweep_{kind}_speedup_vs_brute_force": brute[""] / projected,
                f"sweep_{kind}_speedup_vs_brute_force_fine": brute["_fine"] / projected,
            }
        )
    return figures


def step_accounts(result, timestep: float, settle_steps: int) -> dict:
    """Simulation-steps of a sweep's runs, ``(n,)`` each: ``stepped`` (what the loop
    stepped: the grasp's settling, then up to each run's end) and ``needed`` (what the
    physics needs before nothing can change the metrics: the settling, then a run that
    stops up to its stop, a run continued in closed form up to where MuJoCo's steps
    became the sliding recurrence, any other up to the duration). ``stepped - needed`` is
    what the early ending leaves: the held runs' hold and the end check's period."""
    ended = np.rint(result.extras["ended_at"] / timestep)
    stop = result.stop_time
    held = np.isfinite(stop) & (ended < np.rint(result.duration / timestep))
    needed = np.where(held, np.ceil(np.nan_to_num(stop) / timestep - 1e-9), ended)
    return {"stepped": settle_steps + ended, "needed": settle_steps + needed}


#: Every this many pairs of the paper grid in ``bench_grid(quick=True)`` (6,383 pairs).
GRID_QUICK_STRIDE = SWEEP_STRIDE


def bench_grid(
    quick: bool = False,
    nthread: int = 2,
    *,
    settings: GripperSettings | None = None,
    rollout_nsim: int = 256,
    rollout_duration: float = 0.2,
) -> dict:
    """The paper's whole grid in MuJoCo, PI and MPI, through the sweep path
    (:func:`slipmj.gripper.simulate.simulate_variants`, the path of ``slipmj run
    experiments/fig08_mpi_pareto.yaml --set backend=mujoco``), with its step accounts.

    Per controller: ``grid_{pi,mpi}_steps_stepped`` and ``_steps_needed``
    (:func:`step_accounts`; load-independent) and their ratio, ``_steps_full_length``
    (every run stepped to its 10 s) and the ratio to it, the runs that stopped, were
    continued, or ran to the end, ``_seconds`` (wall) and ``_cpu_seconds`` (this
    process, both threads), ``_us_per_sim_step`` (wall over the steps stepped), and
    ``_over_rollout``: the wall time over the steps stepped at ``mujoco.rollout``'s
    rate measured in the same run on the same scene (1: the loop costs nothing beyond
    MuJoCo's own stepping). ``quick``: every ``GRID_QUICK_STRIDE``-th pair, projected
    to the whole grid (``_projected_grid_s``).
    """
    from slipmj.gripper.simulate import simulate_variants

    settings = settings or GripperSettings()
    loaded = mm.load(settings=settings)
    model = loaded.model
    dt = float(model.opt.timestep)
    settle = max(1, int(round(mj_loop.SETTLE_TIME / dt)))
    stride = GRID_QUICK_STRIDE if quick else 1
    kp, ki = (g[::stride] for g in paper_grid())
    settled, initial = _settled_batch(loaded, rollout_nsim, nthread, rollout_duration)
    nstep = max(2, int(round(rollout_duration / dt)))
    rollout = _rollout_rate(loaded, initial, settled.be.ctrl.copy(), nstep, nthread, Plant())
    figures: dict = {"grid_pairs": int(kp.size), "grid_stride": stride, "timestep": dt}
    figures["grid_rollout_steps_per_s"] = rollout
    total = 0.0
    for kind in ("pi", "mpi"):
        stats: dict[str, float] = {}
        cpu = time.process_time()
        r = simulate_variants(kind, kp, ki, Plant(), PAPER_DURATION, nthread=nthread, stats=stats)
        cpu = time.process_time() - cpu
        steps = step_accounts(r, dt, settle)
        stepped, needed = float(steps["stepped"].sum()), float(steps["needed"].sum())
        full = kp.size * (settle + round(PAPER_DURATION / dt))
        seconds = stats["seconds"]
        tag = f"grid_{kind}"
        figures.update(
            {
                f"{tag}_steps_stepped": int(stats["sim_steps"]),
                f"{tag}_steps_needed": int(needed),
                f"{tag}_stepped_over_needed": stepped / needed,
                f"{tag}_steps_full_length": int(full),
                f"{tag}_full_length_over_stepped": full / stepped,
                f"{tag}_runs_stopped": int(np.isfinite(r.stop_time).sum()),
                f"{tag}_runs_continued": int(r.extras["continued"].sum()),
                f"{tag}_runs_to_the_end": int(np.sum(r.extras["ended_at"] >= PAPER_DURATION)),
                f"{tag}_mean_simulated_s": float(np.mean(r.extras["ended_at"])),
                f"{tag}_seconds": seconds,
                f"{tag}_cpu_seconds": cpu,
                f"{tag}_us_per_sim_step": 1e6 * seconds / stats["sim_steps"],
                f"{tag}_python_share": 1.0 - stats["step_seconds"] / seconds,
                f"{tag}_over_rollout": seconds / (stats["sim_steps"] / rollout),
            }
        )
        total += seconds
    figures["grid_seconds"] = total
    figures["grid_projected_grid_s"] = total * stride
    return figures
