# slipmj scene description (docs/scenes.md), written by slipmj import: the gripper's
# own file is attached as it is by scene.xml.
name: fourbar
gripper: slipmj four-bar gripper, imported from gripper.xml by slipmj import
model: scene.xml
object: {body: object, joint: object_free}
slip: [0, 0, -1]
contacts: geoms
pads:
- {geom: gripper/right_pad}
- {geom: gripper/left_pad}
grip:
- {actuator: gripper/fingers, share: 1.0, drive: target}
keyframe: grasp
cameras: [closeup, side]
mark_site: object_mark
cross_slip_friction: equal
solvers:
  noslip: {impratio: 1.0e-06, noslip_iterations: 16, impratio_stuck: 10000.0}
  coupled: {impratio: 100.0, noslip_iterations: 20}
pad_contact:
  condim: 4
  torsion: 0.004
  solimp: [0.99, 0.99, 0.001]
