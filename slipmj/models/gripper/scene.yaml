# slipmj scene description of scene.xml (fields: docs/scenes.md). It names what slipmj
# needs; the contact frames, the pads' normals, which pair coefficient lies along the slip
# and the usable slip are computed from the compiled model.
name: bar
gripper: two-finger parallel gripper, sliding fingers, one tendon actuator
model: scene.xml
object:
  body: bar
  joint: bar_slide          # vertical slide, axis down
slip: joint                 # along the slide's axis (down, with gravity)
contacts: pairs             # the pads touch the bar only through these pairs
pads:
  - geom: pad_left
    pairs: [pad_left_bar]
  - geom: pad_right
    pairs: [pad_right_bar]
grip:                        # one actuator on a tendon of coefficient 0.5 per finger:
  - actuator: grip           # its force is the total normal force
    share: 1.0
keyframe: home
cameras: [side, front, closeup]
mark_site: bar_mark
# the pairs' coefficient across the slip is raised for noslip's 2-D cone solver
# (README.md, "Contact friction")
cross_slip_friction: lifted
# The bar's contact solvers, written only here (the capsule and cylinder scenes take them;
# scene.xml's <option> repeats the noslip row for MuJoCo alone, and a test keeps it equal).
solvers:
  noslip: {impratio: 1.0e-4, noslip_iterations: 1}     # effective impratio 1e-6
  coupled: {impratio: 1.0e+4, noslip_iterations: 20}   # effective impratio 100
  # soft pads (rung L1): noslip's recipe, the pads' friction rows resolved (b dt = 1)
  soft: {impratio: 1.0e-4, noslip_iterations: 1}
  # the same pads with MuJoCo's regularised friction: effective impratio 1, no noslip
  soft-regularised: {impratio: 1.0e+2, noslip_iterations: 0}
