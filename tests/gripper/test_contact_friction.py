"""Why slipmj's pads carry only the normal force (models/gripper/README.md).

With MuJoCo's contact friction on the pads (condim 3), a sliding bar pushes the
force-controlled fingers apart and the pads chatter (measured: normal-force std / mean
0.48 at 1 mm/s, 0.88 at 1 cm/s, 8.6 at 1 m/s); a bar at rest is held smoothly. These tests measure that on the shipped gripper, so that a MuJoCo
release that removes the effect makes them fail and the design can be revisited.
"""

import mujoco
import numpy as np
import pytest

from slipmj.gripper import model as mm


def _gripper(contact_friction: bool) -> mujoco.MjModel:
    spec = mm.load_spec()
    if contact_friction:
        for name in mm.PAD_GEOMS:
            geom = spec.geom(name)
            geom.condim = 3
            geom.friction = [0.7, 0.005, 0.0001]
        spec.joint(mm.BAR_JOINT).frictionloss = 0.0
    return spec.compile()


def _normal_force_ripple(model, speed: float, squeeze: float = 20.0, steps: int = 1000) -> float:
    """std / mean of the pads' contact normal force while the bar slides at ``speed``."""
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    ix = mm.GripperIndex.of(model)
    data.ctrl[ix.grip] = data.act[ix.grip] = squeeze
    forces = []
    for _ in range(steps):
        data.qvel[ix.bar_dof] = speed  # the bar held at this slip speed
        mujoco.mj_step(model, data)
        forces.append(mm.pad_normal_forces(data).sum())
    forces = np.array(forces[100:])  # after the first 10 ms
    return float(forces.std() / forces.mean())


def test_frictionless_pads_hold_the_commanded_force_while_sliding():
    assert _normal_force_ripple(_gripper(contact_friction=False), speed=1.0) < 1e-6


@pytest.mark.parametrize("speed", [0.01, 1.0])
def test_contact_friction_chatters_while_sliding(speed):
    """At 1 cm/s and at the paper's v0 the normal force swings by more than 30 % of its mean."""
    assert _normal_force_ripple(_gripper(contact_friction=True), speed=speed) > 0.3


def test_contact_friction_is_smooth_at_rest():
    assert _normal_force_ripple(_gripper(contact_friction=True), speed=0.0) < 1e-6
