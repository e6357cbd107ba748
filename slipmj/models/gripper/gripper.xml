<!-- Two-finger parallel gripper of slipmj (Prach et al., "Pareto-front analysis of a monotonic
     PI control law for slip suppression"). One force actuator squeezes both fingers through a
     fixed tendon; each pad is a 5 mm sphere that holds the bar by MuJoCo contact friction,
     through the explicit condim-3 pairs of scene.xml (README.md, "Contact friction").
     Lengths in m, masses in kg, forces in N, times in s. -->
<mujoco model="slip_gripper">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="slip_gripper">
      <!-- Finger slides: 0 = the pad sphere's apex touching the bar face (x = -+0.015). Travel -10..+14 mm:
           +14 mm stops the pads 1 mm short of each other if the bar leaves the grasp. -->
      <joint type="slide" range="-0.01 0.014" damping="0" armature="0"/>
      <site group="4" type="box" rgba="1 0.3 0.3 0.3"/>
      <default class="visual">
        <geom type="box" contype="0" conaffinity="0" group="2" density="0" rgba="0.25 0.25 0.28 1"/>
        <!-- What the cameras see of a pad: the 30 x 30 x 10 mm pad block (half-sizes 0.005 0.015
             0.015) around the contact sphere, whose apex is the block's inner face. -->
        <default class="pad_visual">
          <geom size="0.005 0.015 0.015" rgba="0.1 0.45 0.85 1"/>
        </default>
      </default>
      <default class="collision">
        <geom group="3"/>
        <default class="pad">
          <!-- A 5 mm sphere centred on the finger body (x = -+0.02), so its apex is at the bar face
               (x = -+0.015): one contact per pad. contype/conaffinity 0: the pads touch the bar
               only through the explicit pairs of scene.xml, which carry the contact's friction,
               solref and solimp; this geom only gives the shape. -->
          <geom type="sphere" size="0.005" contype="0" conaffinity="0" rgba="0.1 0.45 0.85 1"/>
        </default>
      </default>
    </default>
  </default>

  <worldbody>
    <!-- Palm 3.5 m above the floor: the bar below it may slip its usable 3.045 m and still hang
         0.4 m above the floor (scene.xml). -->
    <body name="palm" pos="0 0 3.5" childclass="slip_gripper">
      <geom class="visual" name="palm_visual" size="0.07 0.025 0.01" pos="0 0 0.045"/>
      <!-- Finger bodies at x = -+(0.015 bar half-thickness + 0.005 pad radius). -->
      <body name="finger_left" pos="-0.02 0 0">
        <joint name="finger_left_slide" axis="1 0 0"/>
        <!-- 50 g finger (slipmj's GripperSettings.finger_mass rewrites it). With the default
             contact solver the results do not depend on it (README, "Finger mass"). -->
        <inertial pos="0 0 0" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
        <geom class="pad" name="pad_left"/>
        <geom class="pad_visual" name="pad_left_visual"/>
        <geom class="visual" name="finger_left_visual" size="0.005 0.015 0.025" pos="-0.01 0 0.02"/>
        <site name="pad_left" pos="0.005 0 0" size="0.001 0.015 0.015"/>
      </body>
      <body name="finger_right" pos="0.02 0 0">
        <joint name="finger_right_slide" axis="-1 0 0"/>
        <inertial pos="0 0 0" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
        <geom class="pad" name="pad_right"/>
        <geom class="pad_visual" name="pad_right_visual"/>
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
