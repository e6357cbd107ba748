"""The two ways of stepping the gripper: many simulations in one ``mujoco.batch.Batch``,
or one ``MjData`` with ``mj_step``. Both expose the same named, live per-simulation
arrays, so one control loop (:mod:`slipmj.gripper.loop`) drives either; the batch path
and the single path give the same numbers bit for bit (a test checks it).
"""

from __future__ import annotations

import os
import time
from typing import Any

import mujoco
import numpy as np

from slipmj.gripper import compliance
from slipmj.gripper import drive as gd
from slipmj.gripper import force_map as fmap
from slipmj.gripper import scene as sc
from slipmj.gripper.plant_arrays import PlantArrays
from slipmj.gripper.scene import SceneIndex

#: A simulation's force map is recomputed at its pose once its pads have moved enough to
#: change it by more than this (relative, -): a tenth of the cross-validation's median.
MAP_TOL = 1e-4  # (-)
#: MuJoCo warnings that mean a simulation blew up.
BAD_WARNINGS = tuple(
    int(w)
    for w in (
        mujoco.mjtWarning.mjWARN_BADQPOS,
        mujoco.mjtWarning.mjWARN_BADQVEL,
        mujoco.mjtWarning.mjWARN_BADQACC,
    )
)


def default_nthread() -> int:
    """Threads for a batch: min(2, CPUs), as the project's machines have 2 cores."""
    return max(1, min(2, os.cpu_count() or 1))


def _column(block: np.ndarray, vec: np.ndarray) -> np.ndarray:
    """``block @ vec`` for ``block`` ``(n, 3)``; a view (or its negation) when ``vec`` is a
    world axis, so the bar scene reads one column exactly, as before scenes existed."""
    nonzero = np.flatnonzero(vec)
    if nonzero.size == 1 and abs(vec[nonzero[0]]) == 1.0:
        col = block[:, nonzero[0]]
        return col if vec[nonzero[0]] > 0 else -col
    return block @ vec


def _rotations(q: np.ndarray) -> np.ndarray:
    """The rotation matrices ``(n, 3, 3)`` of unit quaternions ``q`` ``(n, 4)`` (w, x, y,
    z): world = rot @ local, the body frame's axes as columns."""
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)], 1),
            np.stack([2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x)], 1),
            np.stack([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)], 1),
        ],
        axis=2,
    )


