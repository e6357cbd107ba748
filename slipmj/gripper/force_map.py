"""The map from the grip actuators' forces to the pads' total normal force, from the model.

The paper's controller sets the normal force at the pads. On a gripper whose actuator
drives the pads through a transmission (a tendon, a gear, a linkage closed by equality
constraints), the pads' force is not the actuator's: this module computes, at a pose, how
it follows from the actuators, so that a run can command the pads' total normal force and
report it.

**Quasi-static balance of the gripper's joints.** The object is held still; at the pose
``q`` (velocities zero) the gripper's degrees of freedom ``F`` (those that move the pads,
and every one coupled to them through an equality constraint, an active joint or tendon
limit, or a grip actuator's transmission) are in balance:

    sum_i M_i e_i + tau_spring - tau_gravity - sum_k J_k^T n_k f_k - sum_p J_p^T t_p
        + J_c^T lambda - K dq = 0,

with ``e_i`` the grip actuators' forces (``actuator_force``, N or N m) and ``M_i`` their
transmissions (``actuator_moment``), ``tau_spring`` the joints' springs (``qfrc_passive``
at rest: stiffness and ``springref``), ``tau_gravity`` the fingers' weight
(``qfrc_bias`` at rest), ``J_k`` the translational Jacobian at each pad contact point
``k`` (found at the keyframe, fixed to its pad's body), ``n_k`` its pad's normal (from
the pad into the object), ``f_k`` its normal force, ``t_p`` the tangential force pad
``p`` puts on the object (its friction, from its contact sensor, at its contact centre),
``J_c``, ``lambda`` the rows and forces of the equality constraints and active limits
(``efc_J``), and ``K dq`` the springs' answer to a small pose change ``dq`` that keeps every
contact point on the object and every constraint closed (``J_k n_k . dq = 0``, ``J_c dq =
0``): a spring between a pad and its carriage then passes the actuator's force on, while a
spring in a closed linkage, whose pose the pads fix, adds its preload to the pads. The
unknowns ``(f, lambda, dq)`` are solved in least squares (columns scaled to unit size,
rows that act on nothing dropped); where the gripper's balance leaves a freedom, a free
object's own balance along the pads' normals (it is pressed with equal force from both
sides) settles it. The pads' total normal force ``N = sum_k f_k`` is then linear:

    N = a . e + b + sum_p c_p . t_p,

``a`` (:attr:`ForceMap.effort_gain`) the transmission, ``b`` (:attr:`ForceMap.offset`)
the springs' preload and the fingers' weight, ``c_p`` (:attr:`ForceMap.load_gain`) how
a load along the pad's face loads the linkage. Runs use its part along the slip, with
each pad's friction along it from its contact sensor (the previous step's): the load
the object's weight puts on the pads, which the 1-D model has. The friction across the
slip is left out: it is the pads' reaction to their own sweep as the linkage moves (a
parallelogram's pads move along an arc), not a load from outside, and taking it as one
makes the balance wrong. A parallel gripper on slides has ``a = 1`` per unit of a tendon
of coefficient 1/2 per finger and ``c = 0``; a parallelogram finger of link length ``L``
at angle ``theta`` from the closing direction has ``a = 1 / (L cos theta)`` per N m and
``c = tan theta`` along its links' sweep.

The balance also says what cannot work (:class:`ForceMap`'s ``determined`` and ``loose``,
read by the scene's checks): a total that the balance does not fix (the pads' forces can
shift between points that move at different rates, so only a weighted sum is set), a
joint that the actuators move and nothing holds (a linkage that cannot squeeze).

Units: N, N m, m, rad.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

#: Relative residual below which the balance holds (-): the least-squares solve is exact
#: to round-off when it can be.
BALANCE_TOL = 1e-6
#: The balance fixes the pads' total if moving force between contact points changes it
#: by at most this fraction of the force moved (-): points on one rigid pad whose rates
#: differ because soft constraints have stretched a little (1e-5 in the four-bar, up to
#: 3e-3 in a published adaptive gripper whose constraints are softer). It is the load
#: check's tolerance, which measures the pads' force itself.
SHARE_TOL = 1e-2
#: A constraint row smaller than this fraction of the largest acts on nothing (-).
ROW_TOL = 1e-9
#: A freedom of the gripper's balance that moves the object's normal balance by less than
#: this (N per unit of the freedom's scaled size) is left alone (-).
TIE_TOL = 1e-9
#: A map within this of ``a = 1`` per share-weighted actuator, ``b = 0``, ``c = 0`` is
#: the identity: the actuators' force is the pads' total normal force (the shipped bar,
#: capsule, cylinder, jaws and patch scenes), and runs use it as before (-).
IDENTITY_TOL = 1e-9

_CONSTRAINT_ROWS = (
    int(mujoco.mjtConstraint.mjCNSTR_EQUALITY),
    int(mujoco.mjtConstraint.mjCNSTR_LIMIT_JOINT),
    int(mujoco.mjtConstraint.mjCNSTR_LIMIT_TENDON),
)


def pad_contacts(data, pad_geoms, object_geoms):
    """The pad-object contacts of ``data``: ``(i, k, sign)`` per contact, ``i`` its index
    in ``data.contact``, ``k`` the position of its pad geom in ``pad_geoms`` and ``sign``
    +1 where the contact frame's normal points from the pad into the object (MuJoCo's
    normal points from geom1 to geom2), -1 where the object is geom1."""
    pads = {g: k for k, g in enumerate(pad_geoms)}
    objects = set(object_geoms)
    for i in range(data.ncon):
        g1, g2 = (int(g) for g in data.contact[i].geom)
        if g1 in pads and g2 in objects:
            yield i, pads[g1], 1.0
        elif g2 in pads and g1 in objects:
            yield i, pads[g2], -1.0


@dataclass(frozen=True)
class PadFrames:
    """Where the pads press, fixed to their bodies.

    Per pad: ``body`` its body id, ``point`` ``(npad, 3)`` the mean of its contact points
    and ``normal`` ``(npad, 3)`` its contact normal (from the pad into the object), in
    that body's frame. Per contact point: ``contacts`` ``(ncon, 3)`` where it is in its
    pad's body frame, ``contact_pad`` which pad it belongs to. The balance takes each
    contact point's normal force as an unknown, so that a flat pad pressed on the object
    at several points is held in its orientation as the object holds it (a pad body on
    its own hinge, an adaptive fingertip, cannot turn away)."""

    body: tuple[int, ...]
    point: np.ndarray
    normal: np.ndarray
    contacts: np.ndarray
    contact_pad: tuple[int, ...]

    @staticmethod
    def of_contacts(model, data, pad_geoms, object_geoms) -> PadFrames:
        """From the pad-object contacts in ``data`` (every pad must have one)."""
        points = np.zeros((len(pad_geoms), 3))
        normals = np.zeros((len(pad_geoms), 3))
        counts = np.zeros(len(pad_geoms))
        found: list[tuple[int, np.ndarray]] = []
        for i, k, sign in pad_contacts(data, pad_geoms, object_geoms):
            c = data.contact[i]
            points[k] += c.pos
            normals[k] += sign * np.asarray(c.frame[:3])
            counts[k] += 1
            found.append((k, np.array(c.pos)))
        bodies = tuple(int(model.geom_bodyid[g]) for g in pad_geoms)
        local_p, local_n = np.zeros_like(points), np.zeros_like(normals)
        for k, b in enumerate(bodies):
            if counts[k] == 0:
                raise ValueError(f"pad {k} has no contact")
            rot = np.asarray(data.xmat[b]).reshape(3, 3)
            n = normals[k] / np.linalg.norm(normals[k])
            local_p[k] = rot.T @ (points[k] / counts[k] - data.xpos[b])
            local_n[k] = rot.T @ n
        local_c = np.zeros((len(found), 3))
        for i, (k, pos) in enumerate(found):
            b = bodies[k]
            local_c[i] = np.asarray(data.xmat[b]).reshape(3, 3).T @ (pos - data.xpos[b])
        return PadFrames(bodies, local_p, local_n, local_c, tuple(k for k, _ in found))

    def world(self, data) -> tuple[np.ndarray, np.ndarray]:
        """(points, normals) in the world frame at ``data``'s pose, ``(npad, 3)`` each."""
        points = np.zeros_like(self.point)
        normals = np.zeros_like(self.normal)
        for k, b in enumerate(self.body):
            rot = np.asarray(data.xmat[b]).reshape(3, 3)
            points[k] = data.xpos[b] + rot @ self.point[k]
            normals[k] = rot @ self.normal[k]
        return points, normals

    def contacts_world(self, data) -> tuple[np.ndarray, np.ndarray]:
        """(points, normals) of every contact point in the world frame, ``(ncon, 3)``."""
        _, pad_normals = self.world(data)
        points = np.zeros_like(self.contacts)
        for i, k in enumerate(self.contact_pad):
            b = self.body[k]
            points[i] = data.xpos[b] + np.asarray(data.xmat[b]).reshape(3, 3) @ self.contacts[i]
        return points, pad_normals[list(self.contact_pad)]


