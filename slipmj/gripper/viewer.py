"""Watching a MuJoCo run in MuJoCo's passive viewer (needs a display)."""

from __future__ import annotations

import time

from slipmj.core.controllers import MPI, Controller
from slipmj.core.plant import NOMINAL_DURATION, Plant
from slipmj.core.results import RunResult
from slipmj.gripper.simulate import simulate_single


def view(
    controller: Controller | str = MPI,
    kp: float = 20.0,
    ki: float = 30.0,
    plant: Plant = Plant(),
    duration: float = NOMINAL_DURATION,
    *,
    timestep: float | None = None,
    slowdown: float = 1.0,
    settings=None,
) -> RunResult:
    """Runs :func:`simulate_single` in MuJoCo's passive viewer (needs a display).

    Args:
      slowdown: wall-clock seconds per simulated second (1 = real time).
      settings: the gripper's :class:`~slipmj.gripper.settings.GripperSettings`.
    """
    import mujoco.viewer

    state = {"viewer": None, "start": None}

    def sync(model, data):
        viewer = state["viewer"]
        if viewer is None:
            viewer = state["viewer"] = mujoco.viewer.launch_passive(model, data)
            state["start"] = time.perf_counter()
        if not viewer.is_running():
            return
        ahead = data.time * slowdown - (time.perf_counter() - state["start"])
        if ahead > 1 / 60:
            viewer.sync()
            time.sleep(ahead)

    try:
        return simulate_single(controller, kp, ki, plant, duration, timestep=timestep,
                               callback=sync, settings=settings)
    finally:
        if state["viewer"] is not None:
            state["viewer"].close()
