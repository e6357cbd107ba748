<!-- Four-bar gripper of slipmj, written in MuJoCo Menagerie's layout (README.md derives every
     number). Each finger is a parallelogram: a driver link and a follower link hinged on the
     base carry a coupler, the loop closed by a connect equality constraint; the pad sits on
     a fingertip fixed to the coupler. A fixed
     tendon splits one position servo over the two drivers, which an equality constraint
     keeps equal; a spring on each follower preloads the grasp. The fingers point along +z
     from the base (the approach axis), close along y and turn about x.
     Lengths in m, masses in kg, forces in N, torques in N m, angles in rad, times in s. -->
<mujoco model="slipmj four-bar gripper">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="fourbar">
      <joint type="hinge" axis="1 0 0" damping="0" armature="0"/>
      <general dyntype="none" biastype="affine"/>
      <!-- The driver turns -0.5..0.5 rad: 0 = links along +z, the pads 30 mm apart; -0.5 =
           78 mm apart; 0.5 = 18 mm past each other's faces (they meet at 0.30). -->
      <default class="driver">
        <joint range="-0.5 0.5"/>
      </default>
      <!-- The follower carries the preload spring: 0.06 N m/rad towards 1 rad, past the
           driver's range, so it always pushes the finger closed (0.06 N m at 0 rad). -->
      <default class="follower">
        <joint range="-0.6 0.6" stiffness="0.06" springref="1.0"/>
      </default>
      <default class="coupler">
        <joint range="-0.6 0.6"/>
      </default>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="0" rgba="0.25 0.25 0.28 1"/>
      </default>
      <default class="collision">
        <geom group="3" density="0"/>
        <!-- The pad: a rubber capsule along x, the hinges' axis (radius 5 mm, 30 mm long:
             half-length 10 mm + r). It touches a flat face along a line parallel to the
             hinges, so a small turn of the coupler (the connect constraints give a little
             under load) does not lift it onto one edge, as a flat block would be. -->
        <default class="pad">
          <geom type="capsule" size="0.005 0.01" zaxis="1 0 0" friction="0.7 0.004 0.0001"
                condim="4" solref="0.002 1" solimp="0.99 0.99 0.001" rgba="0.15 0.15 0.15 1"/>
        </default>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="base" childclass="fourbar">
      <inertial pos="0 0 0.01" mass="0.4" diaginertia="1.6e-4 1.6e-4 3e-4"/>
      <geom class="visual" name="base_visual" type="box" size="0.035 0.07 0.01" pos="0 0 0.01" rgba="0.6 0.6 0.62 1"/>
      <geom class="collision" name="base_collision" type="box" size="0.035 0.07 0.01" pos="0 0 0.01"/>

      <!-- Right finger (+y). Driver hinge at y = 30 mm, follower hinge 15 mm outside it, both
           20 mm above the base's origin; links 50 mm long. A positive angle turns a link
           from +z towards -y: the finger closes. -->
      <body name="right_driver" pos="0 0.03 0.02">
        <joint name="right_driver_joint" class="driver"/>
        <!-- 10 g link, 50 mm: I = m L^2 / 12 about its middle. -->
        <inertial pos="0 0 0.025" mass="0.01" diaginertia="2.1e-6 2.1e-6 1e-7"/>
        <geom class="visual" name="right_driver_visual" type="capsule" fromto="0 0 0 0 0 0.05" size="0.003"/>
        <geom class="collision" name="right_driver_collision" type="capsule" fromto="0 0 0.005 0 0 0.045" size="0.003"/>
        <!-- The coupler, hinged on the driver's end: it stays parallel to the base (its
             angle is minus the driver's), its far end (y = +15 mm) joined to the follower's
             end by the connect constraint below. -->
        <body name="right_coupler" pos="0 0 0.05">
          <joint name="right_coupler_joint" class="coupler"/>
          <inertial pos="0 0.004 0.012" mass="0.015" diaginertia="1.5e-6 1.5e-6 6e-7"/>
          <geom class="visual" name="right_coupler_bar" type="box" size="0.008 0.01 0.003" pos="0 0.006 0"/>
          <geom class="visual" name="right_coupler_visual" type="box" size="0.008 0.003 0.015" pos="0 0.004 0.015"/>
          <geom class="collision" name="right_coupler_collision" type="box" size="0.008 0.003 0.012" pos="0 0.004 0.015"/>
          <!-- The fingertip, fixed 30 mm beyond the coupler's hinge: its pad's inner side is
               15 mm inside that point (the capsule's axis 10 mm), 15 mm from the middle when
               the links stand along +z.
               (It is not on a hinge of its own: an adaptive tip on a centring spring rocked
               on its four corner contacts, README.md.) -->
          <body name="right_tip" pos="0 0 0.03">
            <inertial pos="0 0 0" mass="0.01" diaginertia="7e-7 7e-7 3e-7"/>
            <geom class="pad" name="right_pad" pos="0 -0.010 0"/>
          </body>
        </body>
      </body>
      <body name="right_follower" pos="0 0.045 0.02">
        <joint name="right_follower_joint" class="follower"/>
        <inertial pos="0 0 0.025" mass="0.01" diaginertia="2.1e-6 2.1e-6 1e-7"/>
        <geom class="visual" name="right_follower_visual" type="capsule" fromto="0 0 0 0 0 0.05" size="0.003"/>
      </body>

      <!-- Left finger (-y): the mirror image, its hinges turning about -x. -->
      <body name="left_driver" pos="0 -0.03 0.02">
        <joint name="left_driver_joint" class="driver" axis="-1 0 0"/>
        <inertial pos="0 0 0.025" mass="0.01" diaginertia="2.1e-6 2.1e-6 1e-7"/>
        <geom class="visual" name="left_driver_visual" type="capsule" fromto="0 0 0 0 0 0.05" size="0.003"/>
        <geom class="collision" name="left_driver_collision" type="capsule" fromto="0 0 0.005 0 0 0.045" size="0.003"/>
        <body name="left_coupler" pos="0 0 0.05">
          <joint name="left_coupler_joint" class="coupler" axis="-1 0 0"/>
          <inertial pos="0 -0.004 0.012" mass="0.015" diaginertia="1.5e-6 1.5e-6 6e-7"/>
          <geom class="visual" name="left_coupler_bar" type="box" size="0.008 0.01 0.003" pos="0 -0.006 0"/>
          <geom class="visual" name="left_coupler_visual" type="box" size="0.008 0.003 0.015" pos="0 -0.004 0.015"/>
          <geom class="collision" name="left_coupler_collision" type="box" size="0.008 0.003 0.012" pos="0 -0.004 0.015"/>
          <body name="left_tip" pos="0 0 0.03">
            <inertial pos="0 0 0" mass="0.01" diaginertia="7e-7 7e-7 3e-7"/>
            <geom class="pad" name="left_pad" pos="0 0.010 0"/>
          </body>
        </body>
      </body>
      <body name="left_follower" pos="0 -0.045 0.02">
        <joint name="left_follower_joint" class="follower" axis="-1 0 0"/>
        <inertial pos="0 0 0.025" mass="0.01" diaginertia="2.1e-6 2.1e-6 1e-7"/>
        <geom class="visual" name="left_follower_visual" type="capsule" fromto="0 0 0 0 0 0.05" size="0.003"/>
      </body>
    </body>
  </worldbody>

  <contact>
    <exclude body1="base" body2="right_driver"/>
    <exclude body1="base" body2="left_driver"/>
    <exclude body1="right_driver" body2="right_coupler"/>
    <exclude body1="left_driver" body2="left_coupler"/>
  </contact>

  <tendon>
    <!-- The drivers' mean angle (rad): a tendon force F (N m) puts F / 2 on each driver. -->
    <fixed name="split">
      <joint joint="right_driver_joint" coef="0.5"/>
      <joint joint="left_driver_joint" coef="0.5"/>
    </fixed>
  </tendon>

  <equality>
    <!-- The parallelograms: each follower's end pinned to its coupler's far end. A pin of a
         real linkage is far stiffer than the rubber pad, and so must these be: MuJoCo's
         soft constraint gives at rest r = a_u (1 - d) timeconst^2 (modeling.rst, "Solver
         parameters"), and on these 10-25 g links a_u is large. With the impedance d = 0.99
         of the pads the pins let a pad give 6.3 um per N of its force, 14 times its
         contact's 0.46 um/N: when the command falls fast (PI K_P = 100, 100 N to 45 N in
         15 ms) the linkage's stored deflection unwinds, the pads leave the object for one
         step and slam back (the pads' force read 102.5 N against 100 N, at every step size:
         slipmj scales the pads' timeconst with the step). d = 0.999 makes that 0.63 um/N
         (no pad leaves, 0.993 already holds); timeconst 2 ms is refsafe's least at the 1 ms
         step, so the impedance is the knob (README.md, "The linkage's pins"). -->
    <connect body1="right_follower" body2="right_coupler" anchor="0 0 0.05" solref="0.002 1"
             solimp="0.999 0.999 0.001"/>
    <connect body1="left_follower" body2="left_coupler" anchor="0 0 0.05" solref="0.002 1"
             solimp="0.999 0.999 0.001"/>
    <!-- Both drivers turn together (the gear train). -->
    <joint joint1="right_driver_joint" joint2="left_driver_joint" solref="0.002 1"
           solimp="0.99 0.99 0.001"/>
  </equality>

  <actuator>
    <!-- A position servo on the drivers' mean angle: torque = gain ctrl + bias0 - kp angle -
         kv rate, kp = 30 N m/rad, kv = 0.1 N m s/rad; ctrl 0..255 spans the targets
         -0.5..0.5 rad, so gain = 30 x 1 / 255 = 0.117647 and bias0 = -0.5 x 30 = -15.
         forcerange -8..8 N m. -->
    <general class="fourbar" name="fingers" tendon="split" ctrlrange="0 255"
             gainprm="0.117647 0 0" biasprm="-15 -30 -0.1" forcerange="-8 8"/>
  </actuator>
</mujoco>