@dataclass(frozen=True)
class ForceMap:
    """``N = effort_gain . e + offset + sum_p load_gain[p] . t_p`` at one pose (module doc).

    Attributes:
      effort_gain: ``(ngrip,)`` N of total pad normal force per unit of each grip
        actuator's force (N/N or N/(N m)).
      offset: N at zero effort: the springs' preload and the fingers' weight.
      load_gain: ``(npad, 3)`` N per N of tangential load on each pad (world frame).
      pad_gain: ``(npad, ngrip)`` each pad's normal force per unit effort (least squares:
        where pads share a rigid finger only their sum is fixed).
      determined: the balance fixes the total (else only a weighted sum of the pads').
      loose: the gripper joints the actuators move that nothing holds, as dof indices
        (the balance's residual), empty where it holds.
    """

    effort_gain: np.ndarray
    offset: float
    load_gain: np.ndarray
    pad_gain: np.ndarray
    determined: bool
    loose: tuple[int, ...]

    def is_identity(self, shares, slip: np.ndarray) -> bool:
        """The actuators' force, shared out by ``shares``, is the pads' total normal force
        (within ``IDENTITY_TOL``), and friction along the ``slip`` direction does not load
        the transmission: the map changes nothing."""
        along = np.abs(self.load_gain @ np.asarray(slip, float))
        return (
            all(abs(g - 1.0) <= IDENTITY_TOL for g in self.effort_gain)
            and abs(self.offset) <= IDENTITY_TOL
            and float(np.max(along, initial=0.0)) <= IDENTITY_TOL
            and abs(sum(shares) - 1.0) <= IDENTITY_TOL
        )

    def per_share(self, shares) -> float:
        """dN / dx where each actuator gets ``share_i x`` (N per unit of x)."""
        return float(np.dot(self.effort_gain, shares))


