"""Throughput of the three ways to run many gripper simulations, on one model.

All figures are simulation-steps per second (one ``mj_step`` of one simulation = 1):

* ``batch_steps_per_s``: the loop of :func:`slipmj.gripper.simulate.simulate` (closed loop: MPI
  and the contact friction law in NumPy between ``mujoco.batch`` steps), after the settling;
* ``rollout_steps_per_s``: ``mujoco.rollout`` (open loop, controls fixed in advance, all
  in C) from the same settled states, the pairs' friction held at the sliding mu;
* ``loop_steps_per_s``: a Python loop of ``mj_step`` per simulation with the package's
  PIController (the loop of :func:`~slipmj.gripper.simulate.simulate_single`), measured on
  ``min(nsim, loop_sims)`` simulations and scaled;
* ``loop_scalar_steps_per_s``: the leanest such loop, a scalar Python PI without NumPy.

Run ``python -m slipmj.gripper.bench`` to print them.
"""

from __future__ import annotations

import time

import mujoco
import numpy as np

from slipmj.core.controllers import PIController
from slipmj.core.grids import paper_grid
from slipmj.core.plant import Plant
from slipmj.core.results import RECORD_DT
from slipmj.gripper import friction
from slipmj.gripper import loop as mj_loop
from slipmj.gripper import model as mm
from slipmj.gripper.loop import ClosedLoop
from slipmj.gripper.plant_arrays import PlantArrays
from slipmj.gripper.settings import GripperSettings
from slipmj.gripper.stepping import BatchStepper, SingleStepper, default_nthread
from slipmj.onedim import closed_form

#: The paper's grid: K_P 10..100 step 1 (91) x K_I 10..500 step 1 (491).
PAPER_GRID_PAIRS = 91 * 491  # 44,681
PAPER_DURATION = 10.0  # (s)


def bench(nsim: int = 1000, duration: float = 0.05, nthread: int = 2, *, loop_sims: int = 20,
          settings: GripperSettings | None = None) -> dict:
    """Measures the three throughputs on the scene at its default time step.

    Args:
      nsim: simulations in the batch and the rollout.
      duration: simulated time per run, s (plus the settling before t = 0 for batch).
      nthread: threads for batch and rollout.
      loop_sims: simulations for the naive loop (scaled: per-step cost is per simulation).
      settings: the gripper's settings (default: the packaged model).

    Returns:
      dict with the three rates, their ratios, the time estimate for the paper's grid
      (``paper_grid_hours``: 44,681 pairs x PI and MPI x 10 s, batched;
      ``paper_grid_hours_early_end_{pi,mpi}``: as :func:`slipmj.gripper.simulate.simulate`
      runs it, each sub-batch ending once its simulations have stopped), and the setup.
    """
    from mujoco import rollout

    settings = settings or GripperSettings()
    model = mm.load_model(settings=settings)
    dt = model.opt.timestep
    nstep = int(round(duration / dt))
    rng = np.random.default_rng(0)
    kp, ki = rng.uniform(10, 100, nsim), rng.uniform(10, 500, nsim)
    plant = Plant()
    params = PlantArrays.of(plant, nsim)

    # Batch, closed loop: settle every grasp (untimed), then time the control loop.
    backend = BatchStepper(model, params, nsim, nthread)
    loop = ClosedLoop(backend, PIController.of_kind("mpi", kp, ki), params, duration, dt,
                      record=False)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    initial = np.empty((nsim, mujoco.mj_stateSize(model, spec)))
    for i in range(nsim):  # the settled t = 0 states, for the other two methods
        mujoco.mj_getState(model, backend.batch.get_data(i), initial[i], spec)
    u0 = backend.ctrl.copy()
    t0 = time.perf_counter()
    while loop.advance():
        pass
    batch_rate = nsim * nstep / (time.perf_counter() - t0)

    # Rollout, open loop from the same states: each grasp's first command held, and the
    # pairs' friction of the sliding start (one model, so one value: mu).
    mu_y, mu_z = friction.tangent_coefficients(np.array([plant.mu]),
                                               friction.y_floor(np.array([plant.mass])))
    pairs = list(backend.index.pairs)
    model.pair_friction[pairs, 0], model.pair_friction[pairs, 1] = mu_y[0], mu_z[0]
    control = np.repeat(u0[:, None, None], nstep, axis=1)
    datas = [mujoco.MjData(model) for _ in range(nthread)]
    with rollout.Rollout(nthread=nthread) as runner:
        runner.rollout(model, datas, initial[:2], control[:2, :2])  # start the pool
        t0 = time.perf_counter()
        runner.rollout(model, datas, initial, control)
        rollout_rate = nsim * nstep / (time.perf_counter() - t0)

    # Per-simulation Python loop: simulate_single's mj_step loop with the package's
    # PIController, one simulation after the other (settling untimed).
    nloop = min(nsim, loop_sims)
    elapsed = 0.0
    one_plant = PlantArrays.of(plant, 1)
    for i in range(nloop):
        single = SingleStepper(mm.load_model(settings=settings), one_plant, None)
        one = ClosedLoop(single, PIController.of_kind("mpi", kp[i : i + 1], ki[i : i + 1]),
                         one_plant, duration, dt, record=False)
        t0 = time.perf_counter()
        while one.advance():
            pass
        elapsed += time.perf_counter() - t0
    loop_rate = nloop * nstep / elapsed

    # The leanest Python loop: scalar Python PI and friction coefficient, no NumPy.
    bar = backend.index.bar_dof
    d = mujoco.MjData(model)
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

    nsettle = max(1, int(round(mj_loop.SETTLE_TIME / dt)))
    grid_steps = PAPER_GRID_PAIRS * 2 * (round(PAPER_DURATION / dt) + nsettle)
    early = {kind: paper_grid_steps_with_early_end(kind, dt) for kind in ("pi", "mpi")}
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
        "paper_grid_hours": grid_steps / batch_rate / 3600.0,
        "paper_grid_hours_early_end_pi": early["pi"] / batch_rate / 3600.0,
        "paper_grid_hours_early_end_mpi": early["mpi"] / batch_rate / 3600.0,
    }


def paper_grid_steps_with_early_end(kind: str, dt: float) -> int:
    """Simulation-steps of the paper grid as :func:`slipmj.gripper.simulate.simulate` runs it.

    It sorts the pairs by the closed form's stop time into sub-batches of
    ``SUB_BATCH`` and ends each once all of its simulations have been stuck for
    ``SETTLED_HOLD``; a sub-batch holding a pair that never stops runs the full 10 s.
    """
    kp, ki = paper_grid()
    stop = closed_form.solve(kind, kp, ki).stop_time
    stop = np.sort(np.nan_to_num(stop, nan=np.inf))
    nsettle = max(1, int(round(mj_loop.SETTLE_TIME / dt)))
    steps = 0
    for i in range(0, stop.size, mj_loop.SUB_BATCH):
        chunk = stop[i : i + mj_loop.SUB_BATCH]
        until = min(PAPER_DURATION, chunk.max() + mj_loop.SETTLED_HOLD + RECORD_DT)
        steps += chunk.size * (int(round(until / dt)) + nsettle)
    return steps


def main() -> None:
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--nsim", type=int, default=1000)
    parser.add_argument("--duration", type=float, default=0.05)
    parser.add_argument("--nthread", type=int, default=default_nthread())
    args = parser.parse_args()
    for key, value in bench(args.nsim, args.duration, args.nthread).items():
        print(f"{key:>22}: {value:.4g}" if isinstance(value, float) else f"{key:>22}: {value}")


if __name__ == "__main__":
    main()
