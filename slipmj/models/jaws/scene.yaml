# slipmj scene description of scene.xml (fields: docs/scenes.md).
name: jaws
gripper: two-jaw gripper, hinged jaws, one force actuator per jaw
model: scene.xml
object:
  body: crate
  joint: crate_free          # a free box
slip: [1, 0, 0]              # world +x, along the scene's gravity
contacts: geoms              # any contact between a pad and the box, here 2 points per pad
pads:
  - geom: jaw_upper_pad
  - geom: jaw_lower_pad
grip:                        # each jaw's actuator presses its pad with ctrl newtons
  - actuator: jaw_upper_motor
    share: 0.5
  - actuator: jaw_lower_motor
    share: 0.5
keyframe: home
cameras: [side, closeup]
mark_site: crate_mark
cross_slip_friction: equal   # isotropic: the free box may move across the slip
solvers:
  noslip: {impratio: 1.0e-6, noslip_iterations: 30, noslip_iterations_near_stop: 20000,
           noslip_tolerance: 1.0e-14, impratio_stuck: 1.0e+4}
  coupled: {impratio: 100, noslip_iterations: 20}
  soft: {impratio: 1, noslip_iterations: 0}      # MuJoCo's soft contact (ladder L1)