def _normal_basis(normals: np.ndarray) -> np.ndarray:
    """An orthonormal basis (rows) of the pads' normals' span."""
    _, values, vt = np.linalg.svd(normals)
    return vt[: int(np.sum(values > 1e-9 * values.max()))]


def dense_moments(model, data) -> np.ndarray:
    """The actuators' transmissions ``(nu, nv)`` (MuJoCo stores them sparse)."""
    out = np.zeros((model.nu, model.nv))
    mujoco.mju_sparse2dense(
        out, data.actuator_moment, data.moment_rownnz, data.moment_rowadr, data.moment_colind
    )
    return out


def _dense_efc(model, data) -> np.ndarray:
    if data.nefc == 0:
        return np.zeros((0, model.nv))
    if not mujoco.mj_isSparse(model):
        return np.asarray(data.efc_J).reshape(data.nefc, model.nv).copy()
    out = np.zeros((data.nefc, model.nv))
    mujoco.mju_sparse2dense(
        out, data.efc_J, data.efc_J_rownnz, data.efc_J_rowadr, data.efc_J_colind
    )
    return out


def gripper_dofs(model, data, pads: PadFrames, grip, object_dofs) -> np.ndarray:
    """The dofs in the balance (module doc): the pads' Jacobian columns, closed under the
    equality constraints, active limits and grip transmissions that touch them; never the
    object's. ``data`` must hold the pose after ``mj_fwdPosition``."""
    nv = model.nv
    blocked = np.zeros(nv, bool)
    blocked[list(object_dofs)] = True
    jacp = np.zeros((3, nv))
    points, _ = pads.world(data)
    inside = np.zeros(nv, bool)
    for k, b in enumerate(pads.body):
        mujoco.mj_jac(model, data, jacp, None, points[k], b)
        inside |= np.any(jacp != 0.0, axis=0)
    rows = _dense_efc(model, data)[np.isin(data.efc_type, _CONSTRAINT_ROWS)]
    moments = dense_moments(model, data)[list(grip)]
    coupling = np.vstack([rows, moments]) != 0.0
    inside &= ~blocked
    while True:
        touched = coupling[np.any(coupling[:, inside], axis=1)]
        grown = (inside | np.any(touched, axis=0)) & ~blocked
        if np.array_equal(grown, inside):
            return np.flatnonzero(inside)
        inside = grown


