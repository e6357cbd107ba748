"""Watching a MuJoCo run in MuJoCo's passive viewer (needs a display)."""

from __future__ import annotations

import re
import time
import warnings

from slipmj.core.controllers import MPI, Controller
from slipmj.core.plant import NOMINAL_DURATION, Plant
from slipmj.core.results import RunResult
from slipmj.errors import UnavailableError, one_line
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
    check_display()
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
        return simulate_single(
            controller, kp, ki, plant, duration, timestep=timestep, callback=sync, settings=settings
        )
    finally:
        if state["viewer"] is not None:
            state["viewer"].close()


def check_display() -> None:
    """Raises UnavailableError, one line, where MuJoCo's viewer cannot open a window.

    The viewer's own failure (GLFW cannot start without a display) prints GLFW's error
    and ends the process from C, past any handler: so GLFW is started here first, with
    its complaints caught, and shut again (the viewer starts it anew).
    """
    try:
        import glfw
    except ImportError as err:
        raise UnavailableError(f"--view needs the glfw package ({one_line(err)})") from None
    with warnings.catch_warnings(record=True) as said:
        warnings.simplefilter("always")
        try:
            ok = glfw.init()
        except Exception as err:  # noqa: BLE001 - a library without its shared object
            # The error stands in for a warning's message: only one_line(str) reads it, below.
            ok, said = False, [warnings.WarningMessage(err, UserWarning, "", 0)]  # type: ignore[arg-type]
    if not ok:
        # GLFW's complaints read "(65550) b'X11: The DISPLAY ... is missing'"
        why = (
            "; ".join(
                re.sub(r"^\(\d+\) b?['\"](.*)['\"]$", r"\1", one_line(w.message)) for w in said
            )
            or "GLFW cannot start"
        )
        raise UnavailableError(
            f"--view needs a display, and MuJoCo's viewer cannot open a "
            f"window here ({why}); run without --view, or use slipmj "
            "render for pictures"
        )
    glfw.terminate()
