"""How slipmj drives a gripper's actuators so that the pads press a commanded total force.

The controller asks for the pads' total normal force ``u`` (N). The scene's force map
(:mod:`slipmj.gripper.force_map`) says what the grip actuators' forces ``e_i`` must be
(each its share ``s_i`` of a common ``x``, ``N = (a . s) x + b + c . t``); this module
turns those forces into each actuator's ``ctrl``, whatever kind of actuator it is, as long
as MuJoCo's law for it is affine (``gaintype fixed``, ``biastype none`` or ``affine``):

    force = clip(gain * x + bias_0 + bias_1 * length + bias_2 * velocity, forcerange),

``x`` its ``ctrl`` (clipped to ``ctrlrange``), or its activation with ``dyntype
filterexact``. A force actuator (``bias_1 = bias_2 = 0``) gets ``ctrl = (e - bias_0) /
gain``; a position servo (``bias_1 = -kp``, ``bias_2 = -kv``) gets the target that makes
its force ``e`` at the current length and velocity, set every physics step (its force is
computed from the state the step starts from, which is the state read: exact). Its
``ctrlrange`` then bounds the force it can apply (a servo whose target range ends at
"closed" squeezes at most ``kp`` times its distance to it): a command beyond it is clamped
and the run marked saturated.

**The actuator lag** (the paper's ``T_act``): an actuator with ``dyntype filterexact`` is
lagged by MuJoCo (slipmj writes ``dynprm`` per simulation). One without dynamics (a
position servo as Menagerie writes them) is lagged here, with MuJoCo's own exact update
``f <- f + (e - f) (1 - exp(-dt / T))`` on its force before the target is set, so both
kinds follow ``T f' = e - f`` the same way (``actearly``: the force of a step is the
state at its end).

A scene may also ask for a position servo to be replaced at load by a force actuator on
the same transmission (``drive: force``, :func:`to_force_actuator`): its ``forcerange``
becomes the new ``ctrlrange``.

Units: N or N m (the transmission's), m or rad, s.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

#: How a grip actuator is driven (the scene description's ``grip[i].drive``).
DRIVES = ("target", "force")


@dataclass(frozen=True)
class ActuatorLaw:
    """MuJoCo's affine law of one grip actuator (module doc).

    Attributes:
      actuator: its id.
      gain: ``gainprm[0]`` (force per unit of ctrl).
      bias: ``biasprm[0:3]``: constant, per unit length, per unit velocity.
      ctrl_range, force_range: ``(lo, hi)``, or None where unlimited.
      filtered: MuJoCo lags it (``dyntype filterexact``); else slipmj does.
      act_adr: its activation's address, or -1.
    """

    actuator: int
    gain: float
    bias: tuple[float, float, float]
    ctrl_range: tuple[float, float] | None
    force_range: tuple[float, float] | None
    filtered: bool
    act_adr: int

    @property
    def servo(self) -> bool:
        """Its force depends on its length or velocity (a position or velocity servo)."""
        return self.bias[1] != 0.0 or self.bias[2] != 0.0

    def reach(self, length: float, velocity: float = 0.0) -> tuple[float, float]:
        """The least and largest force it can apply at this length and velocity (ctrl
        over its range, then the force range)."""
        lo, hi = -np.inf, np.inf
        if self.ctrl_range is not None:
            ends = [self.force_of(c, length, velocity) for c in self.ctrl_range]
            lo, hi = min(ends), max(ends)
        if self.force_range is not None:
            lo, hi = max(lo, self.force_range[0]), min(hi, self.force_range[1])
        return lo, hi

    def force_of(self, x, length, velocity):
        """``gain x + bias_0 + bias_1 length + bias_2 velocity`` (before clipping)."""
        b0, b1, b2 = self.bias
        return self.gain * np.asarray(x) + b0 + b1 * np.asarray(length) + b2 * np.asarray(velocity)

    def ctrl_for(self, force, length, velocity):
        """The ``ctrl`` (or activation) that makes its force ``force``."""
        b0, b1, b2 = self.bias
        return (np.asarray(force) - b0 - b1 * np.asarray(length) - b2 * np.asarray(velocity)) / (
            self.gain
        )

    def describe(self) -> str:
        """One phrase for ``slipmj scenes`` and ``slipmj import``."""
        kind = (
            f"position servo (kp {-self.bias[1]:g}, kv {-self.bias[2]:g})"
            if self.servo
            else "force actuator"
        )
        limits = []
        if self.force_range is not None:
            limits.append(f"forcerange {self.force_range[0]:g}..{self.force_range[1]:g}")
        if self.ctrl_range is not None:
            limits.append(f"ctrlrange {self.ctrl_range[0]:g}..{self.ctrl_range[1]:g}")
        return kind + (f", {', '.join(limits)}" if limits else "")


class LawError(ValueError):
    """An actuator whose law slipmj cannot invert; the message is the reason."""


def law_of(model: mujoco.MjModel, a: int) -> ActuatorLaw:
    """The affine law of actuator ``a``; raises LawError where it is not affine."""
    gaintype = mujoco.mjtGain(int(model.actuator_gaintype[a]))
    biastype = mujoco.mjtBias(int(model.actuator_biastype[a]))
    dyntype = mujoco.mjtDyn(int(model.actuator_dyntype[a]))
    if gaintype != mujoco.mjtGain.mjGAIN_FIXED:
        raise LawError(f"its gain is {gaintype.name[7:].lower()}, expected fixed")
    if biastype not in (mujoco.mjtBias.mjBIAS_NONE, mujoco.mjtBias.mjBIAS_AFFINE):
        raise LawError(f"its bias is {biastype.name[7:].lower()}, expected none or affine")
    if dyntype not in (mujoco.mjtDyn.mjDYN_NONE, mujoco.mjtDyn.mjDYN_FILTEREXACT):
        raise LawError(
            f"its dynamics are {dyntype.name[6:].lower()}, expected none or filterexact "
            "(slipmj lags the force itself)"
        )
    gain = float(model.actuator_gainprm[a, 0])
    if gain == 0.0:
        raise LawError("its gain is 0: no ctrl changes its force")
    bias = (0.0, 0.0, 0.0)
    if biastype == mujoco.mjtBias.mjBIAS_AFFINE:
        bias = tuple(float(x) for x in model.actuator_biasprm[a, :3])  # type: ignore[assignment]
    filtered = dyntype == mujoco.mjtDyn.mjDYN_FILTEREXACT
    if filtered and (bias[1] or bias[2]):
        raise LawError(
            "it is a servo with a time constant (filterexact and a length or velocity "
            "bias): remove the time constant (slipmj lags the force itself) or give "
            "drive: force"
        )
    if filtered and not model.actuator_actearly[a]:
        raise LawError('its filterexact activation acts a step late: give it actearly="true"')
    ctrl = tuple(float(x) for x in model.actuator_ctrlrange[a])
    force = tuple(float(x) for x in model.actuator_forcerange[a])
    return ActuatorLaw(
        actuator=a,
        gain=gain,
        bias=bias,
        ctrl_range=ctrl if model.actuator_ctrllimited[a] else None,  # type: ignore[arg-type]
        force_range=force if model.actuator_forcelimited[a] else None,  # type: ignore[arg-type]
        filtered=filtered,
        act_adr=int(model.actuator_actadr[a]),
    )


def to_force_actuator(actuator: mujoco.MjsActuator) -> None:
    """Turns a spec's actuator into a force actuator on the same transmission (``drive:
    force``): gain 1, no bias, ``filterexact`` (the lag; ``dynprm`` 0 = none) with
    ``actearly``, its ``forcerange`` as the ``ctrlrange``. Raises LawError if it has no
    force range (a servo without one has no force limit to keep)."""
    lo, hi = (float(x) for x in actuator.forcerange)
    limited = actuator.forcelimited
    if limited == mujoco.mjtLimited.mjLIMITED_FALSE or not hi > lo:
        raise LawError("drive: force needs the actuator's forcerange (its force limits)")
    actuator.gaintype = mujoco.mjtGain.mjGAIN_FIXED
    actuator.gainprm = [1.0] + [0.0] * (len(actuator.gainprm) - 1)
    actuator.biastype = mujoco.mjtBias.mjBIAS_NONE
    actuator.biasprm = [0.0] * len(actuator.biasprm)
    actuator.dyntype = mujoco.mjtDyn.mjDYN_FILTEREXACT
    actuator.dynprm = [0.0] * len(actuator.dynprm)
    actuator.actearly = True
    actuator.ctrlrange = [lo, hi]
    actuator.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE


def lag_factor(tau, dt: float):
    """MuJoCo's filterexact step: the share of the gap closed in one step (-), 1 for no
    lag (MuJoCo clamps a time constant of 0 to 1e-15 s)."""
    tau = np.maximum(np.asarray(tau, float), mujoco.mjMINVAL)
    return 1.0 - np.exp(-dt / tau)


class GripDrive:
    """The grip actuators of one scene driven by the pads' total normal force, vectorised
    over ``n`` simulations (module doc).

    ``N = effort_gain . e + offset + sum_p slip_gain[p] t_p`` (the force map,
    :class:`~slipmj.gripper.force_map.ForceMap`, per simulation, with ``t_p`` each pad's
    friction on the object along the slip) with each actuator's force ``e_i = share_i x``.
    Arrays: ``effort_gain`` ``(n, ngrip)``, ``offset`` ``(n,)``, ``slip_gain`` ``(n,
    npad)``, loads ``t`` ``(n, npad)`` (N).
    """

    def __init__(self, laws, shares, force_map, n: int, slip):
        self.laws = tuple(laws)
        self.shares = np.asarray(shares, float)
        self.effort_gain = np.tile(np.asarray(force_map.effort_gain, float), (n, 1))
        self.offset = np.full(n, float(force_map.offset))
        along = np.asarray(force_map.load_gain, float) @ np.asarray(slip, float)
        self.slip_gain = np.tile(along, (n, 1))

    def set_map(self, i: int, force_map, slip) -> None:
        """Simulation ``i``'s force map, recomputed at its pose."""
        self.effort_gain[i] = force_map.effort_gain
        self.offset[i] = force_map.offset
        self.slip_gain[i] = np.asarray(force_map.load_gain, float) @ np.asarray(slip, float)

    def _loaded(self, loads) -> np.ndarray:
        return np.einsum("np,np->n", self.slip_gain, loads)

    def efforts(self, total, loads) -> np.ndarray:
        """The actuators' forces ``(n, ngrip)`` that make the pads press ``total`` (N,
        ``(n,)``) while they hold the object with ``loads`` along the slip."""
        per_x = self.effort_gain @ self.shares
        x = (np.asarray(total, float) - self.offset - self._loaded(loads)) / per_x
        return x[:, None] * self.shares

    def total(self, forces, loads) -> np.ndarray:
        """The pads' total normal force (N, ``(n,)``) of actuator forces ``(n, ngrip)``."""
        return np.einsum("ng,ng->n", self.effort_gain, forces) + self.offset + self._loaded(loads)

    def limits(self, lengths, velocities=None) -> tuple[np.ndarray, np.ndarray]:
        """The least and largest total pad force (N, ``(n,)``) the actuators can apply at
        these lengths (``(n, ngrip)``), without friction."""
        n = self.offset.shape[0]
        x_lo, x_hi = np.full(n, -np.inf), np.full(n, np.inf)
        velocities = np.zeros_like(lengths) if velocities is None else velocities
        for i, (law, share) in enumerate(zip(self.laws, self.shares)):
            for k in range(n):
                lo, hi = law.reach(float(lengths[k, i]), float(velocities[k, i]))
                x_lo[k] = max(x_lo[k], lo / share)
                x_hi[k] = min(x_hi[k], hi / share)
        per_x = self.effort_gain @ self.shares
        ends = np.stack([per_x * x_lo, per_x * x_hi])
        with np.errstate(invalid="ignore"):  # inf * 0
            ends = np.where(np.isnan(ends), 0.0, ends)
        return ends.min(axis=0) + self.offset, ends.max(axis=0) + self.offset