def _stiffness(model, work, dofs, eps: float = 1e-6) -> np.ndarray:
    """``-d qfrc_passive / d q`` on ``dofs`` (``(|F|, |F|)``), by central differences at
    rest: the joints' and tendons' springs (linear springs: exact to round-off)."""
    base = np.array(work.qpos)
    out = np.zeros((dofs.size, dofs.size))
    step = np.zeros(model.nv)
    for j, dof in enumerate(dofs):
        forces = []
        for sign in (1.0, -1.0):
            work.qpos[:] = base
            step[:] = 0.0
            step[dof] = sign * eps
            mujoco.mj_integratePos(model, work.qpos, step, 1.0)
            mujoco.mj_fwdPosition(model, work)
            mujoco.mj_fwdVelocity(model, work)
            forces.append(np.array(work.qfrc_passive)[dofs])
        out[:, j] = -(forces[0] - forces[1]) / (2 * eps)
    work.qpos[:] = base
    mujoco.mj_fwdPosition(model, work)
    mujoco.mj_fwdVelocity(model, work)
    return out


def compute(
    model, data, pads: PadFrames, grip, object_dofs, *, free_object: bool = False, scratch=None
) -> ForceMap:
    """The force map at ``data``'s pose (``qpos``; velocities, controls and activations
    are not read). ``scratch``: an MjData to compute in (else a new one).

    ``free_object``: the object is on a free joint, so its own balance along the pads'
    normals (they press it from opposite sides with equal force) decides where the
    gripper's balance alone leaves the pads' shares free: two fingers coupled into one
    motion whose pads approach at slightly different rates.

    The balance is solved with the joints' springs compliant: the unknowns are the pads'
    normal forces, the constraint forces and a small pose change ``dq`` that keeps the
    pads on the object and the constraints closed (``J_p n_p . dq = 0``, ``J_c dq =
    0``), against which a spring pushes ``-K dq``. A spring between a pad and its
    carriage then passes the actuator's force on (its deflection changes), while a
    spring in a closed linkage, whose pose the pads fix, adds its preload to the pads."""
    work = scratch if scratch is not None else mujoco.MjData(model)
    work.qpos[:] = data.qpos
    work.qvel[:] = 0.0
    work.ctrl[:] = 0.0
    if model.na:
        work.act[:] = 0.0
    work.qfrc_applied[:] = 0.0
    work.xfrc_applied[:] = 0.0
    mujoco.mj_fwdPosition(model, work)
    mujoco.mj_fwdVelocity(model, work)
    dofs = gripper_dofs(model, work, pads, grip, object_dofs)
    stiffness = _stiffness(model, work, dofs)
    centres, pad_normals = pads.world(work)
    points, normals = pads.contacts_world(work)
    npad, npt, nf = len(pads.body), len(pads.contact_pad), dofs.size
    owner = np.zeros((npad, npt))  # which pad each contact point belongs to
    owner[list(pads.contact_pad), np.arange(npt)] = 1.0
    jacp = np.zeros((3, model.nv))
    pad_jac = np.zeros((npad, 3, nf))  # at the pads' centres: where their friction acts
    for k, b in enumerate(pads.body):
        mujoco.mj_jac(model, work, jacp, None, centres[k], b)
        pad_jac[k] = jacp[:, dofs]
    point_jac = np.zeros((npt, 3, nf))
    for i, k in enumerate(pads.contact_pad):
        mujoco.mj_jac(model, work, jacp, None, points[i], pads.body[k])
        point_jac[i] = jacp[:, dofs]
    rows = _dense_efc(model, work)[np.isin(work.efc_type, _CONSTRAINT_ROWS)][:, dofs]
    # a constraint row that does not act on these dofs (a connect's row along the hinge
    # axes of a planar linkage is zero to round-off) is dropped: scaled to unit size it
    # would lock the linkage
    norms = np.linalg.norm(rows, axis=1)
    rows = rows[norms > ROW_TOL * norms.max(initial=0.0)]
    nrow = rows.shape[0]
    normal_rows = np.einsum("kd,kdv->kv", normals, point_jac)  # (npt, |F|): d(approach)/dq
    # unknowns z = [f (npt), lambda (nrow), dq (|F|)]; rows: the balance on F, then the
    # contact points kept on the object and the constraints kept closed by dq
    system = np.zeros((nf + npt + nrow, npt + nrow + nf))
    system[:nf, :npt] = -normal_rows.T  # the object pushes each point back along -n
    system[:nf, npt : npt + nrow] = rows.T  # qfrc_constraint = J^T efc_force
    system[:nf, npt + nrow :] = -stiffness
    system[nf : nf + npt, npt + nrow :] = normal_rows
    system[nf + npt :, npt + nrow :] = rows
    scale = np.linalg.norm(system, axis=0)
    scale[scale == 0.0] = 1.0
    scaled = system / scale  # columns of unit size
    pinv = np.linalg.pinv(scaled) / scale[:, None]
    # the solutions' freedom (S z = 0) and, for a free object, its normal balance to fix it
    _, values, vt = np.linalg.svd(scaled)
    rank = int(np.sum(values > values.max(initial=0.0) * 1e-10))
    free = vt[rank:].T / scale[:, None]  # (ncol, nfree)
    if free_object and free.shape[1] and npad > 1:
        basis = _normal_basis(normals)
        balance = np.zeros((basis.shape[0], system.shape[1]))
        balance[:, :npt] = basis @ normals.T  # the points' push on the object along u
        tie = balance @ free
        # only the freedom the object's balance sees (the shares between points of one
        # finger cancel in it: left free, as the total does not depend on them)
        u, sv, vh = np.linalg.svd(tie, full_matrices=False)
        keep = sv > TIE_TOL
        settle = free @ (vh[keep].T / sv[keep]) @ u[:, keep].T
        pinv = pinv - settle @ balance @ pinv  # the null-space move that balances it
        free = free - settle @ tie
    moments = dense_moments(model, work)[list(grip)][:, dofs]  # (ngrip, |F|)
    rest = np.asarray(work.qfrc_passive)[dofs] - np.asarray(work.qfrc_bias)[dofs]
    # right-hand sides (balance rows only): -M_i per effort, -(spring - gravity) as the
    # offset, +J_p^T per tangential load
    solve = pinv[:, :nf]
    unknowns_e = solve @ (-moments.T)  # (npt + nrow + |F|, ngrip)
    pad_gain = owner @ unknowns_e[:npt]
    effort_gain = pad_gain.sum(axis=0)
    offset = float((solve @ (-rest))[:npt].sum())
    weights = solve[:npt].sum(axis=0)  # dN / d(balance rhs), (|F|,)
    load_gain = np.einsum("kdv,v->kd", pad_jac, weights)
    # only a load along the pad's face is a tangential load (t . n = 0)
    load_gain -= np.einsum("kd,k->kd", pad_normals, np.einsum("kd,kd->k", pad_normals, load_gain))
    # the total is fixed iff no freedom left changes the points' sum: shifting force
    # between them changes it by at most SHARE_TOL of the force shifted
    determined = True
    for c in free.T:
        in_scaled = np.linalg.norm(c * scale)
        shifted = np.abs(c[:npt]).sum()
        if abs(c[:npt].sum()) > SHARE_TOL * shifted + 1e-12 * in_scaled:
            determined = False
    # where a unit effort is not balanced, a joint moves: the residual per dof
    loose: set[int] = set()
    for i in range(len(grip)):
        rhs = np.zeros(system.shape[0])
        rhs[:nf] = -moments[i]
        residual = system @ unknowns_e[:, i] - rhs
        tol = BALANCE_TOL * max(float(np.linalg.norm(rhs)), 1e-300)
        for j in np.flatnonzero(np.abs(residual[:nf]) > tol):
            loose.add(int(dofs[j]))
    return ForceMap(
        effort_gain=effort_gain,
        offset=offset,
        load_gain=load_gain,
        pad_gain=pad_gain,
        determined=determined,
        loose=tuple(sorted(loose)),
    )
