<!-- Two-jaw gripper of slipmj: a second gripper with other kinematics and other names than
     models/gripper. Two jaws on hinge joints, each driven by its own force actuator (a motor
     on its hinge), close along world z on a free box that slips along world x (scene.xml).
     Each pad is a capsule lying along x, the hinges' axis: its contacts with the box face all
     sit at the same lever arm from the hinge, so the pad's normal force is the actuator's
     torque / lever exactly, and the friction along the slip loads no hinge.
     Lengths in m, masses in kg, forces in N, times in s. -->
<mujoco model="slip_jaws">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="slip_jaws">
      <!-- Hinges about world x. Angle 0: the pad touching the box face; positive closes. -->
      <joint type="hinge" range="-0.1 0.15" damping="0" armature="0"/>
      <default class="jaw_visual">
        <geom type="box" contype="0" conaffinity="0" group="2" density="0" rgba="0.3 0.3 0.32 1"/>
      </default>
      <default class="jaw_pad">
        <!-- Capsule r = 5 mm, 30 mm long (half-length 10 mm + r), along x (zaxis 1 0 0). It
             collides with the box (contype 0, conaffinity 1: box contype 1 & conaffinity 1), not
             with the other pad. condim 4, torsion 0.004 m: the free box must not spin about the
             pad normal (slip/FACTS: 0 or 1e-5 leaves friction 1.7 % low, 3e-3 or more is right).
             solref 0.002 1 (2 steps, critically damped) and solimp 0.99 0.99 0.001, as the bar's
             pairs. slipmj gives the pads a priority above the box, so these are the contact's. -->
        <geom type="capsule" size="0.005 0.01" zaxis="1 0 0" contype="0" conaffinity="1"
              condim="4" friction="0.7 0.004 0.0001" solref="0.002 1"
              solimp="0.99 0.99 0.001 0.5 2" rgba="0.85 0.35 0.2 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="base" pos="0 0 0" childclass="slip_jaws">
      <geom class="jaw_visual" name="base_visual" size="0.03 0.01 0.05" pos="0 -0.11 0"/>
      <!-- Upper jaw: hinge at (0, -0.1, 0.02), axis -x, so a positive angle swings the pad at
           (0, 0, 0.02) down onto the box's upper face (z = 0.015). Lever 0.1 m. -->
      <body name="jaw_upper" pos="0 -0.1 0.02">
        <joint name="jaw_upper_hinge" axis="-1 0 0"/>
        <!-- 50 g at the pad: effective mass at the pad I / r^2 = (1e-5 + 0.05 0.1^2) / 0.1^2
             = 51 g, as the bar gripper's 50 g fingers. -->
        <inertial pos="0 0.1 0" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
        <geom class="jaw_pad" name="jaw_upper_pad" pos="0 0.1 0"/>
        <geom class="jaw_visual" name="jaw_upper_arm" size="0.004 0.05 0.004" pos="0 0.05 0.006"/>
      </body>
      <!-- Lower jaw: the mirror image, axis +x. -->
      <body name="jaw_lower" pos="0 -0.1 -0.02">
        <joint name="jaw_lower_hinge" axis="1 0 0"/>
        <inertial pos="0 0.1 0" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
        <geom class="jaw_pad" name="jaw_lower_pad" pos="0 0.1 0"/>
        <geom class="jaw_visual" name="jaw_lower_arm" size="0.004 0.05 0.004" pos="0 0.05 -0.006"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- One force actuator per jaw. ctrl = that jaw's pad normal force (N): gear 0.1 m = the
         lever, so the hinge torque 0.1 ctrl presses the pad with ctrl newtons. slipmj gives each
         half of the total normal force (scene.yaml, grip shares 0.5). filterexact / dynprm /
         actearly as the bar gripper's: the unity-gain lag T f' = u - f, T set per simulation.
         ctrlrange 0..2500 N per jaw: 5000 N in total. -->
    <general name="jaw_upper_motor" joint="jaw_upper_hinge" gear="0.1" dyntype="filterexact"
             dynprm="0" gainprm="1" biasprm="0 0 0" actearly="true" ctrlrange="0 2500"/>
    <general name="jaw_lower_motor" joint="jaw_lower_hinge" gear="0.1" dyntype="filterexact"
             dynprm="0" gainprm="1" biasprm="0 0 0" actearly="true" ctrlrange="0 2500"/>
  </actuator>
</mujoco>
