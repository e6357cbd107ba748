# slipmj scene description of scene_cylinder.xml (fields: docs/scenes.md). It names what slipmj
# needs; the contact frames, the pads' normals, which pair coefficient lies along the slip
# and the usable slip are computed from the compiled model.
name: bar-cylinder
gripper: two-finger parallel gripper, sliding fingers, one tendon actuator
model: scene_cylinder.xml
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
cameras: [side, closeup]
mark_site: bar_mark
# the pairs' coefficient across the slip is raised for noslip's 2-D cone solver
# (README.md, "Contact friction")
cross_slip_friction: lifted
# solvers: none given, so the bar's (scene.yaml)
