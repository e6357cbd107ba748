"""One closed-loop run on one ``MjData``, stepped by the caller, and a squeezed free block at
rest: the set-ups that the measurements of a run's insides (``slipmj ladder physics``, the
step profile of ``slipmj bench --only ladder``) and the tests of free objects share.

A caller steps a :class:`SingleRun` with ``run.loop.advance()`` and reads MuJoCo's state
from ``run.stepper.data`` between steps; :func:`simulate <slipmj.gripper.simulate.simulate>`
is the way to get a run's results without looking inside it.

Units: s, N s/m, N/m, N.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from slipmj.core.controllers import Controller
from slipmj.core.plant import Plant
from slipmj.gripper import model as mm
from slipmj.gripper.loop import ClosedLoop
from slipmj.gripper.plant_arrays import PlantArrays
from slipmj.gripper.scene import SceneIndex
from slipmj.gripper.settings import GripperSettings
from slipmj.gripper.stepping import SingleStepper

#: The squeeze a squeezed block is settled with (N): the shipped keyframes' grip.
SQUEEZE = 20.0  # (N)
#: Steps a squeezed block is settled for before its velocity is zeroed (10 ms at 0.25 ms).
SETTLE_STEPS = 40


@dataclass
class SingleRun:
    """A run ready to step: its model (the run's own), the model's scene index, the
    stepper on one ``MjData``, the loop and the controller that built the loop's law."""

    model: mujoco.MjModel
    index: SceneIndex
    stepper: SingleStepper
    loop: ClosedLoop
    controller: Controller


def single_run(
    settings: GripperSettings,
    kind: str,
    kp: float,
    ki: float,
    duration: float,
    plant: Plant | None = None,
    loaded: mm.Loaded | None = None,
    **ends: bool,
) -> SingleRun:
    """A ``kind`` ("pi" or "mpi") run at gains ``kp`` (N s/m) / ``ki`` (N/m) for
    ``duration`` s on the scene of ``settings``, with ``plant`` (the paper's nominal one by
    default). ``loaded``: a model already loaded for these settings, reused (every run
    made from it then shares its model: give each run its own where runs differ in
    plant). ``ends``: the loop's ``end_early``, ``end_settled``, ``end_at_release``."""
    loaded = loaded or mm.load(settings=settings)
    model, index = loaded.model, loaded.index
    params = PlantArrays.of(plant or Plant(), 1)
    model.opt.gravity[:] = params.gravity * index.direction
    stepper = SingleStepper(model, index, params)
    controller = Controller.of(kind)
    loop = ClosedLoop(
        stepper,
        controller.build(np.array([kp]), np.array([ki])),
        params,
        duration,
        model.opt.timestep,
        record=False,
        settings=settings,
        **ends,
    )
    return SingleRun(model, index, stepper, loop, controller)


def squeezed_block(
    mu: float, stuck: bool = False
) -> tuple[mujoco.MjModel, SceneIndex, mujoco.MjData]:
    """The block scene at 0.25 ms without gravity, squeezed with :data:`SQUEEZE` by its
    keyframe, settled for :data:`SETTLE_STEPS` steps and put at rest, with the pads'
    sliding coefficient ``mu`` (-); ``stuck``: with the impratio of a held object (the
    scene's ``impratio_stuck``) instead of the sliding one."""
    loaded = mm.load(settings=GripperSettings(scene="block", timestep=2.5e-4))
    model, index = loaded.model, loaded.index
    model.opt.gravity[:] = 0.0
    if stuck and index.impratio_stuck:
        model.opt.impratio = float(index.impratio_stuck)
    model.geom_friction[list(index.pad_geoms), 0] = mu
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, index.keyframe)
    for _ in range(SETTLE_STEPS):
        mujoco.mj_step(model, data)
    data.qvel[index.obj_dof : index.obj_dof + 6] = 0.0
    return model, index, data


def in_body_frame(data: mujoco.MjData, body: int, points: np.ndarray) -> np.ndarray:
    """World ``points`` (m, shape ``(..., 3)``) in the frame of ``body`` (kinematics must be
    current: ``mj_kinematics``)."""
    return (np.asarray(points) - data.xpos[body]) @ data.xmat[body].reshape(3, 3)
