"""``slipmj bench --only ladder``: each rung's cost per simulation-step and the projected
time of its part of the ladder experiment, measured side by side in one run.

For every rung, the ladder file's whole sub-grid (one batch, as
the experiment runs it) is stepped closed-loop (PI, the paper's nominal plant) for
``duration`` simulated seconds with no early end, so every step is timed; the rungs take
turns for ``REPEATS`` rounds and each keeps its best (the load of a shared machine
drifts within a run). Reported per
rung: the wall time per batch step and per simulation-step, its ratio to L0's (same run,
same load), and the projected wall time of the rung's experiment: both controllers, the
batch stepped to the file's duration (plus the settling). That projection is an upper
bound: on L0 and L1 most MPI runs end early (settled), on the block rungs most runs end
when the block leaves the grasp.

Beside it, each rung's step profile (:mod:`slipmj.ladder.profile`): MuJoCo's stage timers
on one ``MjData`` (collision, constraint setup, main solver, noslip, the rest) and noslip's
sweeps per step; with the batch's MuJoCo and Python shares they make the table that
``slipmj bench --only ladder`` prints (:func:`profile_table`).

Beside the rungs it times ``L1-regularised``: L1's pads with MuJoCo's regularised friction
(``contact="soft-regularised"``, the setting L1 had before its friction rows were
resolved), so the cost of the resolved friction (its noslip pass) is a side-by-side ratio.
``..._mujoco_share`` is the part of the wall time spent inside MuJoCo's batch step (the
rest is the loop's Python and NumPy work per step).

Units: s, us.
"""

from __future__ import annotations

import time

import numpy as np

#: The ladder experiment projected: experiments/ladder/ladder.yaml's sub-grid, duration
#: and controllers, built in so that an installed slipmj projects it without the
#: repository's files (a test checks that the two agree).
LADDER_KP = (10.0, 20.0, 30.0, 40.0, 55.0, 70.0, 85.0, 100.0)  # (N s/m)
LADDER_KI = (10.0, 20.0, 30.0, 50.0, 80.0, 140.0, 250.0, 500.0)  # (N/m)
LADDER_DURATION = 10.0  # (s)
LADDER_CONTROLLERS = ("pi", "mpi")
#: Simulated seconds timed per rung.
BENCH_DURATION = 0.25  # (s)
#: Steps of each rung's loop left out of the timing (the first calls warm up).
WARM_STEPS = 20
#: Rounds over every rung; each rung's best round is reported.
REPEATS = 3


def _grid():
    """The ladder experiment's gains (K_P-major, ``(n,)`` each), duration and number of
    controllers."""
    kk, ii = np.meshgrid(LADDER_KP, LADDER_KI, indexing="ij")
    return kk.ravel(), ii.ravel(), LADDER_DURATION, len(LADDER_CONTROLLERS)


