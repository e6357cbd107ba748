"""What a MuJoCo run may choose about the gripper itself, beyond the paper's plant.

The :class:`~slipmj.core.plant.Plant` is the paper's plant, shared with the 1-D model. A
MuJoCo gripper has more to it: the mass of its fingers, how MuJoCo solves the pads'
contact friction, and the time step. :class:`GripperSettings` holds those three; the
model is built with them (:func:`slipmj.gripper.model.load_model`), and the simulation
functions, ``crossval`` and ``bench`` take one.

The two contact solvers (``CONTACT_SOLVERS``; models/gripper/README.md derives them):

* ``"noslip"`` (default): the main solver's friction is made so soft that it stays
  inside its cone (effective impratio 1e-6), so MuJoCo's velocity-level coupling of
  normal and friction force never acts; one noslip pass then computes the friction
  without softness on the pair's cone. The contact force equals the actuator force and
  the results do not depend on the finger mass: Coulomb friction, in MuJoCo's contacts.
* ``"coupled"``: MuJoCo's standard hard elliptic-cone friction (effective impratio 100,
  noslip_iterations 20). A sliding contact is pushed apart at about mu times its slip
  speed, so force-controlled fingers bounce and the normal force chatters; how far the
  results move from Coulomb's grows with the finger mass (``slipmj crossval
  --finger-mass ... --contact coupled`` measures it).
* ``"soft"``: pads of a stated normal ``pad_stiffness`` (N/m) and ``pad_damping`` (N s/m),
  the realism ladder's rung L1 (docs/ladder.md), with Coulomb friction: the pads' friction
  rows get a damping the step resolves (``b dt = 1``) and the scene's noslip recipe
  computes the friction without softness, so a held object does not creep and the
  normal force is the pad's spring-damper (:mod:`slipmj.gripper.soft_contact`).
* ``"soft-regularised"``: the same pads with MuJoCo's regularised friction (no noslip
  pass, effective impratio 1, the friction rows reusing the normal row's damping, which
  no step resolves): a held object creeps at ``W / (n c)`` (34.7 mm/s for the 1 kg bar on
  the default pad) at any squeeze, and the normal force chatters. That is a property of
  MuJoCo's regularisation at this damping, not of soft fingers; kept to show what the
  regularised model does (modeling.rst, "Slow slippage").
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from slipmj.errors import InputError
from slipmj.gripper.friction import MU_Y_FACTOR
from slipmj.gripper.soft_contact import (
    DEFAULT_PAD_STIFFNESS,
    REGULARISED,
    RESOLVED,
    critical_damping,
)

#: Each finger's mass in gripper.xml (kg).
DEFAULT_FINGER_MASS = 0.05  # (kg)


@dataclass(frozen=True)
class ContactSolver:
    """MuJoCo solver options of one way to solve the pads' contact friction.

    Attributes:
      impratio: MJCF's ``option/impratio`` (-). MuJoCo softens a pair's slip (z) friction
        rows by ``(mu_y / mu_z)^2`` = ``MU_Y_FACTOR``^2 = 100 beyond it, so their
        effective impratio (the ratio of the normal row's softness to theirs) is
        ``impratio / 100`` (:attr:`effective_impratio`).
      noslip_iterations: noslip passes per step (-).
    """

    impratio: float
    noslip_iterations: int

    @property
    def effective_impratio(self) -> float:
        return self.impratio / MU_Y_FACTOR**2


CONTACT_SOLVERS = {
    "noslip": ContactSolver(impratio=1e-4, noslip_iterations=1),  # effective 1e-6
    "coupled": ContactSolver(impratio=1e4, noslip_iterations=20),  # effective 100
    "soft": ContactSolver(impratio=1e-4, noslip_iterations=1),  # noslip's, + the soft pads
    "soft-regularised": ContactSolver(impratio=1e2, noslip_iterations=0),  # effective 1
}
#: The contact solvers that take the pads' stiffness and damping.
SOFT_CONTACTS = ("soft", "soft-regularised")


#: Where the controller's slip velocity comes from (GripperSettings.slip_sensor):
#: "state": the object's velocity relative to the pads, from qvel through the scene;
#: "tactile": the scene's MuJoCo tactile sensors (slipmj.gripper.tactile).
SLIP_SENSORS = ("state", "tactile")


def _positive(x) -> bool:
    return not isinstance(x, bool) and isinstance(x, (int, float)) and math.isfinite(x) and x > 0


@dataclass(frozen=True)
class GripperSettings:
    """The gripper's own choices for a MuJoCo run (validated on construction).

    Attributes:
      finger_mass: mass of each finger, kg (> 0).
      contact: a name of ``CONTACT_SOLVERS``: "noslip" (Coulomb), "coupled" (MuJoCo's
        standard friction, with its finger-mass-dependent chatter), "soft" (pads of a
        stated stiffness and damping, Coulomb friction) or "soft-regularised" (the same
        pads, MuJoCo's regularised friction: a held object creeps).
      timestep: physics = control step, s, or None for the scene's 1e-3 s.
      scene: the scene (:mod:`slipmj.gripper.scene`): a shipped scene's short name
        (``slipmj scenes`` lists them) or a description / MJCF file; default the bar.
      pad_stiffness: with a soft contact (``SOFT_CONTACTS``), each pad's normal
        stiffness, N/m (> 0), or None for ``DEFAULT_PAD_STIFFNESS`` (1e5 N/m); refused
        with another contact.
      pad_damping: with a soft contact, each pad's damping, N s/m (>= 0), or None for
        critical damping of the finger's mass, 2 sqrt(k m_finger); refused otherwise.
      slip_sensor: where the controller reads the slip velocity (``SLIP_SENSORS``):
        "state" (the object's velocity relative to the pads) or "tactile" (the scene's
        MuJoCo tactile sensors; a scene without them is refused).
      control_period: s, or None = the controller runs every physics step. Otherwise it
        samples the slip every ``control_period`` (a whole number of timesteps, else
        refused) and its output is held until the next sample (zero-order hold; the
        command from the sample at t_k acts from t_k to t_k + control_period: the one
        sample of delay of a digital loop, as the per-step loop's one step).
      com_offset: m; a free object's centre of mass moved by this much in the pad plane,
        perpendicular to the slip (gravity then twists it between the pads); refused on
        a slide-joint object.
      finger_stiffness: N/m, or None = rigid fingers. A spring of this stiffness between
        each pad and the finger carriage its actuator drives (slipmj.gripper.compliance;
        scenes whose pad bodies are welded to a sliding carriage, e.g. ``patch``).
    """

    finger_mass: float = DEFAULT_FINGER_MASS
    contact: str = "noslip"
    timestep: float | None = None
    scene: str = "bar"
    pad_stiffness: float | None = None
    pad_damping: float | None = None
    slip_sensor: str = "state"
    control_period: float | None = None
    com_offset: float = 0.0
    finger_stiffness: float | None = None

    def __post_init__(self):
        m = self.finger_mass
        if (
            isinstance(m, bool)
            or not isinstance(m, (int, float))
            or not (math.isfinite(m) and m > 0)
        ):
            raise InputError(f"finger_mass: expected a number > 0 kg, got {m!r}")
        object.__setattr__(self, "finger_mass", float(m))
        if self.contact not in CONTACT_SOLVERS:
            raise InputError(
                f"contact: expected one of {', '.join(CONTACT_SOLVERS)}, got {self.contact!r}"
            )
        dt = self.timestep
        if dt is not None:
            if (
                isinstance(dt, bool)
                or not isinstance(dt, (int, float))
                or not (math.isfinite(dt) and dt > 0)
            ):
                raise InputError(f"timestep: expected a number > 0 s, got {dt!r}")
            object.__setattr__(self, "timestep", float(dt))
        if not isinstance(self.scene, str) or not self.scene:
            object.__setattr__(self, "scene", str(self.scene))
        for name, least in (("pad_stiffness", "> 0 N/m"), ("pad_damping", ">= 0 N s/m")):
            value = getattr(self, name)
            if value is None:
                continue
            if self.contact not in SOFT_CONTACTS:
                raise InputError(
                    f"{name}: expected only with contact {' or '.join(SOFT_CONTACTS)} "
                    f"(the pads of contact {self.contact!r} are rigid), got {value!r}"
                )
            ok = (
                not isinstance(value, bool)
                and isinstance(value, (int, float))
                and math.isfinite(value)
                and (value > 0 if name == "pad_stiffness" else value >= 0)
            )
            if not ok:
                raise InputError(f"{name}: expected a number {least}, got {value!r}")
            object.__setattr__(self, name, float(value))
        if self.slip_sensor not in SLIP_SENSORS:
            raise InputError(
                f"slip_sensor: expected one of {', '.join(SLIP_SENSORS)}, got {self.slip_sensor!r}"
            )
        for name, low in (("control_period", "> 0 s"), ("finger_stiffness", "> 0 N/m")):
            value = getattr(self, name)
            if value is not None:
                if not _positive(value):
                    raise InputError(f"{name}: expected a number {low} or null, got {value!r}")
                object.__setattr__(self, name, float(value))
        c = self.com_offset
        if isinstance(c, bool) or not isinstance(c, (int, float)) or not math.isfinite(c):
            raise InputError(f"com_offset: expected a number of metres, got {c!r}")
        object.__setattr__(self, "com_offset", float(c))

    @property
    def rigid(self) -> bool:
        """The fingers are rigid (no ``finger_stiffness``)."""
        return self.finger_stiffness is None

    def control_steps(self, timestep: float) -> int:
        """Physics steps per control sample at ``timestep`` s (1 without
        ``control_period``); refuses a period that is not a whole number of steps."""
        if self.control_period is None:
            return 1
        ratio = self.control_period / timestep
        steps = int(round(ratio))
        if steps < 1 or abs(ratio - steps) > 1e-9 * steps:
            raise InputError(
                f"control_period: expected a whole multiple of the timestep "
                f"{timestep:g} s, got {self.control_period:g} s ({ratio:.6g} steps)"
            )
        return steps

    @property
    def solver(self) -> ContactSolver:
        return CONTACT_SOLVERS[self.contact]

    @property
    def soft(self) -> bool:
        """True where the pads are a stated spring-damper (``SOFT_CONTACTS``)."""
        return self.contact in SOFT_CONTACTS

    @property
    def pad_friction(self) -> str:
        """How a soft pad's friction rows are solved: ``soft_contact.RESOLVED`` for
        "soft", ``soft_contact.REGULARISED`` for "soft-regularised"."""
        return RESOLVED if self.contact == "soft" else REGULARISED

    def pad(self) -> tuple[float, float]:
        """The pads' (stiffness N/m, damping N s/m) with the defaults filled in."""
        k = DEFAULT_PAD_STIFFNESS if self.pad_stiffness is None else self.pad_stiffness
        c = critical_damping(k, self.finger_mass) if self.pad_damping is None else self.pad_damping
        return k, c

    def replace(self, **changes) -> GripperSettings:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def with_timestep(self, timestep: float | None) -> GripperSettings:
        """These settings, with ``timestep`` if it is not None (an explicit argument
        wins over the settings' own)."""
        return self if timestep is None else self.replace(timestep=timestep)
