<!-- Scene: the two-jaw gripper holding a free box that slips along world +x. The scene lies
     on its side (gravity along +x) so that the slip is along another world axis than the bar
     scene's: nothing in slipmj may assume it is z. README.md says how the numbers were chosen. -->
<mujoco model="slip_jaws scene">
  <include file="gripper.xml"/>

  <!-- The free-box recipe (README.md; slip FACTS "Prototype of a free-box rung"): elliptic
       cone; impratio 1e-6 and 10 noslip passes while the box slides (the main solver's friction
       so soft that it never pushes the pads apart, noslip makes it Coulomb on 4 coupled
       contacts); while it is stuck slipmj raises impratio to 1e4 per simulation (scene.yaml,
       impratio_stuck), so the Newton solver itself holds the box without creep. -->
  <option timestep="1e-3" integrator="Euler" cone="elliptic" impratio="1e-6"
          noslip_iterations="10" gravity="9.81 0 0"/>

  <visual>
    <global offwidth="1280" offheight="960" azimuth="200" elevation="-20"/>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.6 0.6 0.6"/>
  </visual>

  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.65 0.8" rgb2="0.1 0.12 0.18"
             width="256" height="256"/>
    <material name="box" rgba="0.3 0.6 0.85 1"/>
  </asset>

  <worldbody>
    <light name="key" pos="0.5 -2 2" dir="-0.2 1 -1" directional="true"/>
    <!-- side: aimed at the base from 0.33 m, above the jaws and on the base's side, looking past
         the base onto the arms (from in front of the base, the base hid the pads): the jaws fill
         half the frame and the box slips to the right, out of them, with slipmj render's ruler
         on it readable at the red frame. -->
    <camera name="side" mode="targetbody" target="base" pos="0.09 -0.22 0.24" fovy="45"/>
    <camera name="closeup" mode="targetbody" target="base" pos="0.12 -0.12 0.18" fovy="30"/>
    <!-- Box 3.2 m x 40 mm x 30 mm (half-sizes 1.6 0.02 0.015), long along the slip, its centre
         of mass at the pads (x = 0): as it slips the centre of mass moves downstream (+x, with
         gravity), so the box hangs from the pads and does not tip (slip FACTS: a centre of mass
         upstream of the pads is an inverted pendulum). Its trailing end is 1.6 m upstream: the
         usable slip is 1.6 - 0.015 (the pads' half-length) = 1.585 m, which slipmj computes. -->
    <body name="crate" pos="0 0 0">
      <freejoint name="crate_free"/>
      <!-- 1 kg (slipmj sets the mass per simulation and scales this inertia with it):
           I = m / 12 (b^2 + c^2) of a 3.2 x 0.04 x 0.03 m box. -->
      <inertial pos="0 0 0" mass="1" diaginertia="2.0833e-4 0.85341 0.85346"/>
      <geom name="crate_geom" type="box" size="1.6 0.02 0.015" material="box"/>
      <site name="crate_mark" pos="0 0 0" size="0.004 0.0205 0.0155" type="box"
            rgba="0.1 0.1 0.1 1" group="2"/>
    </body>
  </worldbody>

  <keyframe>
    <!-- home: the box at rest, squeezed with 10 N per jaw (friction up to 0.7 x 20 = 14 N
         against the 9.81 N weight). qpos: the two hinges, then the box's position and
         quaternion. -->
    <key name="home" qpos="0 0  0 0 0 1 0 0 0" act="10 10" ctrl="10 10"/>
  </keyframe>
</mujoco>
