"""The MuJoCo gripper: the MJCF model (package data), stepping a batch or one MjData, the
closed control loop, sweeps over gains and plants, headless rendering and the viewer.

Importing this package imports ``mujoco``; the 1-D model never does.
"""

from slipmj.gripper.gl import tolerate_bad_mujoco_gl

tolerate_bad_mujoco_gl()  # before any module of this package imports mujoco
