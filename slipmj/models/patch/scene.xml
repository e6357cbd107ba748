<!-- Scene: the patch gripper holding a free box that slips along world -z (rungs L2, L3;
     README.md says how the numbers were chosen). -->
<mujoco model="slip_patch scene">
  <include file="gripper.xml"/>

  <!-- The free-box recipe (slip FACTS "Prototype of a free-box rung"; models/jaws/README.md):
       elliptic cone; impratio 1e-6 and 10 noslip passes while the box slides; while it is
       stuck slipmj raises impratio to 1e4 per simulation (scene.yaml, impratio_stuck). -->
  <option timestep="1e-3" integrator="Euler" cone="elliptic" impratio="1e-6"
          noslip_iterations="10" gravity="0 0 -9.81"/>

  <visual>
    <global offwidth="1280" offheight="960" azimuth="120" elevation="-15"/>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.6 0.6 0.6"/>
  </visual>

  <asset>
    <material name="box" rgba="0.85 0.6 0.3 1"/>
  </asset>

  <worldbody>
    <light name="key" pos="0.5 -2 2" dir="-0.2 1 -1" directional="true"/>
    <!-- side: 0.42 m away, level with a point 6 cm below the palm: the 14 cm gripper fills a
         third of the frame's width, the box seen 23 cm below the pads (as the bar scene's). -->
    <camera name="side" pos="0 -0.42 -0.06" xyaxes="1 0 0 0 0 1" fovy="45"/>
    <camera name="closeup" mode="targetbody" target="palm" pos="0.12 -0.12 0.05" fovy="30"/>
    <!-- The held box, 30 mm (along the pads' normal, x) x 40 mm x 3.2 m (along the slip, z),
         1 kg, free. Its body frame sits at the pads' centre (so the freejoint's linear
         velocity is the velocity of the box's material point at the pads: the slip), the box
         itself 0.08 m lower: its centre of mass hangs 0.08 m below the pads (slip FACTS: with
         the centre of mass above the pads the box is an inverted pendulum; 0.08 m below is
         the geometry measured there). The top end is 1.52 m above the pads: the usable slip
         is 1.52 - 0.0095 = 1.5105 m (slipmj computes it), more than the 1.40 m the paper's
         slowest PI (10/10) needs over 10 s. -->
    <body name="box" pos="0 0 0">
      <freejoint name="box_free"/>
      <!-- I = m / 12 (b^2 + c^2) of a 0.03 x 0.04 x 3.2 m box (slipmj scales it with the
           mass). GripperSettings.com_offset moves this pos sideways (along y). -->
      <inertial pos="0 0 -0.08" mass="1" diaginertia="0.85346 0.85341 2.0833e-4"/>
      <geom name="box_geom" type="box" size="0.015 0.02 1.6" pos="0 0 -0.08" material="box"/>
      <site name="box_mark" pos="0 0 0" size="0.0155 0.0205 0.004" type="box"
            rgba="0.1 0.1 0.1 1" group="2"/>
    </body>
  </worldbody>

  <keyframe>
    <!-- home: the box at rest, squeezed with 20 N in total (friction up to 0.7 x 20 = 14 N
         against the 9.81 N weight). qpos: the two finger slides (pressed 1 um in: at 0 the
         spheres just touch), then the box's pose. -->
    <key name="home" qpos="1e-6 1e-6  0 0 0 1 0 0 0" act="20" ctrl="20"/>
  </keyframe>
</mujoco>
