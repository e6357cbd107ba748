<!-- Scene: the patch gripper holding a free 100 mm block that slips along world -z (the
     realism ladder's real-object rungs; README.md, "The block", says how the numbers were
     chosen). -->
<mujoco model="slip_patch block">
  <include file="gripper.xml"/>

  <!-- The free-box recipe (as scene.xml): elliptic cone; impratio 1e-6 while the block
       slides, noslip solved to the tolerance 1e-14 with at most 300 sweeps a step (its
       creeping runs need them, README.md) and 20,000 on the steps that may stop it (slipmj
       writes that cap per simulation, block.yaml); while it is stuck slipmj raises impratio
       to 1e4 per simulation (impratio_stuck). -->
  <option timestep="1e-3" integrator="Euler" cone="elliptic" impratio="1e-6"
          noslip_iterations="300" noslip_tolerance="1e-14" gravity="0 0 -9.81"/>

  <visual>
    <global offwidth="1280" offheight="960" azimuth="120" elevation="-15"/>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.6 0.6 0.6"/>
  </visual>

  <asset>
    <material name="block" rgba="0.85 0.6 0.3 1"/>
  </asset>

  <worldbody>
    <light name="key" pos="0.5 -2 2" dir="-0.2 1 -1" directional="true"/>
    <camera name="side" pos="0 -0.35 -0.02" xyaxes="1 0 0 0 0.1 1" fovy="40"/>
    <camera name="closeup" mode="targetbody" target="palm" pos="0.12 -0.12 0.05" fovy="30"/>
    <!-- The held block, 30 mm (along the pads' normal, x) x 40 mm (y) x 100 mm (along the
         slip, z), 1 kg (the paper's mass; 8.3 g/cm^3, a brass block), free, gripped at
         its middle: its centre of mass is at the pads' centre. The body frame sits there
         too, so the freejoint's linear velocity is that of the block's material point at
         the pads (the slip). The top face is 50 mm above the pads' centre: the usable
         slip is 0.05 - 0.0095 = 0.0405 m (slipmj computes it: the top face reaches the
         tops of the pads' upper contact spheres). -->
    <body name="block" pos="0 0 0">
      <freejoint name="block_free"/>
      <!-- I = m / 12 (b^2 + c^2) of a uniform 0.03 x 0.04 x 0.1 m box of 1 kg (slipmj scales
           it with the mass). GripperSettings.com_offset moves this pos sideways (along y). -->
      <inertial pos="0 0 0" mass="1" diaginertia="9.6667e-4 9.0833e-4 2.0833e-4"/>
      <geom name="block_geom" type="box" size="0.015 0.02 0.05" material="block"/>
      <site name="block_mark" pos="0 0 0" size="0.0155 0.0205 0.002" type="box"
            rgba="0.1 0.1 0.1 1" group="2"/>
    </body>
  </worldbody>

  <keyframe>
    <!-- home: the block at rest, squeezed with 20 N in total (friction up to 0.7 x 20 = 14 N
         against the 9.81 N weight). qpos: the two finger slides (pressed 1 um in: at 0 the
         spheres just touch), then the block's pose. -->
    <key name="home" qpos="1e-6 1e-6  0 0 0 1 0 0 0" act="20" ctrl="20"/>
  </keyframe>
</mujoco>
