"""Slip-suppression controllers: linear PI and monotonic PI (MPI).

Both controllers map the *measured* slip velocity ``v`` (m/s, positive = slipping
along gravity) to a commanded normal (grip) force (N):

    h' = v                        (integral of the measured slip velocity, m)
    p  = K_I h + K_P v            (the PI law, paper eqs. 8-9, N)
    PI : f = max(p, 0)
    MPI: f = max(max_{s <= t} p(s), 0)   (the force never decreases)

Gains are arrays of shape ``(n,)``: one controller object drives ``n`` simulations
at once, which is how a gain sweep runs in both the 1-D model and MuJoCo.

Two ways to use the same law:

* Continuous time (the 1-D integrator): the plant integrates ``h`` itself and asks
  :meth:`PIController.law` and :meth:`PIController.command` for the force.
* Discrete time (MuJoCo, a real gripper): :meth:`PIController.reset` then
  :meth:`PIController.step` once per control period; the object keeps ``integral``
  and ``peak`` as explicit state.

The discrete form is the :class:`SlipController` protocol: any class with ``reset`` and
``step`` on ``(n,)`` arrays, built as ``Class(kp=..., ki=..., **params)``, runs in both
models (:mod:`slipmj.core.user_controllers` loads a user's class by name).
"""

from __future__ import annotations

from enum import Enum
from typing import Protocol, runtime_checkable

import numpy as np

from slipmj.errors import InputError


class ControllerKind(str, Enum):
    """The two control laws of the paper."""

    PI = "pi"
    MPI = "mpi"

    @property
    def label(self) -> str:
        """How figures and tables name it: "PI", "MPI"."""
        return self.value.upper()


@runtime_checkable
class SlipController(Protocol):
    """What slipmj needs of a slip controller, in the 1-D model and in MuJoCo alike.

    A controller drives ``n`` simulations at once. It is built as
    ``Class(kp=kp, ki=ki, **params)`` with ``kp`` (N s/m) and ``ki`` (N/m) float arrays of
    shape ``(n,)`` (a controller may ignore them) and the experiment's ``params``, and has
    two methods, each taking the *measured* slip velocity (m/s, positive = slipping along
    gravity) of every simulation, ``(n,)``, and returning the commanded total normal force
    (N), ``(n,)`` finite:

    * ``reset(velocity)``: clears the state at t = 0 and returns the first command (the
      fingers apply it at t = 0, through the actuator's lag if there is one);
    * ``step(velocity, dt)``: advances the state by one control period ``dt`` (s) and
      returns the command held over the next period.

    The gripper only pushes: a negative command is applied as 0 N. :class:`PIController`
    follows this protocol; ``examples/user_pi.py`` is the same law written outside the
    package.
    """

    def reset(self, velocity: np.ndarray) -> np.ndarray: ...

    def step(self, velocity: np.ndarray, dt: float) -> np.ndarray: ...


def gain_arrays(kp, ki, *, check_values: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """The gains as two new float arrays of one shape ``(n,)``, from scalars or arrays.

    Raises InputError for any other shape and, with ``check_values``, for gains that are
    not finite or negative (the laws of this module need K_P, K_I >= 0; a user's
    controller may take any value).
    """
    kp = np.atleast_1d(np.asarray(kp, dtype=float))
    ki = np.atleast_1d(np.asarray(ki, dtype=float))
    kp, ki = (np.array(g) for g in np.broadcast_arrays(kp, ki))
    if kp.ndim != 1:
        raise InputError(f"gains: expected scalars or 1-D arrays, got shape {kp.shape}")
    if check_values:
        if not (np.all(np.isfinite(kp)) and np.all(np.isfinite(ki))):
            raise InputError("gains: expected finite numbers")
        if np.any(kp < 0) or np.any(ki < 0):
            raise InputError("gains: expected values >= 0 (kp in N s/m, ki in N/m)")
    return kp, ki


class PIController:
    """PI (``monotonic=False``) or MPI (``monotonic=True``) slip controller.

    Args:
      kp: proportional gains K_P, N s/m, scalar or shape ``(n,)``, each >= 0.
      ki: integral gains K_I, N/m, scalar or shape ``(n,)``, each >= 0.
      monotonic: True for MPI (the commanded force is the running maximum).

    State (after :meth:`reset`), each of shape ``(n,)``:
      integral: h, the integral of the measured slip velocity, m.
      peak: running maximum of the PI output p, N (used by MPI only).
      last_velocity: the previous measured velocity, m/s (trapezoidal integral).
    """

    def __init__(self, kp, ki, *, monotonic: bool = False):
        self.kp, self.ki = gain_arrays(kp, ki)
        self.monotonic = bool(monotonic)
        n = self.kp.shape[0]
        self.integral = np.zeros(n)
        self.peak = np.full(n, -np.inf)
        self.last_velocity = np.zeros(n)

    @classmethod
    def of_kind(cls, kind: ControllerKind | str, kp, ki) -> PIController:
        """Builds the controller named ``kind`` ("pi" or "mpi")."""
        kind = ControllerKind(kind)
        return cls(kp, ki, monotonic=kind is ControllerKind.MPI)

    @property
    def kind(self) -> ControllerKind:
        return ControllerKind.MPI if self.monotonic else ControllerKind.PI

    @property
    def n(self) -> int:
        """Number of simulations (gain pairs) this controller drives."""
        return self.kp.shape[0]

    # -- the law itself, shared by the continuous and discrete forms ---------------

    def law(self, integral, velocity):
        """Raw PI output p = K_I h + K_P v, N (may be negative)."""
        return self.ki * integral + self.kp * velocity

    def command(self, raw, peak):
        """Commanded force from the raw PI output and its running maximum, N.

        PI ignores ``peak``; MPI commands ``max(peak, raw)``. Both clamp at 0 because
        a gripper can only push.
        """
        if self.monotonic:
            raw = np.maximum(raw, peak)
        return np.maximum(raw, 0.0)

    # -- discrete-time use (MuJoCo, hardware) ---------------------------------------

    def reset(self, velocity=0.0) -> np.ndarray:
        """Clears the state and returns the first command for ``velocity`` (m/s).

        The integral starts at 0, so the first command is ``K_P v``: the fingers
        already squeeze with the controller's first output at t = 0.
        """
        velocity = np.broadcast_to(np.asarray(velocity, dtype=float), (self.n,))
        self.integral = np.zeros(self.n)
        self.last_velocity = velocity.copy()
        raw = self.law(self.integral, velocity)
        self.peak = raw.copy()
        return self.command(raw, self.peak)

    def step(self, velocity, dt: float) -> np.ndarray:
        """Advances the state by ``dt`` seconds and returns the new command, N.

        Args:
          velocity: measured slip velocity at the end of the period, m/s, ``(n,)``.
          dt: control period, s.

        The integral uses the trapezoidal rule between the previous and the current
        sample, second-order accurate in ``dt``.
        """
        velocity = np.broadcast_to(np.asarray(velocity, dtype=float), (self.n,))
        self.integral = self.integral + 0.5 * dt * (self.last_velocity + velocity)
        self.last_velocity = velocity.copy()
        raw = self.law(self.integral, velocity)
        self.peak = np.maximum(self.peak, raw)
        return self.command(raw, self.peak)
