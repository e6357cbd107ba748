"""Is a MuJoCo grasp's load holdable? The solver-free check of :mod:`slipmj.core.holdable`
on the pad contacts of one ``MjData``.

:func:`grasp_contacts` reads the pad-object contacts of a state (after ``mj_forward``):
their points, normals into the object, tangents, torsional coefficients, each contact's
pad body and normal force, and each pad body's total. :func:`hold_of` adds the load (the
object's weight at its centre of mass and the slip disturbance at its origin) and
returns the least cone use at a friction coefficient (mu_static for "can this be held at
rest"), both with the pads' forces spread freely over their points (any rigid grasp)
and with MuJoCo's own spread (the normal forces its soft contacts carry): a load that
MuJoCo lets slip while its own spread holds it is the solver's doing, not the grasp's.

Units: m, N, N m.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from slipmj.core.holdable import Contacts, Hold, least_cone_use
from slipmj.gripper.force_map import pad_contacts
from slipmj.gripper.scene import SceneIndex


@dataclass(frozen=True)
class GraspHold:
    """The two answers of :func:`hold_of` (each a :class:`~slipmj.core.holdable.Hold`):
    ``free``: the pads' forces spread over their points in any way; ``spread``: with the
    normal forces MuJoCo's contacts carry."""

    free: Hold
    spread: Hold


def grasp_contacts(
    model: mujoco.MjModel, data: mujoco.MjData, index: SceneIndex, mu: float
) -> tuple[Contacts, np.ndarray]:
    """The pad-object contacts of ``data`` (positions and forces from its last forward
    pass) at sliding coefficient ``mu``, and the normal force each carries (N, ``(k,)``).
    Each pad body is one pad (its points share its force)."""
    pad_bodies = [int(model.geom_bodyid[g]) for g in index.pad_geoms]
    bodies = sorted(set(pad_bodies))
    points, normals, tangents, torsion, pad, carried = [], [], [], [], [], []
    force = np.zeros(6)
    for i, k, into in pad_contacts(data, index.pad_geoms, index.object_geoms):
        c = data.contact[i]
        body = pad_bodies[k]
        frame = np.asarray(c.frame).reshape(3, 3)
        mujoco.mj_contactForce(model, data, i, force)
        points.append(np.array(c.pos))
        normals.append(into * frame[0])
        tangents.append(frame[1:3])
        torsion.append(float(c.friction[2]) if c.dim >= 4 else 1e-12)
        pad.append(bodies.index(body))
        carried.append(float(force[0]))
    k = len(points)
    if k == 0:
        raise ValueError("grasp_contacts: no pad touches the object")
    pad_index = np.array(pad)
    carried_arr = np.array(carried)
    totals = np.bincount(pad_index, carried_arr, minlength=len(bodies))
    contacts = Contacts(
        np.array(points),
        np.array(normals),
        np.array(tangents),
        np.full(k, float(mu)),
        np.maximum(np.array(torsion), 1e-12),
        pad_index,
        totals,
    )
    return contacts, carried_arr


def object_load(
    model: mujoco.MjModel, data: mujoco.MjData, index: SceneIndex
) -> tuple[np.ndarray, np.ndarray]:
    """The object's external load other than its contacts: ``(force, moment about the
    world origin)``, N and N m: its weight at its centre of mass and the applied force
    on its joint (the slip disturbance) at its body origin."""
    body = index.object_body
    weight = float(model.body_mass[body]) * np.asarray(model.opt.gravity, float)
    applied = np.array(data.qfrc_applied[index.obj_dof : index.obj_dof + 3])
    force = weight + applied
    moment = np.cross(data.xipos[body], weight) + np.cross(data.xpos[body], applied)
    return force, moment


def hold_of(model: mujoco.MjModel, data: mujoco.MjData, index: SceneIndex, mu: float) -> GraspHold:
    """The least cone use of the load of ``data``'s object on its pad contacts at
    coefficient ``mu`` (:mod:`slipmj.core.holdable`): free spread and MuJoCo's spread."""
    contacts, carried = grasp_contacts(model, data, index, mu)
    force, moment = object_load(model, data, index)
    return GraspHold(
        least_cone_use(contacts, force, moment),
        least_cone_use(contacts, force, moment, normal=np.maximum(carried, 0.0)),
    )
