<!-- Two-finger parallel gripper of slipmj (Prach et al., "Pareto-front analysis of a monotonic
     PI control law for slip suppression"). One force actuator squeezes both fingers through a
     fixed tendon; the pads are frictionless (condim 1) because slipmj applies Coulomb friction
     through the bar joint's frictionloss (README.md, "Why friction is not contact friction").
     Lengths in m, masses in kg, forces in N, times in s. -->
<mujoco model="slip_gripper">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="slip_gripper">
      <!-- Finger slides: 0 = pad face touching the bar face (x = -+0.015). Travel -10..+14 mm:
           +14 mm stops the pads 1 mm short of each other if the bar leaves the grasp. -->
      <joint type="slide" range="-0.01 0.014" damping="0" armature="0"/>
      <site group="4" type="box" rgba="1 0.3 0.3 0.3"/>
      <default class="visual">
        <geom type="box" contype="0" conaffinity="0" group="2" density="0" rgba="0.25 0.25 0.28 1"/>
      </default>
      <default class="collision">
        <geom group="3"/>
        <default class="pad">
          <!-- 30 x 30 mm pad face, 10 mm thick: size = half-lengths 0.005 0.015 0.015.
               condim 1: normal force only (friction acts on the bar joint).
               solref 0.0002 1: time constant 2e-4 s = 2 x timestep (the stiffest that refsafe
               accepts), critically damped; slipmj.mujoco_model.load_model rescales it with dt.
               solimp 0.99 0.99 0.001: constant impedance 0.99, a hard contact; the equilibrium
               penetration is 2.1e-9 m per N of pad force (measured). priority 1: the pad's
               parameters win over the bar's. -->
          <geom type="box" size="0.005 0.015 0.015" condim="1" priority="1" friction="0 0 0"
                solref="0.0002 1" solimp="0.99 0.99 0.001 0.5 2" margin="0" gap="0"
                rgba="0.1 0.45 0.85 1"/>
        </default>
      </default>
    </default>
  </default>

  <worldbody>
    <!-- Palm 3.5 m above the floor: the bar below it may slip its usable 3.035 m and still hang
         0.4 m above the floor (scene.xml). -->
    <body name="palm" pos="0 0 3.5" childclass="slip_gripper">
      <geom class="visual" name="palm_visual" size="0.07 0.025 0.01" pos="0 0 0.045"/>
      <!-- Finger bodies at x = -+(0.015 bar half-thickness + 0.005 pad half-thickness). -->
      <body name="finger_left" pos="-0.02 0 0">
        <joint name="finger_left_slide" axis="1 0 0"/>
        <!-- 50 g finger: light, so the contact force follows the actuator within a few steps
             (measured contact/command max differ by < 1e-4 relative, README). -->
        <inertial pos="0 0 0" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
        <geom class="pad" name="pad_left"/>
        <geom class="visual" name="finger_left_visual" size="0.005 0.015 0.025" pos="-0.01 0 0.02"/>
        <site name="pad_left" pos="0.005 0 0" size="0.001 0.015 0.015"/>
      </body>
      <body name="finger_right" pos="0.02 0 0">
        <joint name="finger_right_slide" axis="-1 0 0"/>
        <inertial pos="0 0 0" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
        <geom class="pad" name="pad_right"/>
        <geom class="visual" name="finger_right_visual" size="0.005 0.015 0.025" pos="0.01 0 0.02"/>
        <site name="pad_right" pos="-0.005 0 0" size="0.001 0.015 0.015"/>
      </body>
    </body>
  </worldbody>

  <tendon>
    <!-- Both joint axes point inwards. coef 0.5: a tendon force f_n puts f_n/2 on each finger,
         so the two pad normal forces sum to f_n, the paper's normal force. -->
    <fixed name="grip">
      <joint joint="finger_left_slide" coef="0.5"/>
      <joint joint="finger_right_slide" coef="0.5"/>
    </fixed>
  </tendon>

  <actuator>
    <!-- ctrl = requested total normal force u (N); gain 1, no bias.
         dyntype filterexact, dynprm = T_act: the unity-gain lag T f_n' = u - f_n, integrated
         exactly over a step; slipmj sets dynprm per simulation (0 = no lag: MuJoCo clamps the
         time constant to 1e-15 s, so f_n = u). actearly: the force of a step uses the activation
         at its end, so with T = 0 the force applied during a step is the ctrl set before it.
         ctrlrange 0..5000 N: the gripper only pushes; 5000 N is far above the paper's forces. -->
    <general name="grip" tendon="grip" dyntype="filterexact" dynprm="0" gainprm="1" biasprm="0 0 0"
             actearly="true" ctrlrange="0 5000"/>
  </actuator>

  <sensor>
    <actuatorfrc name="grip_force" actuator="grip"/>
  </sensor>
</mujoco>
