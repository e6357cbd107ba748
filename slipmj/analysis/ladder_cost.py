"""Cost per simulation-step of the realism ladder's mechanisms against the bar scene,
measured side by side in one run (docs/ladder-physics.md, "Cost").

For each configuration, ``nsim`` MPI grasps (random gains on the paper's grid, the
nominal plant) are stepped for ``duration`` s of simulated time through the sweep path
(:func:`slipmj.gripper.simulate.simulate_variants`, every simulation to the end): the
wall time inside MuJoCo's step per simulation-step (``mujoco_us``) and all of it, the
Python loop included (``total_us``), each the best of ``rounds`` rounds taken in turn so
that the machine's load falls on all alike; then their ratios to the bar's. A 1 ms
control period over a 0.25 ms physics step takes four physics steps per control step:
``per_control_step_us`` says what a control step costs.

    slipmj ladder cost [--nsim 64] [--duration 0.3] [--rounds 2]
"""

from __future__ import annotations

import numpy as np

from slipmj.core.plant import Plant
from slipmj.gripper.settings import GripperSettings
from slipmj.gripper.simulate import simulate_variants

#: name -> settings, in the order printed; the bar first (the reference).
CONFIGS = {
    "bar (L0)": GripperSettings(),
    "patch, state, 1 ms": GripperSettings(scene="patch"),
    "patch, tactile, 1 ms": GripperSettings(scene="patch", slip_sensor="tactile"),
    "patch, state, 0.25 ms / control 1 ms": GripperSettings(
        scene="patch", timestep=2.5e-4, control_period=1e-3
    ),
    "patch, tactile, 0.25 ms / control 1 ms (L2)": GripperSettings(
        scene="patch", timestep=2.5e-4, control_period=1e-3, slip_sensor="tactile"
    ),
    "patch, tactile, 1 ms, com 0.02 m, finger 2e4 N/m (L3)": GripperSettings(
        scene="patch", slip_sensor="tactile", com_offset=0.02, finger_stiffness=2e4
    ),
}


def measure(nsim: int = 64, duration: float = 0.3, rounds: int = 2) -> dict:
    rng = np.random.default_rng(0)
    kp, ki = rng.uniform(10, 100, nsim), rng.uniform(10, 500, nsim)
    best: dict[str, dict] = {}
    for _ in range(rounds):
        for name, settings in CONFIGS.items():
            stats: dict = {}
            simulate_variants(
                "mpi", kp, ki, Plant(), duration, settings=settings, end_early=False, stats=stats
            )
            steps = stats["sim_steps"]
            row = {
                "mujoco_us": 1e6 * stats["step_seconds"] / steps,
                "total_us": 1e6 * stats["seconds"] / steps,
            }
            old = best.get(name)
            if old is None or row["total_us"] < old["total_us"]:
                best[name] = row
    ref = best["bar (L0)"]
    for name, row in best.items():
        settings = CONFIGS[name]
        per_control = settings.control_steps(settings.timestep or 1e-3)
        row["mujoco_vs_bar"] = row["mujoco_us"] / ref["mujoco_us"]
        row["total_vs_bar"] = row["total_us"] / ref["total_us"]
        row["per_control_step_us"] = row["total_us"] * per_control
    return best
