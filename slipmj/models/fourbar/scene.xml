<mujoco model="slipmj four-bar gripper (slipmj scene)">
  <!-- written by slipmj import from gripper.xml: that file is attached as it is, its names prefixed with 'gripper/'; slipmj adds the held object, its free joint, the contact options, the grasp keyframe, sensors and cameras -->
  <compiler angle="radian" />
  <option timestep="0.001" impratio="1e-06" cone="elliptic" noslip_iterations="16" />
  <visual>
    <global offwidth="1280" offheight="960" />
  </visual>
  <asset>
    <model name="gripper" file="gripper.xml" />
    <texture type="skybox" colorspace="auto" name="sky" builtin="gradient" rgb1="0.55 0.65 0.8" rgb2="0.1 0.12 0.18" width="256" height="1536" />
  </asset>
  <worldbody>
    <frame pos="-0 0.100001086 -0" quat="-0.5 -0.5 -0.5 0.5">
      <attach model="gripper" prefix="gripper/" />
    </frame>
    <camera name="closeup" target="object" pos="0.12 -0.16 0.04" mode="targetbody" fovy="40" />
    <camera name="side" target="object" pos="1.2 -0.6 0.1" mode="targetbody" fovy="50" />
    <light name="key" pos="0.6 -1 1.5" dir="-0.259161 0.431934 -0.863868" type="directional" />
    <body name="object">
      <inertial pos="0 0 0" mass="1" diaginertia="0.85335 0.853408 9.13333e-05" />
      <joint name="object_free" type="free" />
      <geom name="object_geom" size="0.015 0.007 1.6" quat="0 1 0 0" type="box" rgba="0.3 0.6 0.85 1" />
      <site name="object_mark" size="0.0155 0.0075 0.002" quat="0 1 0 0" type="box" group="2" rgba="0.1 0.1 0.1 1" />
    </body>
  </worldbody>
  <sensor>
    <actuatorfrc name="fingers_force" actuator="gripper/fingers" />
    <framelinvel objtype="body" objname="object" name="object_velocity" />
  </sensor>
  <keyframe>
    <key name="grasp" qpos="0.000111278812 -0.000219921626 0.000115044451 0.000111278812 -0.000219921626 0.000115044451 0 0 0 1 0 0 0" ctrl="255" />
  </keyframe>
</mujoco>