def _batch_step(rung, kp, ki, duration: float, nthread: int) -> tuple[float, float, float, float]:
    """(wall seconds per batch step, of which inside MuJoCo's step, the rung's timestep, the
    share of the wall time inside MuJoCo's step) of the closed loop (PI) over ``kp``,
    ``ki`` in one batch for ``duration`` simulated seconds, no early end."""
    from slipmj.core.controllers import PIController
    from slipmj.core.plant import Plant
    from slipmj.gripper import loop as mj_loop
    from slipmj.gripper import model as mm
    from slipmj.gripper.plant_arrays import PlantArrays
    from slipmj.gripper.stepping import BatchStepper

    loaded = mm.load(settings=rung.settings)
    model = loaded.model
    dt = float(model.opt.timestep)
    params = PlantArrays.of(Plant(), kp.size)
    model.opt.gravity[:] = params.gravity * loaded.index.direction
    backend = BatchStepper(model, loaded.index, params, kp.size, nthread)
    run = mj_loop.ClosedLoop(
        backend,
        PIController(kp, ki),
        params,
        duration,
        dt,
        False,
        end_early=False,
        end_settled=False,
        end_at_release=False,  # every simulation is stepped: the stepping is timed
    )
    for _ in range(min(WARM_STEPS, run.nstep // 2)):  # first calls warm up, untimed
        run.advance()
    done = backend.stats["sim_steps"]  # the settling's and the warm-up's, untimed
    inside = backend.stats["step_seconds"]
    t0 = time.perf_counter()
    while run.advance():
        pass
    wall = time.perf_counter() - t0
    batch_steps = (backend.stats["sim_steps"] - done) / kp.size
    inside_s = backend.stats["step_seconds"] - inside
    return wall / batch_steps, inside_s / batch_steps, dt, inside_s / wall


def _timed_rungs():
    """The rungs, and L1 with MuJoCo's regularised friction (module doc)."""
    from slipmj.ladder import rungs

    l1 = rungs.rung("L1")
    regularised = rungs.Rung(
        "L1-regularised",
        "L1's pads with MuJoCo's regularised friction",
        l1.settings.replace(contact="soft-regularised"),
    )
    return (*rungs.RUNGS, regularised)


def bench(
    duration: float = BENCH_DURATION, nthread: int | None = None, repeats: int = REPEATS
) -> dict:
    """The figures of every rung (module doc)."""
    from slipmj.gripper import loop as mj_loop
    from slipmj.gripper.stepping import default_nthread

    kp, ki, exp_duration, ncontrollers = _grid()
    nthread = default_nthread() if nthread is None else nthread
    figures: dict = {"ladder_pairs": int(kp.size), "ladder_bench_simulated_s": duration}
    per_step: dict[str, float] = {}
    timed = _timed_rungs()
    # rounds over every rung, the best of each kept: a shared machine's load changes
    # within a run, and each round meets it on every rung alike
    mujoco_part: dict[str, float] = {}
    for _ in range(repeats):
        for rung in timed:
            cost, mujoco, dt, share = _batch_step(rung, kp, ki, duration, nthread)
            if cost < per_step.get(rung.name, np.inf):
                per_step[rung.name], mujoco_part[rung.name] = cost, mujoco
                figures[f"ladder_{rung.name}_mujoco_share"] = round(share, 2)
            figures[f"ladder_{rung.name}_timestep_s"] = dt
    for rung in timed:
        dt = figures[f"ladder_{rung.name}_timestep_s"]
        cost = per_step[rung.name]
        steps = exp_duration / dt + round(mj_loop.SETTLE_TIME / dt)
        tag = f"ladder_{rung.name}"
        figures[f"{tag}_us_per_batch_step"] = round(1e6 * cost, 1)
        figures[f"{tag}_us_per_simulation_step"] = round(1e6 * cost / kp.size, 2)
        figures[f"{tag}_mujoco_us_per_simulation_step"] = round(
            1e6 * mujoco_part[rung.name] / kp.size, 2
        )
        figures[f"{tag}_projected_experiment_s"] = round(ncontrollers * steps * cost, 0)
    # where one step goes: MuJoCo's stage timers on one MjData (slipmj.ladder.profile)
    from slipmj.ladder import profile, rungs

    for rung in rungs.RUNGS:
        row = profile.profile_rung(rung, duration=min(duration, profile.PROFILE_DURATION))
        for stage in (*profile.STAGES, "sweeps"):
            unit = "" if stage == "sweeps" else "_us"
            key = "noslip_sweeps_per_step" if stage == "sweeps" else f"profile_{stage}"
            figures[f"ladder_{rung.name}_{key}{unit}"] = round(row[stage], 2)
    if "L0" in per_step:
        for name, cost in per_step.items():
            figures[f"ladder_{name}_step_cost_over_L0"] = round(cost / per_step["L0"], 2)
            figures[f"ladder_{name}_time_over_L0"] = round(
                figures[f"ladder_{name}_projected_experiment_s"]
                / max(figures["ladder_L0_projected_experiment_s"], 1e-9),
                2,
            )
    return figures


def profile_table(figures: dict) -> str:
    """The per-rung profile of :func:`bench`'s figures as a Markdown table
    (:func:`slipmj.ladder.profile.table`)."""
    from slipmj.ladder import profile, rungs

    profiles, batch = {}, {}
    for r in rungs.RUNGS:
        tag = f"ladder_{r.name}"
        if f"{tag}_us_per_simulation_step" not in figures:
            continue
        row = {s: figures[f"{tag}_profile_{s}_us"] for s in profile.STAGES}
        row["sweeps"] = figures[f"{tag}_noslip_sweeps_per_step"]
        profiles[r.name] = row
        batch[r.name] = {
            "total_us": figures[f"{tag}_us_per_simulation_step"],
            "mujoco_us": figures[f"{tag}_mujoco_us_per_simulation_step"],
        }
    return profile.table(profiles, batch)
