<!-- Scene: the bar gripper (gripper.xml) holding a capsule-shaped bar instead of scene.xml's box:
     the same slide joint, pairs, solver and keyframe (scene.xml derives every number); only
     the held geom differs (radius 15 mm, cylinder part 3.07 m + two 15 mm caps = 3.1 m). Its usable slip is computed from the
     capsule's own extent along the slip (slipmj/gripper/scene.py), 3.045 m as the box's. -->
<mujoco model="slip_gripper scene (capsule bar)">
  <include file="gripper.xml"/>
  <option timestep="1e-3" integrator="Euler" cone="elliptic" impratio="1e-4" noslip_iterations="1"/>
  <visual>
    <global offwidth="1280" offheight="960" azimuth="120" elevation="-15"/>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.6 0.6 0.6"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.85 0.85 0.85" rgb2="0.7 0.7 0.7"
             width="256" height="256"/>
    <material name="grid" texture="grid" texrepeat="8 8"/>
    <material name="bar" rgba="0.85 0.6 0.3 1"/>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.65 0.8" rgb2="0.1 0.12 0.18"
             width="256" height="256"/>
  </asset>
  <worldbody>
    <light name="key" pos="1 -2 6" dir="-0.3 0.6 -1" directional="true"/>
    <geom name="floor" type="plane" size="2 2 0.05" material="grid"/>
    <!-- side: as scene.xml's, the gripper a third of the frame wide -->
    <camera name="side" pos="0 -0.42 3.44" xyaxes="1 0 0 0 0 1" fovy="45"/>
    <camera name="closeup" mode="targetbody" target="palm" pos="0.07 -0.2 3.55" fovy="24"/>
    <!-- Centre at z = 5.0 as the box bar's: bottom end 5 cm below the pads. -->
    <body name="bar" pos="0 0 5.0">
      <joint name="bar_slide" type="slide" axis="0 0 -1"/>
      <inertial pos="0 0 0" mass="1" diaginertia="0.80 0.80 1.1e-4"/>
      <geom name="bar" type="capsule" size="0.015 1.535" material="bar"/>
      <site name="bar_mark" pos="0 0 -1.5" size="0.0165 0.004" type="cylinder"
            rgba="0.1 0.1 0.1 1" group="2"/>
    </body>
  </worldbody>
  <contact>
    <pair name="pad_left_bar" geom1="pad_left" geom2="bar" condim="3"
          friction="7 0.7 0.005 0.0001 0.0001" solref="0.002 1" solimp="0.99 0.99 0.001 0.5 2"/>
    <pair name="pad_right_bar" geom1="pad_right" geom2="bar" condim="3"
          friction="7 0.7 0.005 0.0001 0.0001" solref="0.002 1" solimp="0.99 0.99 0.001 0.5 2"/>
  </contact>
  <keyframe>
    <key name="home" qpos="8.4e-8 8.4e-8 0" qvel="0 0 0" act="20" ctrl="20"/>
  </keyframe>
</mujoco>