class _Fields:
    """What both steppers expose, per simulation, ``(n,)`` arrays read through the scene
    (:class:`slipmj.gripper.scene.SceneIndex`): ``slip`` (m) and ``velocity`` (m/s) along
    the slip direction (a free object: relative to the pads), ``ctrl`` (commanded total
    normal force, N), ``act`` (the actuators' total state, N), ``force`` (applied total
    actuator force, N), :meth:`normal` (the pads' total contact normal force, N) and
    :meth:`friction` (their total friction along the slip, N); the writes go through
    :meth:`hold`, :meth:`set_ctrl`, :meth:`set_act`, :meth:`set_disturbance`,
    :meth:`release_fingers`, :meth:`set_friction` and :meth:`set_impratio`."""

    index: SceneIndex
    model: mujoco.MjModel
    pair_friction: np.ndarray  # (n, npair, 5)
    geom_friction: np.ndarray  # (n, ngeom, 3)
    _impratio: Any  # (n,) per-simulation impratio (a batch field, or the one model's)
    _noslip_cap: Any  # (n,) per-simulation noslip cap (likewise)

    def _bind(
        self,
        qpos,
        qvel,
        ctrl,
        act,
        qfrc_applied,
        actuator_force,
        sensordata,
        geom_xpos=None,
        solver_niter=None,
    ):
        ix = self.index
        self._qpos, self._qvel, self._ctrl, self._act = qpos, qvel, ctrl, act
        self._geom_xpos, self._solver_niter = geom_xpos, solver_niter
        self._qfrc, self._afrc = qfrc_applied, actuator_force
        self._grip = list(ix.grip)
        self._shares = np.array(ix.shares)
        actadr = [int(self.model.actuator_actadr[a]) for a in ix.grip]
        self._actadr = [(a, s) for a, s in zip(actadr, ix.shares) if a >= 0]
        self._pad_force = [sensordata[:, a : a + 3] for a in ix.pad_sensor_adr]
        self._pad_normal = list(zip(self._pad_force, ix.pad_normals))
        self._qpos0 = np.array(self.model.qpos0)
        # the gripper's hinge and slide joints (all of them: a linkage's own joints move
        # with its fingers), each (qpos address, dof address)
        obj = set(range(ix.obj_dof, ix.obj_dof + (6 if ix.free else 1)))
        self._release = [
            (int(self.model.jnt_qposadr[j]), int(self.model.jnt_dofadr[j]))
            for j in range(self.model.njnt)
            if int(self.model.jnt_type[j]) in sc.HINGE_SLIDE
            and int(self.model.jnt_dofadr[j]) not in obj
        ]
        if ix.free:
            self._pos = qpos[:, ix.obj_qpos : ix.obj_qpos + 3]
        # the netforce sensors' "found": how many contact points each pad has
        self._pad_found = [sensordata[:, a - 1] for a in ix.pad_sensor_adr]
        self._tactile = [
            (
                sensordata[:, a : a + count],  # depths, m
                sensordata[:, a + (1 + c) * count : a + (2 + c) * count],  # |v| along slip
            )
            for (a, count), c in zip(ix.tactile, ix.tactile_channel)
        ]
        self._springs = compliance.Springs.of(self.model, ix.grip, ix.shares)
        slots = sc.CONE_SLOTS
        # per pad: (slots, 7) = found, force (normal, t1, t2), torque (torsion, ...)
        self._cones = [
            sensordata[:, a : a + 7 * slots].reshape(-1, slots, 7) for a in ix.cone_sensor_adr
        ]
        # each pad geom's torsional coefficient (it wins the contact's: pad priority), m
        self._torsion = [float(self.model.geom_friction[g, 1]) for g in ix.pad_geoms]
        # the pads' normals per pad geom (into the object), for the contact speeds
        self._pad_normal_of_geom = np.asarray(ix.pad_normals, float)
        self._pad_geom_list = list(ix.pad_geoms)
        if ix.free:
            self._quat = qpos[:, ix.obj_qpos + 3 : ix.obj_qpos + 7]
            # the slip direction and the pads' centre in the object's frame at the start
            turn0 = np.zeros(9)
            mujoco.mju_quat2Mat(turn0, np.asarray(ix.start_quat, float))
            turn0 = turn0.reshape(3, 3)
            self._slip_axis = turn0.T @ ix.direction
            centre0 = np.asarray(geom_xpos[0, list(ix.pad_geoms)], float).mean(axis=0)
            self._centre0 = turn0.T @ (centre0 - np.asarray(ix.start_pos))
            self._omega = qvel[:, ix.obj_dof + 3 : ix.obj_dof + 6]
            # the inverse of the start orientation (a unit quaternion's conjugate)
            self._quat0_inv = np.asarray(ix.start_quat, float) * [1.0, -1.0, -1.0, -1.0]
        first, last = min(ix.pairs, default=0), max(ix.pairs, default=0)
        contiguous = sorted(ix.pairs) == list(range(first, last + 1))
        self._pairs = slice(first, last + 1) if contiguous else list(ix.pairs)
        # the contact counts of the geoms other than the pads that could touch the object
        self._strays = [sensordata[:, a] for a, _ in ix.strays]
        self._drive = None

    def _setup_drive(self, params: PlantArrays) -> None:
        """Where the scene's force map is not the identity (scene.SceneIndex.mapped): the
        grip actuators driven so that the pads press the controller's total normal force
        (slipmj.gripper.drive), every physics step (:meth:`apply_drive`)."""
        ix = self.index
        if not ix.mapped:
            return
        n = self._qpos.shape[0]
        assert ix.moment0 is not None and ix.dof_qpos is not None and ix.qpos_key is not None
        assert ix.length0 is not None and ix.pad_frames is not None  # mapped: all filled in
        self._drive = gd.GripDrive(ix.laws, ix.shares, ix.force_map, n, ix.direction)
        self._request = np.zeros(n)
        self._alpha = gd.lag_factor(params.tau, float(self.model.opt.timestep))
        # each law's force state where slipmj lags it (no MuJoCo dynamics), N
        self._lagged = np.zeros((n, len(ix.laws)))
        cols = np.flatnonzero(np.any(ix.moment0 != 0.0, axis=0) & (ix.dof_qpos >= 0))
        self._len_cols = cols
        self._len_qpos = ix.dof_qpos[cols]
        self._len_q0 = ix.qpos_key[self._len_qpos]
        self._len_m = ix.moment0[:, cols]  # (ngrip, ncols)
        # the pose each simulation's map was computed at (recomputed as the pads move), and
        # where a recomputed one could not be used (the grasp left its linkage's balance)
        self._map_pose = np.array(self._qpos)
        self.map_lost = np.zeros(n, bool)
        hs = np.flatnonzero(ix.dof_qpos >= 0)
        self._pose_dofs, self._pose_qpos = hs, ix.dof_qpos[hs]
        self._pose_rows = ix.pad_rows[:, hs] if ix.pad_rows is not None else None
        self._scratch: tuple[mujoco.MjData, mujoco.MjData] | None = None

    def _loads(self) -> np.ndarray:
        """Each pad's friction on the object along the slip in the step just taken, N,
        ``(n, npad)`` (its contact sensor's force on the slip direction)."""
        d = self.index.direction
        return np.stack([_column(f, d) for f in self._pad_force], axis=1)

    def _lengths(self) -> tuple[np.ndarray, np.ndarray]:
        """The grip actuators' lengths and velocities now, ``(n, ngrip)`` each: ``L0 + M0
        (q - q0)`` and ``M0 qdot`` (exact for joint and fixed-tendon transmissions)."""
        ix = self.index
        dq = self._qpos[:, self._len_qpos] - self._len_q0
        return ix.length0 + dq @ self._len_m.T, self._qvel[:, self._len_cols] @ self._len_m.T

    def apply_drive(self) -> None:
        """Sets the grip actuators' ctrl for the next physics step from the requested
        total pad force (``set_ctrl``), the force map and the last step's tangential
        loads; lags the actuators MuJoCo does not (module doc of slipmj.gripper.drive).
        Nothing where the force map is the identity (``set_ctrl`` wrote ctrl)."""
        if self._drive is None:
            return
        efforts = self._drive.efforts(self._request, self._loads())
        lengths: np.ndarray | None = None
        velocities: np.ndarray | None = None
        for i, law in enumerate(self._drive.laws):
            if law.filtered:
                self._ctrl[:, law.actuator] = law.ctrl_for(efforts[:, i], 0.0, 0.0)
                continue
            lagged = self._lagged[:, i]
            lagged += self._alpha * (efforts[:, i] - lagged)
            if lengths is None or velocities is None:
                lengths, velocities = self._lengths()
            self._ctrl[:, law.actuator] = law.ctrl_for(lagged, lengths[:, i], velocities[:, i])

    def refresh_map(self) -> None:
        """Recomputes the force map of each simulation whose pads have moved, since its map
        was computed, far enough to change it by more than ``MAP_TOL`` (the scene's
        measured ``map_sensitivity``); the shipped scenes' maps never move."""
        ix = self.index
        if self._drive is None or self._pose_rows is None or ix.map_sensitivity <= 0.0:
            return
        assert ix.pad_frames is not None
        dq = self._qpos[:, self._pose_qpos] - self._map_pose[:, self._pose_qpos]
        moved = np.abs(dq @ self._pose_rows.T).max(axis=1)
        stale = np.flatnonzero(moved * ix.map_sensitivity > MAP_TOL)
        if not stale.size:
            return
        if self._scratch is None:
            self._scratch = (mujoco.MjData(self.model), mujoco.MjData(self.model))
        pose, work = self._scratch
        objects = range(ix.obj_dof, ix.obj_dof + (6 if ix.free else 1))
        for i in stale:
            pose.qpos[:] = self._qpos[i]
            found = fmap.compute(
                self.model, pose, ix.pad_frames, ix.grip, objects, free_object=ix.free, scratch=work
            )
            old = float(self._drive.effort_gain[i] @ self._drive.shares)
            new = found.per_share(ix.shares)
            if found.determined and not found.loose and new * old > 0:
                self._drive.set_map(int(i), found, ix.direction)
            else:  # the grasp has left what the balance can describe: keep the last map
                self.map_lost[i] = True
            self._map_pose[i] = self._qpos[i]

    def stray_contacts(self) -> np.ndarray:
        """Per simulation and per watched geom, whether it touched the object in the step
        just taken, ``(n, nstray)`` bool."""
        if not self._strays:
            return np.zeros((self._qpos.shape[0], 0), bool)
        return np.stack([found > 0 for found in self._strays], axis=1)

    @property
    def slip(self) -> np.ndarray:
        ix = self.index
        if ix.free:
            return (self._pos - ix.start_pos) @ ix.direction
        x = self._qpos[:, ix.obj_qpos]
        return x if ix.slide_sign > 0 else -x

    def slip_in_grasp(self) -> np.ndarray:
        """How far the object has slipped through the grasp, m, ``(n,)``: for a free
        object, the pads' centre's travel along the object's own slip axis (its body
        frame's slip direction at the start), so that a turned object leaves the grasp
        when its end passes the pads, not when its origin has dropped by the usable slip;
        for a slide object, its slip."""
        ix = self.index
        if not ix.free:
            return self.slip
        rot = _rotations(self._quat)  # (n, 3, 3): world = rot @ local
        centre = self._geom_xpos[:, list(ix.pad_geoms)].mean(axis=1)
        local = np.einsum("nji,nj->ni", rot, centre - self._pos)  # rot^T (c - x_o)
        return -(local - self._centre0) @ self._slip_axis

    @property
    def velocity(self) -> np.ndarray:
        ix = self.index
        if ix.free:
            v = _column(self._qvel[:, ix.obj_dof : ix.obj_dof + 3], ix.direction)
            return v - self._qvel @ ix.pad_weights if ix.pads_move_along_slip else v
        v = self._qvel[:, ix.obj_dof]
        return v if ix.slide_sign > 0 else -v

    def hold(self, velocity: np.ndarray) -> None:
        """Puts the object back at slip 0 (its keyframe pose), moving at ``velocity`` (m/s)
        along the slip, without rotation."""
        ix = self.index
        if ix.free:
            self._pos[:] = ix.start_pos
            self._qpos[:, ix.obj_qpos + 3 : ix.obj_qpos + 7] = ix.start_quat
            self._qvel[:, ix.obj_dof : ix.obj_dof + 6] = 0.0
            self._qvel[:, ix.obj_dof : ix.obj_dof + 3] = (
                np.asarray(velocity, float)[:, None] * ix.direction
            )
        else:
            self._qpos[:, ix.obj_qpos] = 0.0
            self._qvel[:, ix.obj_dof] = ix.slide_sign * velocity

    @property
    def ctrl(self) -> np.ndarray:
        if self._drive is not None:
            return self._request
        return self._ctrl[:, self._grip[0]] / self._shares[0]

    def set_ctrl(self, u: np.ndarray) -> None:
        """The controller's total normal force u (N): shared out over the actuators, or,
        through the force map, what the pads are to press (:meth:`apply_drive`)."""
        if self._drive is not None:
            self._request[:] = u
        elif len(self._grip) == 1:
            self._ctrl[:, self._grip[0]] = u
        else:
            self._ctrl[:, self._grip] = np.asarray(u)[:, None] * self._shares

    def _state_forces(self) -> np.ndarray:
        """Each grip actuator's force as its state stands (its activation, or slipmj's
        lag), ``(n, ngrip)``."""
        out = np.array(self._lagged)
        for i, law in enumerate(self._drive.laws):
            if law.filtered:
                out[:, i] = law.force_of(self._act[:, law.act_adr], 0.0, 0.0)
        return out

    @property
    def act(self) -> np.ndarray:
        """The total normal force the actuators' state gives, N (without the lag's next
        step)."""
        if self._drive is not None:
            return self._drive.total(self._state_forces(), self._loads())
        total = None
        for a, _ in self._actadr:
            total = self._act[:, a] if total is None else total + self._act[:, a]
        return total if total is not None else self.force

    def set_act(self, f: np.ndarray) -> None:
        """The actuators' state for a total normal force f (N): each its share, or what
        the force map asks of each."""
        if self._drive is not None:
            efforts = self._drive.efforts(np.broadcast_to(f, self._request.shape), self._loads())
            for i, law in enumerate(self._drive.laws):
                if law.filtered:
                    self._act[:, law.act_adr] = law.ctrl_for(efforts[:, i], 0.0, 0.0)
                else:
                    self._lagged[:, i] = efforts[:, i]
            return
        for a, share in self._actadr:
            self._act[:, a] = f if share == 1.0 else share * np.asarray(f)

    @property
    def force(self) -> np.ndarray:
        """The applied total normal force of the step just taken, N: the actuators'
        forces, or, through the force map, the pads' total normal force they make."""
        if self._drive is not None:
            forces = self._afrc[:, self._grip]
            return self._drive.total(forces, self._loads())
        f = self._afrc[:, self._grip[0]]
        for a in self._grip[1:]:
            f = f + self._afrc[:, a]
        return f

    def set_disturbance(self, force: np.ndarray) -> None:
        """An extra force (N) on the object along the slip."""
        ix = self.index
        if ix.free:
            self._qfrc[:, ix.obj_dof : ix.obj_dof + 3] = (
                np.asarray(force, float)[:, None] * ix.direction
            )
        else:
            self._qfrc[:, ix.obj_dof] = ix.slide_sign * force

    def normal(self) -> np.ndarray:
        """The pads' total contact normal force of the step just taken, N, ``(n,)``."""
        (f, n), *rest = self._pad_normal
        total = np.abs(_column(f, n))  # read now: a negated column is a copy
        for f, n in rest:
            total = total + np.abs(_column(f, n))
        return total

    def friction(self) -> np.ndarray:
        """The pads' total friction on the object along the slip, N, ``(n,)`` (signed)."""
        d = self.index.direction
        total = _column(self._pad_force[0], d)
        for f in self._pad_force[1:]:
            total = total + _column(f, d)
        return total

    @property
    def per_contact(self) -> bool:
        """The pads' contacts are read one by one (a free object)."""
        return bool(self._cones)

    def cone_friction(self, mu: np.ndarray) -> np.ndarray:
        """A free object's friction as used of its cones, N, ``(n,)``: ``mu`` times the sum
        over every pad contact of ``|(f_1 / mu, f_2 / mu, tau / mu_t)|``, MuJoCo's
        elliptic cone of condim 4 (tangential forces f_1, f_2, torsional moment tau,
        torsional coefficient mu_t). It equals ``mu N`` exactly when every contact is on
        its cone (sliding, in any direction, twisting or not) and is below it when any
        contact holds: the stuck test of :func:`slipmj.gripper.friction.update_stuck`
        with it sees a box that slides while it turns as sliding, which the friction along
        the slip alone (part of the cone spent on the twist) would not."""
        mu = np.asarray(mu, float)[:, None]
        total = np.zeros(self._qpos.shape[0])
        for slots, mu_t in zip(self._cones, self._torsion):
            f = slots[:, :, 1:4]
            tau = slots[:, :, 4]
            used = np.sqrt((f[:, :, 1] ** 2 + f[:, :, 2] ** 2) / mu**2 + (tau / mu_t) ** 2)
            total += used.sum(axis=1)
        return mu[:, 0] * total

    def max_cone_use(self, mu: np.ndarray) -> np.ndarray:
        """A free object's largest cone use over its pad contacts, ``(n,)`` (-):
        ``|(f_1 / mu, f_2 / mu, tau / mu_t)| / f_n`` of each contact of the step just
        taken (0 where none touches). Below 1 at every contact, MuJoCo's own contact
        forces hold the object inside every cone: a held load with this margin."""
        mu = np.asarray(mu, float)[:, None]
        worst = np.zeros(self._qpos.shape[0])
        for slots, mu_t in zip(self._cones, self._torsion):
            found = slots[:, :, 0] > 0
            f = slots[:, :, 1:4]
            tau = slots[:, :, 4]
            used = np.sqrt((f[:, :, 1] ** 2 + f[:, :, 2] ** 2) / mu**2 + (tau / mu_t) ** 2)
            normal = np.abs(f[:, :, 0])
            ratio = np.where(found & (normal > 0), used / np.where(normal > 0, normal, 1.0), 0.0)
            np.maximum(worst, ratio.max(axis=1), out=worst)
        return worst

    def contact_speed(self, state=None) -> np.ndarray:
        """A free object's largest sliding speed at its pad contacts, m/s, ``(n,)``: over
        the pad geoms' centres p, ``|v_o + omega x (p - x_o)|`` without its part along
        that pad's normal (the pads move along their normals only, as the scenes' squeeze
        does), ``v_o``, ``x_o`` the body origin's velocity and position, ``omega`` its
        angular velocity. 0 at every contact: the object moves with the pads (held).
        ``state``: ``(qvel, origin, quat)`` to use instead of the live ones (the MuJoCo
        callbacks' state after the step they are in)."""
        ix = self.index
        qvel, pos, q = (self._qvel, self._pos, self._quat) if state is None else state
        rot = _rotations(q)  # (n, 3, 3): world = rot @ local
        omega = np.einsum("nij,nj->ni", rot, qvel[:, ix.obj_dof + 3 : ix.obj_dof + 6])
        v_o = qvel[:, ix.obj_dof : ix.obj_dof + 3]
        # every pad geom at once, (n, G, 3): the loop's cost per step is NumPy's per call
        # (np.cross on (n, 3) costs ~70 us of set-up, 8 pads a step: half of a free
        # object's step at small batches); the cross product written out, same operations
        lever = self._geom_xpos[:, self._pad_geom_list] - pos[:, None, :]
        w = omega[:, None, :]
        v = v_o[:, None, :] + np.stack(
            [
                w[..., 1] * lever[..., 2] - w[..., 2] * lever[..., 1],
                w[..., 2] * lever[..., 0] - w[..., 0] * lever[..., 2],
                w[..., 0] * lever[..., 1] - w[..., 1] * lever[..., 0],
            ],
            axis=-1,
        )
        normal = self._pad_normal_of_geom  # (G, 3)
        along = v[..., 0] * normal[:, 0] + v[..., 1] * normal[:, 1] + v[..., 2] * normal[:, 2]
        v = v - along[..., None] * normal
        speed = np.sqrt(v[..., 0] * v[..., 0] + v[..., 1] * v[..., 1] + v[..., 2] * v[..., 2])
        return speed.max(axis=1) if speed.shape[1] else np.zeros(self._qpos.shape[0])

    def solver_iterations(self) -> np.ndarray:
        """MuJoCo's solver iterations of the step just taken, ``(n,)``: the main solver's
        and noslip's sweeps together (MuJoCo counts both in ``solver_niter``)."""
        return np.asarray(self._solver_niter[:, 0])

    def contact_points(self) -> np.ndarray:
        """The pads' contact points with the object in the step just taken, ``(n,)``."""
        total = self._pad_found[0].copy()
        for found in self._pad_found[1:]:
            total += found
        return total

    def pads_off(self) -> np.ndarray:
        """Where some pad touches the object at no point in the step just taken, ``(n,)``
        bool (a pad that left it)."""
        off = self._pad_found[0] == 0
        for found in self._pad_found[1:]:
            off = off | (found == 0)
        return off

    def tactile_velocity(self) -> np.ndarray:
        """The slip velocity the scene's tactile sensors report, m/s, ``(n,)``: the mean,
        over every taxel in contact (depth > 0) of every sensor, of its speed along the
        slip (0 where no taxel touches). MuJoCo gives speeds as magnitudes; the sign is
        the slip's (+, along gravity): held by friction alone the object never moves
        against the load that slips it, so the speed is the slip velocity. MuJoCo
        evaluates the sensor in the step's forward pass, so after a step it reads the
        state at that step's start: one step old."""
        total = np.zeros(self._qpos.shape[0])
        count = np.zeros_like(total)
        for depth, speed in self._tactile:
            touching = depth > 0.0
            total += np.where(touching, speed, 0.0).sum(axis=1)
            count += touching.sum(axis=1)
        return np.where(count > 0, total / np.maximum(count, 1), 0.0)

    def rotation(self) -> np.ndarray:
        """A free object's rotation from its start orientation, rad, ``(n,)``: the angle
        of ``q0^-1 q``, as ``2 atan2(|vector part|, |scalar part|)`` (exact near 0)."""
        a, q = self._quat0_inv, self._quat
        w = a[0] * q[:, 0] - a[1] * q[:, 1] - a[2] * q[:, 2] - a[3] * q[:, 3]
        x = a[0] * q[:, 1] + a[1] * q[:, 0] + a[2] * q[:, 3] - a[3] * q[:, 2]
        y = a[0] * q[:, 2] - a[1] * q[:, 3] + a[2] * q[:, 0] + a[3] * q[:, 1]
        z = a[0] * q[:, 3] + a[1] * q[:, 2] - a[2] * q[:, 1] + a[3] * q[:, 0]
        return 2.0 * np.arctan2(np.sqrt(x * x + y * y + z * z), np.abs(w))

    def angular_speed(self) -> np.ndarray:
        """A free object's angular speed, rad/s, ``(n,)``."""
        return np.sqrt((self._omega**2).sum(axis=1))

    def preload_springs(self, force: np.ndarray) -> None:
        """Finger springs (if any) deflected statically for a total grip force ``force``
        (N, ``(n,)``), the pads left where they are (:func:`compliance.preload`)."""
        if self._springs:
            compliance.preload(self._qpos, self._springs, force)

    def release_fingers(self, where: np.ndarray) -> None:
        """Where True, the gripper's joints go back to the keyframe's pose with the pads
        just touching the object (``SceneIndex.touch_qpos``), at rest."""
        ix = self.index
        touch = ix.touch_qpos if ix.touch_qpos is not None else self._qpos0
        for q, dq in self._release:
            self._qpos[:, q] = np.where(where, touch[q], self._qpos[:, q])
            self._qvel[:, dq] = np.where(where, 0.0, self._qvel[:, dq])

    def set_friction(self, mu_y: np.ndarray, mu_z: np.ndarray) -> None:
        """Writes every pad contact's coefficients for the next step, ``(n,)`` each: along
        the slip ``mu_z``, across it ``mu_y``
        (:func:`slipmj.gripper.friction.tangent_coefficients`); ``contacts: geoms``: the
        pad geoms' (isotropic) coefficient ``mu_z``."""
        ix = self.index
        if ix.pairs:
            pairs, along = self._pairs, ix.slip_index
            self.pair_friction[:, pairs, 1 - along] = mu_y[:, None]
            self.pair_friction[:, pairs, along] = mu_z[:, None]
        else:
            self.geom_friction[:, list(ix.pad_geoms), 0] = mu_z[:, None]

    def set_noslip_cap(self, near_stop: np.ndarray) -> None:
        """The noslip sweeps' cap per simulation: the scene's ``noslip_near_stop`` where
        ``near_stop`` (``(n,)`` bool), its ordinary cap elsewhere (if the scene has one)."""
        ix = self.index
        if ix.noslip_near_stop is not None and ix.noslip_sliding is not None:
            self._noslip_cap[:] = np.where(near_stop, ix.noslip_near_stop, ix.noslip_sliding)

    def set_impratio(self, stuck: np.ndarray) -> None:
        """The scene's impratio per simulation: ``impratio_stuck`` where stuck (if the
        scene's solver has one)."""
        ix = self.index
        if ix.impratio_stuck is not None:
            self._impratio[:] = np.where(stuck, ix.impratio_stuck, ix.impratio)


