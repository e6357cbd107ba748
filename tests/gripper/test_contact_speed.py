"""A free object's contact speed (``contact_speed``, the free objects' stop rule reads it
every step), computed for every pad geom at once, against a plain per-simulation,
per-pad computation with MuJoCo's own quaternion-to-matrix, on a sliding and turning
block: ``|v_o + omega x (p - x_o)|`` less its part along the pad's normal."""

import mujoco
import numpy as np

from slipmj.core.controllers import PIController
from slipmj.core.plant import Plant
from slipmj.gripper import loop as mj_loop
from slipmj.gripper import model as mm
from slipmj.gripper.plant_arrays import PlantArrays
from slipmj.gripper.stepping import BatchStepper
from slipmj.ladder import rungs


def _by_hand(be, ix) -> np.ndarray:
    out = []
    for s in range(be._qpos.shape[0]):
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, np.asarray(be._quat[s], float))
        omega = rot.reshape(3, 3) @ be._qvel[s, ix.obj_dof + 3 : ix.obj_dof + 6]
        v_o = be._qvel[s, ix.obj_dof : ix.obj_dof + 3]
        speeds = []
        for g, normal in zip(ix.pad_geoms, ix.pad_normals):
            v = v_o + np.cross(omega, be._geom_xpos[s, g] - be._pos[s])
            v = v - np.dot(v, normal) * np.asarray(normal)
            speeds.append(float(np.linalg.norm(v)))
        out.append(max(speeds))
    return np.array(out)


def test_every_pad_at_once_equals_the_per_pad_computation():
    # the block 15 mm off centre turns as it slides: omega x lever is not small
    loaded = mm.load(settings=rungs.rung("L3-block-com15mm").settings)
    ix = loaded.index
    kp, ki = np.array([10.0, 30.0, 60.0, 100.0]), np.array([10.0, 200.0, 50.0, 500.0])
    params = PlantArrays.of(Plant(), kp.size)
    loaded.model.opt.gravity[:] = params.gravity * ix.direction
    be = BatchStepper(loaded.model, ix, params, kp.size, 1)
    run = mj_loop.ClosedLoop(
        be, PIController(kp, ki), params, 0.05, float(loaded.model.opt.timestep), False
    )
    checked = 0
    for k in range(150):
        if not run.advance():
            break
        if k % 10 == 9:
            got, want = be.contact_speed(), _by_hand(be, ix)
            np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-15)
            checked += int(np.sum(want > 1e-6))
    assert checked > 20  # sliding contacts were compared, not only held ones
