<!-- Scene: the gripper holding a long bar that slips down through the pads.
     The bar is the paper's body (m = 1 kg); its length bounds the slip, as the paper's
     "body length" bounds TSD (its Fig. 15). -->
<mujoco model="slip_gripper scene">
  <include file="gripper.xml"/>

  <!-- timestep 1 ms: the largest step that keeps the cross-validation against the 1-D model
       within 1 % median and 3 % worst on every variation of the paper (README, "Speed";
       slipmj crossval --variations --timestep DT measures it), 10 times cheaper than 0.1 ms.
       Euler's position update makes the slip a right Riemann sum of the velocity, short by
       v0 dt / 2 = 0.5 mm; slipmj reports the trapezoid of the velocity samples instead, which
       removes that bias exactly. The remaining error is the controller's one-step delay.
       cone elliptic, impratio 1e-4, noslip_iterations 1 (README, "Contact friction"): the main
       solver's friction rows are made so soft (effective impratio 1e-4 / 10^2 = 1e-6, see the
       pairs' y coefficient) that they never reach their cone, so MuJoCo's velocity-level coupling
       of normal and friction never pushes the pads apart; one noslip pass then solves the friction
       rows without softness on the pairs' cone: Coulomb friction at the contact's normal force,
       mu N while sliding, anything inside the cone while stuck, no creep. Newton, its defaults.
       impratio and noslip_iterations are scene.yaml's noslip solver (where slipmj reads the
       solvers from), repeated so that MuJoCo alone opens this file as slipmj runs it. -->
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
    <!-- Gradient sky: offscreen pictures get a background instead of black. -->
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.65 0.8" rgb2="0.1 0.12 0.18"
             width="256" height="256"/>
  </asset>

  <worldbody>
    <light name="key" pos="1 -2 6" dir="-0.3 0.6 -1" directional="true"/>
    <geom name="floor" type="plane" size="2 2 0.05" material="grid"/>
    <!-- side, front: 0.42 m from the bar, level with a point 6 cm below the palm: the 14 cm
         gripper fills a third of the frame's width, and the frame (0.35 m tall at fovy 45) shows
         the bar from 23 cm below the pads' centres to the palm's top, where the slip of most
         runs is seen; slipmj render's ruler on the bar reads longer ones at the red bar. -->
    <camera name="side" pos="0 -0.42 3.44" xyaxes="1 0 0 0 0 1" fovy="45"/>
    <camera name="front" pos="0.42 0 3.44" xyaxes="0 1 0 0 0 1" fovy="45"/>
    <!-- closeup: the pads and the bar between them fill the frame (about 12 x 9 cm at 4:3, from
         0.22 m, slightly in front and above); it aims at the palm's origin, the pads' centre.
         Snapshots draw MuJoCo's contact points and forces in it (slipmj/gripper/render.py). -->
    <camera name="closeup" mode="targetbody" target="palm" pos="0.07 -0.2 3.55" fovy="24"/>
    <!-- Bar 30 x 40 mm, 3.1 m long (half-sizes 0.015 0.02 1.55). Centre at z = 5.0 = 3.5 (palm)
         - 0.05 + 1.55: the bar's bottom end hangs 5 cm below the pads' centres, its top end
         3.045 m above the tops of the pad spheres (the usable slip). -->
    <body name="bar" pos="0 0 5.0">
      <!-- Axis 0 0 -1: qpos = slip distance, qvel = slip velocity, positive along gravity. No
           frictionloss: the bar is held only by the pads' contact friction. -->
      <joint name="bar_slide" type="slide" axis="0 0 -1"/>
      <!-- Mass 1 kg (paper nominal; slipmj sets it per simulation). Inertia of a 1 kg box of
           this size; only the slide moves, so it does not enter the dynamics. -->
      <inertial pos="0 0 0" mass="1" diaginertia="0.80 0.80 2.2e-4"/>
      <geom name="bar" type="box" size="0.015 0.02 1.55" material="bar" group="3"/>
      <!-- What the cameras see of the bar (group 2, no collisions), same box. -->
      <geom name="bar_visual" type="box" size="0.015 0.02 1.55" material="bar" group="2"
            contype="0" conaffinity="0" density="0"/>
      <!-- bar_mark: a dark stripe around the bar at the pads' centre height at t = 0
           (z = 5.0 - 1.5 = 3.5, the palm's height): the initial contact. Its distance below
           the red world marker that slipmj render draws there is the slip. -->
      <site name="bar_mark" pos="0 0 -1.5" size="0.0165 0.0215 0.004" type="box"
            rgba="0.1 0.1 0.1 1" group="2"/>
    </body>
  </worldbody>

  <contact>
    <!-- The only contacts of the pads (their geoms have contype = conaffinity = 0). condim 3,
         elliptic cone. friction = [mu_y, mu_z, torsion, roll, roll] in the contact frame, whose
         normal is world x, first tangent world y and second tangent world z, the slip (slipmj
         checks this frame when it loads the model). mu_z = 0.7 is the paper's mu (per pad:
         friction mu f_n / 2 on a normal force f_n / 2). mu_y = 10 mu carries no load (nothing
         moves along y) and is there for noslip: that axis's zero diagonal is clamped to 1e-10 and
         MuJoCo's 2-D cone solver gives up when 1e-10 mu_y^2 mu_z^2 / m_bar < 1e-10, so with
         mu_y = mu it would do nothing at mu = 0.7. MuJoCo softens the z row by (mu_y / mu_z)^2,
         hence the option's impratio 1e-4 = 1e-6 x 10^2. slipmj rewrites [mu_y, mu_z] per
         simulation every step (mu_static while the bar is stuck, mu while it slides).
         solref 0.002 1: time constant 2 x timestep, the stiffest MuJoCo's refsafe accepts,
         critically damped (load_model(timestep=...) keeps 2 steps). solimp 0.99 0.99 0.001:
         constant impedance 0.99, a hard contact. -->
    <pair name="pad_left_bar" geom1="pad_left" geom2="bar" condim="3"
          friction="7 0.7 0.005 0.0001 0.0001" solref="0.002 1" solimp="0.99 0.99 0.001 0.5 2"/>
    <pair name="pad_right_bar" geom1="pad_right" geom2="bar" condim="3"
          friction="7 0.7 0.005 0.0001 0.0001" solref="0.002 1" solimp="0.99 0.99 0.001 0.5 2"/>
  </contact>

  <sensor>
    <jointpos name="slip" joint="bar_slide"/>
    <jointvel name="slip_vel" joint="bar_slide"/>
    <!-- Net force of each pad on the bar in the world frame: found, fx, fy, fz. |fx| is the
         measured normal force, fz the friction along the slip (acceleration stage: they describe
         the last step). -->
    <contact name="pad_left_force" geom1="pad_left" geom2="bar" data="found force" reduce="netforce"/>
    <contact name="pad_right_force" geom1="pad_right" geom2="bar" data="found force" reduce="netforce"/>
  </sensor>

  <keyframe>
    <!-- home: the bar at rest, squeezed with 20 N (10 N per pad; friction up to 0.7 x 20 = 14 N
         against the 9.81 N weight); finger qpos = the measured equilibrium penetration 8.4e-8 m
         of 10 N. -->
    <key name="home" qpos="8.4e-8 8.4e-8 0" qvel="0 0 0" act="20" ctrl="20"/>
  </keyframe>
</mujoco>