class BatchStepper(_Fields):
    """n simulations of ``model`` (its ``index``: :func:`slipmj.gripper.model.load`) in one
    ``mujoco.batch.Batch``; fields are live (n, ...) arrays (see ``_Fields``). :meth:`step`
    advances every simulation that has not failed by one timestep."""

    def __init__(
        self,
        model: mujoco.MjModel,
        index: sc.SceneIndex,
        params: PlantArrays,
        n: int,
        nthread: int,
    ):
        from mujoco import batch as mjbatch

        self.index = ix = index
        self.model = model
        self.batch = b = mjbatch.Batch(model, n, nthread=nthread)
        b.body(model.body(ix.object_body).name).mass = params.mass[:, None]
        if ix.free:  # a free object's inertia scales with its mass (it may turn)
            scale = (params.mass / model.body_mass[ix.object_body])[:, None]
            b.expand("body_inertia")[:, ix.object_body] = model.body_inertia[ix.object_body] * scale
        b.set_const()  # body_mass feeds invweight0, hence the constraint softness
        dynprm = b.expand("actuator_dynprm")
        for a in ix.grip:
            dynprm[:, a, 0] = params.tau
        if ix.pairs:
            self.pair_friction = b.expand("pair_friction")
        else:
            self.geom_friction = b.expand("geom_friction")
        if ix.impratio_stuck is not None:
            self._impratio = b.expand("opt.impratio")
        if ix.noslip_near_stop is not None:
            self._noslip_cap = b.expand("opt.noslip_iterations")
        # the outputs are bound before the reset: a batch copies out only the outputs
        # bound when it computes, and _bind reads the pads' positions at the keyframe
        outputs = {name: b.bind(name) for name in ("geom_xpos", "solver_niter")}
        b.reset(keyframe=ix.keyframe)
        self._time = b.bind("time")
        self._bind(
            b.bind("qpos"),
            b.bind("qvel"),
            b.bind("ctrl"),
            b.bind("act"),
            b.bind("qfrc_applied"),
            b.bind("actuator_force"),
            b.bind("sensordata"),
            outputs["geom_xpos"],
            outputs["solver_niter"],
        )
        self._setup_drive(params)
        self.failed = np.zeros(n, bool)
        self.stats = {"batch_steps": 0, "sim_steps": 0, "step_seconds": 0.0}

    def reset_clock(self):
        self._time[:] = 0.0

    def step(self, live: np.ndarray | None = None):
        """One timestep of every simulation, or of those where ``live`` (``(n,)`` bool)
        is True; a simulation that failed is not stepped again. ``stats`` counts the
        calls, the simulation-steps and the wall time inside MuJoCo (s)."""
        from mujoco import batch as mjbatch

        stats = self.stats
        self.apply_drive()
        t0 = time.perf_counter()
        try:
            if live is not None or self.failed.any():
                ids = np.flatnonzero(~self.failed if live is None else live & ~self.failed)
                stats["sim_steps"] += ids.size
                self.batch.step(ids=ids)
            else:
                stats["sim_steps"] += self.failed.size
                self.batch.step()
        except mjbatch.SimulationError as error:  # those keep their state; mark them
            self.failed[np.asarray(error.ids, int)] = True
        stats["step_seconds"] += time.perf_counter() - t0
        stats["batch_steps"] += 1

    def bad_warnings(self) -> np.ndarray:
        w = np.asarray(self.batch.warning)
        return (w[:, list(BAD_WARNINGS), 1] > 0).any(axis=1) | self.failed


