<!-- Scene: the gripper holding a long bar that slips down through the pads.
     The bar is the paper's body (m = 1 kg); its length bounds the slip, as the paper's
     "body length" bounds TSD (its Fig. 15). -->
<mujoco model="slip_gripper scene">
  <include file="gripper.xml"/>

  <!-- timestep 1e-4 s: Euler's position update makes the slip a right Riemann sum of the
       velocity, biased by -v0 dt / 2 = -0.05 mm, 0.6 % of the grid's smallest TSD (8.3 mm).
       cone/impratio only matter for frictional contacts, which this scene has none of; they are
       set to MuJoCo's recommended values for anyone who adds some.
       noslip_iterations 3: the friction rows are solved again without softness, so a held bar
       does not creep (measured 0.0098 mm/s without noslip, 0.0 with it). -->
  <option timestep="1e-4" integrator="Euler" cone="elliptic" impratio="10" noslip_iterations="3"/>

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
    <camera name="side" pos="0 -1.2 3.6" xyaxes="1 0 0 0 0.08 1" fovy="45"/>
    <camera name="front" pos="1.2 0 3.6" xyaxes="0 1 0 -0.08 0 1" fovy="45"/>
    <!-- closeup: the pads and the bar between them fill the frame (about 12 x 9 cm at 4:3, from
         0.22 m, slightly in front and above); it aims at the palm's origin, the pads' centre.
         Snapshots draw MuJoCo's contact points and forces in it (slipmj/gripper/render.py). -->
    <camera name="closeup" mode="targetbody" target="palm" pos="0.07 -0.2 3.55" fovy="24"/>
    <!-- Bar 30 x 40 mm, 3.1 m long (half-sizes 0.015 0.02 1.55). Centre at z = 5.0 = 3.5 (palm)
         - 0.05 + 1.55: the bar's bottom end hangs 5 cm below the pads' centres, its top end
         3.035 m above the pads' upper edges (the usable slip). -->
    <body name="bar" pos="0 0 5.0">
      <!-- Axis 0 0 -1: qpos = slip distance, qvel = slip velocity, positive along gravity.
           frictionloss: the Coulomb friction limit mu_eff f_n (N), set by slipmj every step; the
           file's 20 N (mu_st 1 x 20 N, the home squeeze) holds the bar in the viewer.
           solreffriction 0.0002 1 (2 x timestep): slip decays within ~1 ms once friction can
           hold the bar, so the stop is sharp. solimpfriction 0.99: hard friction. -->
      <joint name="bar_slide" type="slide" axis="0 0 -1" frictionloss="20"
             solreffriction="0.0002 1" solimpfriction="0.99 0.99 0.001 0.5 2"/>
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

  <sensor>
    <jointpos name="slip" joint="bar_slide"/>
    <jointvel name="slip_vel" joint="bar_slide"/>
    <!-- Net force of each pad on the bar in the world frame: found, fx, fy, fz. |fx| is the
         measured normal force (acceleration stage: it describes the last step). -->
    <contact name="pad_left_force" geom1="pad_left" geom2="bar" data="found force" reduce="netforce"/>
    <contact name="pad_right_force" geom1="pad_right" geom2="bar" data="found force" reduce="netforce"/>
  </sensor>

  <keyframe>
    <!-- home: the bar at rest, squeezed with 20 N (10 N per pad); finger qpos = the measured
         equilibrium penetration 2.1e-8 m of 10 N. -->
    <key name="home" qpos="2.1e-8 2.1e-8 0" qvel="0 0 0" act="20" ctrl="20"/>
  </keyframe>
</mujoco>
