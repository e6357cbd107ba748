<!-- Parallel gripper of slipmj, written in MuJoCo Menagerie's layout (README.md derives every
     number): a palm, two fingers on slide joints coupled by a fixed tendon and an equality
     constraint, one position servo on the tendon, three pad boxes per finger. The
     fingers point along +z from the palm (the approach axis) and close along y.
     Lengths in m, masses in kg, forces in N, times in s. -->
<mujoco model="slipmj parallel gripper">
  <compiler angle="radian" meshdir="assets" autolimits="true"/>

  <default>
    <default class="parallel">
      <joint damping="0.5" armature="0"/>
      <general dyntype="none" biastype="affine"/>
      <!-- Each finger slides along its own +y: qpos = how far it is open (0: the pad faces
           meet at the middle), 0..40 mm, so the hand opens 0..80 mm. -->
      <default class="finger">
        <joint type="slide" axis="0 1 0" range="0 0.04"/>
      </default>
      <default class="visual">
        <geom type="mesh" contype="0" conaffinity="0" group="2" density="0"
              rgba="0.85 0.86 0.88 1"/>
        <default class="finger_visual">
          <geom type="box" rgba="0.3 0.3 0.32 1"/>
        </default>
      </default>
      <default class="collision">
        <geom type="box" group="3" density="0"/>
        <!-- A pad: a 16 x 4 x 8 mm rubber block (half-sizes 8 x 2 x 4 mm) whose inner face is
             the finger's origin plane (y = 0 in the finger frame); three per finger along the
             approach axis. Friction, condim, solref and solimp are written by slipmj per run
             (its contact recipe); the values here are a plain rubber pad's. -->
        <default class="pad">
          <geom size="0.008 0.002 0.004" friction="0.7 0.004 0.0001" condim="4"
                solref="0.002 1" solimp="0.99 0.99 0.001" rgba="0.15 0.15 0.15 1"/>
        </default>
      </default>
    </default>
  </default>

  <asset>
    <mesh name="palm" file="palm.obj"/>
  </asset>

  <worldbody>
    <body name="hand" childclass="parallel">
      <inertial pos="0 0 0.015" mass="0.5" diaginertia="1.1e-4 3.0e-4 3.3e-4"/>
      <geom class="visual" name="palm_visual" mesh="palm"/>
      <geom class="collision" name="palm_collision" size="0.04 0.02 0.015" pos="0 0 0.015"/>
      <!-- Left finger at +y: 20 g, 16 x 10 x 60 mm (its inertia m (b^2 + c^2) / 12). -->
      <body name="left_finger" pos="0 0 0.03">
        <inertial pos="0 0.008 0.03" mass="0.02" diaginertia="6.2e-6 6.4e-6 6.0e-7"/>
        <joint name="left_slide" class="finger"/>
        <geom class="finger_visual" name="left_finger_visual" size="0.008 0.005 0.03" pos="0 0.008 0.03"/>
        <!-- The finger's own collision box sits 3 mm behind the pad faces: it never touches
             an object the pads hold (slipmj watches it all the same). -->
        <geom class="collision" name="left_finger_collision" size="0.008 0.005 0.03" pos="0 0.008 0.03"/>
        <geom class="pad" name="left_pad_1" pos="0 0.002 0.040"/>
        <geom class="pad" name="left_pad_2" pos="0 0.002 0.050"/>
        <geom class="pad" name="left_pad_3" pos="0 0.002 0.060"/>
      </body>
      <!-- Right finger: the left one turned half a turn about z. -->
      <body name="right_finger" pos="0 0 0.03" quat="0 0 0 1">
        <inertial pos="0 0.008 0.03" mass="0.02" diaginertia="6.2e-6 6.4e-6 6.0e-7"/>
        <joint name="right_slide" class="finger"/>
        <geom class="finger_visual" name="right_finger_visual" size="0.008 0.005 0.03" pos="0 0.008 0.03"/>
        <geom class="collision" name="right_finger_collision" size="0.008 0.005 0.03" pos="0 0.008 0.03"/>
        <geom class="pad" name="right_pad_1" pos="0 0.002 0.040"/>
        <geom class="pad" name="right_pad_2" pos="0 0.002 0.050"/>
        <geom class="pad" name="right_pad_3" pos="0 0.002 0.060"/>
      </body>
    </body>
  </worldbody>

  <contact>
    <exclude body1="hand" body2="left_finger"/>
    <exclude body1="hand" body2="right_finger"/>
  </contact>

  <tendon>
    <!-- The mean opening of the two fingers (m): a tendon force F puts F / 2 on each slide. -->
    <fixed name="split">
      <joint joint="left_slide" coef="0.5"/>
      <joint joint="right_slide" coef="0.5"/>
    </fixed>
  </tendon>

  <equality>
    <!-- Both fingers open by the same amount (the hand's rack). -->
    <joint joint1="left_slide" joint2="right_slide" solref="0.002 1" solimp="0.99 0.99 0.001"/>
  </equality>

  <actuator>
    <!-- A position servo on the mean opening: force = gain ctrl - kp length - kv velocity,
         kp = 8000 N/m, kv = 4 N s/m; ctrl 0..255 spans the targets 0..0.04 m, so
         gain = 8000 x 0.04 / 255 = 1.254902. forcerange -200..200 N. Closing is a negative
         tendon force; by its target alone it squeezes at most kp x opening (160 N at 20 mm). -->
    <general class="parallel" name="fingers" tendon="split" ctrlrange="0 255"
             gainprm="1.254902 0 0" biasprm="0 -8000 -4" forcerange="-200 200"/>
  </actuator>
</mujoco>
