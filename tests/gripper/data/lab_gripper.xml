<mujoco model="lab gripper">
  <compiler autolimits="true"/>
  <default>
    <default class="pad">
      <geom type="box" size="0.01 0.005 0.01" contype="0" conaffinity="1" condim="4"
            friction="0.7 0.004 0.0001" solref="0.002 1" solimp="0.99 0.99 0.001 0.5 2"/>
    </default>
  </default>
  <worldbody>
    <body name="palm" pos="0 0 0.3">
      <body name="f1" pos="0 -0.035 0">
        <joint name="f1_slide" type="slide" axis="0 1 0" range="-0.01 0.02"/>
        <inertial pos="0 0 0" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
        <geom class="pad" name="f1_pad"/>
      </body>
      <body name="f2" pos="0 0.035 0">
        <joint name="f2_slide" type="slide" axis="0 -1 0" range="-0.01 0.02"/>
        <inertial pos="0 0 0" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
        <geom class="pad" name="f2_pad"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <general name="f1_force" joint="f1_slide" dyntype="filterexact" dynprm="0" gainprm="1"
             biasprm="0 0 0" actearly="true" ctrlrange="0 2500"/>
    <general name="f2_force" joint="f2_slide" dyntype="filterexact" dynprm="0" gainprm="1"
             biasprm="0 0 0" actearly="true" ctrlrange="0 2500"/>
  </actuator>
</mujoco>
