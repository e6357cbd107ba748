# slipmj scene description of scene.xml (fields: docs/scenes.md).
name: patch
gripper: two-finger gripper, flat pads touching at four points each, tactile sensors
model: scene.xml
object:
  body: box
  joint: box_free            # a free box
slip: [0, 0, -1]             # world -z, along gravity
contacts: geoms              # any contact between a pad point and the box
pads:                        # four contact points per pad (README.md)
  - geom: pad_left_pp
  - geom: pad_left_pm
  - geom: pad_left_mp
  - geom: pad_left_mm
  - geom: pad_right_pp
  - geom: pad_right_pm
  - geom: pad_right_mp
  - geom: pad_right_mm
grip:
  - actuator: grip           # a tendon of coefficient 0.5 per finger: its force is the total
    share: 1.0               # normal force
tactile: [pad_left_tactile, pad_right_tactile]
keyframe: home
cameras: [side, closeup]
mark_site: box_mark
cross_slip_friction: equal   # isotropic: the free box may move across the slip
solvers:
  noslip: {impratio: 1.0e-6, noslip_iterations: 30, noslip_iterations_near_stop: 20000,
           noslip_tolerance: 1.0e-14, impratio_stuck: 1.0e+4}
  coupled: {impratio: 100, noslip_iterations: 20}
