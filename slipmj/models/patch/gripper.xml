<!-- Patch gripper of slipmj (rungs L2 and L3 of the realism ladder, docs/ladder-physics.md):
     two sliding fingers squeezed by one tendon actuator, as the bar gripper, but each finger
     ends in a flat 30 x 30 mm pad that touches the held box at FOUR points, the centroids of
     the pad face's quadrants (+-7.5 mm), so the pad's contact is a patch: it carries a torque
     about its normal from the spread of its points, not only from torsional friction.
     A MuJoCo tactile sensor (2 x 2 taxels, at the same four points) on each pad reads the
     penetration depth and the tangential sliding speeds. README.md says why each number.
     Lengths in m, masses in kg, forces in N, times in s. -->
<mujoco model="slip_patch_gripper">
  <compiler angle="radian" autolimits="true"/>

  <asset>
    <!-- 2 x 2 taxels at (x, y) = (+-7.5, +-7.5) mm in the plate's x-y plane (its normal is
         its z axis): the builtin plate of resolution 2 2 at scale 0.015. -->
    <mesh name="taxels" builtin="plate" params="2 2" scale="0.015 0.015 0.001"/>
  </asset>

  <default>
    <default class="slip_patch">
      <!-- Finger slides along x, axes inwards: 0 = the contact spheres' apexes on the box face.
           Travel -10..+14 mm. -->
      <joint type="slide" range="-0.01 0.014" damping="0" armature="0"/>
      <default class="patch_visual">
        <geom type="box" contype="0" conaffinity="0" group="2" density="0" rgba="0.25 0.25 0.28 1"/>
      </default>
      <default class="patch_point">
        <!-- One of a pad's four contact points: a 2 mm sphere whose apex lies on the pad's face.
             contype 0, conaffinity 1: it collides with the box (contype 1), not with the other
             pad. condim 4 with torsion 0.004 m (slip FACTS: 0 is clamped to 1e-5 and leaves
             friction 1.7 % low; 3e-3 or more is right). solref 0.002 1 (slipmj sets 2 steps),
             solimp 0.99 0.99 0.001: the free-box recipe. slipmj gives the pads a priority
             above the box, so these are the contact's. -->
        <geom type="sphere" size="0.002" contype="0" conaffinity="1" condim="4"
              friction="0.7 0.004 0.0001" solref="0.002 1" solimp="0.99 0.99 0.001 0.5 2"
              group="3" rgba="0.1 0.45 0.85 1"/>
      </default>
      <default class="patch_taxels">
        <!-- The tactile sensor's surface: non-colliding (the sensor is activated by the
             contacts of any geom of its body). MuJoCo's two speed channels are |v . y| and
             |v . z| of this geom's frame as written here, and the plate's normal is its z:
             so only y can carry a tangential speed, and y lies along the slip (world z),
             z into the box (slip FACTS; slipmj checks it, scene.yaml tactile). The compiler
             puts the plate 1 mm behind the geom's origin (the mesh's own frame), so the
             origin is 1 mm inside the box face and the taxels lie on it. -->
        <geom type="mesh" mesh="taxels" contype="0" conaffinity="0" group="4" density="0"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="palm" pos="0 0 0" childclass="slip_patch">
      <geom class="patch_visual" name="palm_visual" size="0.07 0.025 0.01" pos="0 0 0.045"/>
      <!-- Left finger: the carriage the actuator drives (joint finger_left_slide), and the pad
           body it carries. Rigid (the default) the pad is welded to the carriage; with
           GripperSettings.finger_stiffness slipmj adds a slide joint of that stiffness between
           them (slipmj/gripper/compliance.py). Carriage 50 g, pad 50 g (finger_mass rewrites
           the pad's; with the noslip solver the results do not depend on it). -->
      <body name="carriage_left" pos="-0.017 0 0">
        <joint name="finger_left_slide" axis="1 0 0"/>
        <inertial pos="0 0 0" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
        <geom class="patch_visual" name="carriage_left_visual" size="0.005 0.015 0.025"
              pos="-0.012 0 0.02"/>
        <body name="pad_left" pos="0 0 0">
          <inertial pos="0 0 0" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
          <geom class="patch_visual" name="pad_left_block" size="0.005 0.015 0.015"
                pos="-0.003 0 0" rgba="0.1 0.45 0.85 1"/>
          <!-- sphere centres at x = -0.017, apexes at the box face x = -0.015 -->
          <geom class="patch_point" name="pad_left_pp" pos="0 0.0075 0.0075"/>
          <geom class="patch_point" name="pad_left_pm" pos="0 0.0075 -0.0075"/>
          <geom class="patch_point" name="pad_left_mp" pos="0 -0.0075 0.0075"/>
          <geom class="patch_point" name="pad_left_mm" pos="0 -0.0075 -0.0075"/>
          <geom class="patch_taxels" name="pad_left_taxels" pos="0.003 0 0" xyaxes="0 1 0 0 0 1"/>
        </body>
      </body>
      <body name="carriage_right" pos="0.017 0 0">
        <joint name="finger_right_slide" axis="-1 0 0"/>
        <inertial pos="0 0 0" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
        <geom class="patch_visual" name="carriage_right_visual" size="0.005 0.015 0.025"
              pos="0.012 0 0.02"/>
        <body name="pad_right" pos="0 0 0">
          <inertial pos="0 0 0" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
          <geom class="patch_visual" name="pad_right_block" size="0.005 0.015 0.015"
                pos="0.003 0 0" rgba="0.1 0.45 0.85 1"/>
          <geom class="patch_point" name="pad_right_pp" pos="0 0.0075 0.0075"/>
          <geom class="patch_point" name="pad_right_pm" pos="0 0.0075 -0.0075"/>
          <geom class="patch_point" name="pad_right_mp" pos="0 -0.0075 0.0075"/>
          <geom class="patch_point" name="pad_right_mm" pos="0 -0.0075 -0.0075"/>
          <geom class="patch_taxels" name="pad_right_taxels" pos="-0.003 0 0"
                xyaxes="0 -1 0 0 0 1"/>
        </body>
      </body>
    </body>
  </worldbody>

  <tendon>
    <!-- coef 0.5 per finger: a tendon force f_n puts f_n / 2 on each carriage, so the pads'
         normal forces sum to f_n, the paper's normal force (as the bar gripper). -->
    <fixed name="grip">
      <joint joint="finger_left_slide" coef="0.5"/>
      <joint joint="finger_right_slide" coef="0.5"/>
    </fixed>
  </tendon>

  <actuator>
    <!-- As the bar gripper's: ctrl = requested total normal force (N), filterexact lag
         (dynprm written per simulation), actearly, ctrlrange 0..5000 N. -->
    <general name="grip" tendon="grip" dyntype="filterexact" dynprm="0" gainprm="1" biasprm="0 0 0"
             actearly="true" ctrlrange="0 5000"/>
  </actuator>

  <sensor>
    <tactile name="pad_left_tactile" geom="pad_left_taxels" mesh="taxels"/>
    <tactile name="pad_right_tactile" geom="pad_right_taxels" mesh="taxels"/>
  </sensor>
</mujoco>