class _OptionView:
    """``[:] = values`` on a model option, as a batch's expanded ``(1,)`` field."""

    def __init__(self, opt, name: str, kind=float):
        self.opt, self.name, self.kind = opt, name, kind

    def __setitem__(self, key, values) -> None:
        setattr(self.opt, self.name, self.kind(np.asarray(values).reshape(-1)[0]))


class SingleStepper(_Fields):
    """One simulation of ``model`` (its ``index``: :func:`slipmj.gripper.model.load`) on
    one ``MjData`` stepped with ``mj_step``; the same attributes as
    :class:`BatchStepper`, as ``(1,)`` views, and ``data`` / ``model`` for a viewer or a
    renderer. ``callback(model, data)`` runs after every step. The model is this run's
    own: its pair friction is rewritten every step."""

    def __init__(
        self, model: mujoco.MjModel, index: sc.SceneIndex, params: PlantArrays, callback=None
    ):
        self.index = ix = index
        self.model = m = model
        if ix.free:
            m.body_inertia[ix.object_body] *= params.mass[0] / m.body_mass[ix.object_body]
        m.body_mass[ix.object_body] = params.mass[0]
        self.data = d = mujoco.MjData(m)
        mujoco.mj_setConst(m, d)
        for a in ix.grip:
            m.actuator_dynprm[a, 0] = params.tau[0]
        self.pair_friction = m.pair_friction[None]
        self.geom_friction = m.geom_friction[None]
        self._impratio = _OptionView(m.opt, "impratio")
        self._noslip_cap = _OptionView(m.opt, "noslip_iterations", int)
        mujoco.mj_resetDataKeyframe(m, d, ix.keyframe)
        mujoco.mj_forward(m, d)  # as Batch.reset's default stage
        self._bind(
            d.qpos[None],
            d.qvel[None],
            d.ctrl[None],
            d.act[None],
            d.qfrc_applied[None],
            d.actuator_force[None],
            d.sensordata[None],
            d.geom_xpos[None],
            d.solver_niter[None],
        )
        self._setup_drive(params)
        self.callback = callback

    def reset_clock(self):
        self.data.time = 0.0

    def step(self, live: np.ndarray | None = None):
        """One timestep (``live``, if given, is ``[True]``: the loop steps only live runs)."""
        self.apply_drive()
        mujoco.mj_step(self.model, self.data)
        if self.callback is not None:
            self.callback(self.model, self.data)

    def bad_warnings(self) -> np.ndarray:
        return np.array([any(self.data.warning[w].number > 0 for w in BAD_WARNINGS)])
