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
  noslip: {impratio: 1.0e-6, noslip_iterations: 10, impratio_stuck: 1.0e+4}
  coupled: {impratio: 100, noslip_iterations: 20}
  # soft pads: noslip's recipe, the pads' impedance chosen so that their friction rows
  # are resolved (b dt = 1; slipmj/gripper/soft_contact.py)
  soft: {impratio: 1.0e-6, noslip_iterations: 10, impratio_stuck: 1.0e+4}
  # the same pads with MuJoCo's regularised friction: impratio 1, no noslip
  soft-regularised: {impratio: 1, noslip_iterations: 0}
