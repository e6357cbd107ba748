"""What a MuJoCo run may choose about the gripper itself, beyond the paper's plant.

The :class:`~slipmj.core.plant.Plant` is the paper's plant, shared with the 1-D model. A
MuJoCo gripper has more to it: the mass of its fingers, how MuJoCo solves the pads'
contact friction, the time step, the scene, and the realism ladder's mechanisms
(docs/ladder-physics.md). :class:`GripperSettings` holds them; the model is built with
them (:func:`slipmj.gripper.model.load_model`), and the simulation functions,
``crossval`` and ``bench`` take one.

This is the one definition of each setting. Its field carries a
:class:`~slipmj.core.quantity.Quantity` (unit, range, what None means, help text), and
from it are made: the experiment file's ``gripper:`` block
(:mod:`slipmj.experiments.schema.models`), the ``slipmj simulate`` options
(:func:`slipmj.cli.options.add_gripper_options`), the experiment-file reference
(docs/gen_reference.py) and the check of every rung of the realism ladder
(:mod:`slipmj.ladder.rungs`, whose rungs are GripperSettings values).

**Adding a setting** is one field here: ``name: type = field(default, unit, help, ...)``
with its range (``low``, ``low_open``, ``integer``, ``choices``), ``none="what None
means"`` if it may be None and ``only_with=(other_field, values)`` if it applies only
beside some values of another setting. The schema, the command line and the reference
then know it; what remains is the code that reads ``settings.name`` (the model's edits in
:func:`slipmj.gripper.model.apply_settings`, the loop) and a line in the CHANGELOG. A
setting that changes results must also reach the chunk keys
(:func:`slipmj.experiments.chunks.model_key` hashes every field).

The contact solvers (``CONTACTS``); their MuJoCo options are each scene's own, in its
description's ``solvers:`` (the bar's: slipmj/models/gripper/scene.yaml; its README
derives them), the one place those numbers are written:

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
* ``"soft"``: MuJoCo's standard soft contact, the realism ladder's rung L1
  (docs/ladder.md): no noslip pass, effective impratio 1 (MuJoCo's default), and the pads'
  solref/solimp from a stated ``pad_stiffness`` (N/m) and ``pad_damping`` (N s/m)
  (:mod:`slipmj.gripper.soft_contact` derives the conversion). The normal force is a
  spring-damper's, so it chatters, and a held object creeps.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from slipmj.core.quantity import Quantity, checked, field, quantities
from slipmj.errors import InputError
from slipmj.gripper.soft_contact import DEFAULT_PAD_STIFFNESS, critical_damping

#: Each finger's mass in gripper.xml (kg).
DEFAULT_FINGER_MASS = 0.05  # (kg)
#: The ways to solve the pads' contact friction (module doc); the first is the default.
CONTACTS = ("noslip", "coupled", "soft")
#: The contact solvers that take the pads' stiffness and damping.
SOFT_CONTACTS = ("soft",)
#: Where the controller's slip velocity comes from (the first is the default):
#: "state": the object's velocity relative to the pads, from qvel through the scene;
#: "tactile": the scene's MuJoCo tactile sensors (slipmj.gripper.tactile).
SLIP_SENSORS = ("state", "tactile")


@dataclass(frozen=True)
class GripperSettings:
    """The gripper's own choices for a MuJoCo run, each checked on construction against
    its :class:`~slipmj.core.quantity.Quantity` (:data:`SETTINGS`); a bad value raises
    :class:`~slipmj.errors.FieldError` (``finger_mass: expected a value > 0 kg, got -1``).

    ``control_period`` also has to be a whole number of timesteps: the timestep is known
    only once the model is built, so :meth:`control_steps` refuses it then.
    """

    finger_mass: float = field(
        DEFAULT_FINGER_MASS, "kg", "each finger's mass", low=0, low_open=True
    )
    contact: str = field(
        CONTACTS[0],
        "",
        "contact solver: noslip (Coulomb friction), coupled (MuJoCo's standard friction, "
        "chatters more with heavier fingers) or soft (MuJoCo's soft contact, pads of "
        "pad_stiffness: needs a 2.5e-4 s step; docs/ladder.md)",
        choices=CONTACTS,
    )
    timestep: float | None = field(
        None,
        "s",
        "physics = control step",
        low=0,
        low_open=True,
        none="the scene's, 1 ms",
    )
    scene: str = field(
        "bar",
        "",
        "a shipped scene (slipmj scenes lists them) or a scene description .yaml / its MJCF .xml",
        text=True,
    )
    slip_sensor: str = field(
        SLIP_SENSORS[0],
        "",
        "where the controller reads the slip: state (the object's velocity relative to "
        "the pads) or tactile (the scene's MuJoCo tactile sensors; a scene without them "
        "is refused)",
        choices=SLIP_SENSORS,
    )
    control_period: float | None = field(
        None,
        "s",
        "controller sample period, a whole number of timesteps; its output is held until "
        "the next sample (zero-order hold, one sample of delay)",
        low=0,
        low_open=True,
        none="every step",
    )
    com_offset: float = field(
        0.0,
        "m",
        "free object: centre of mass moved across the slip in the pad plane (gravity "
        "then twists it between the pads)",
    )
    finger_stiffness: float | None = field(
        None,
        "N/m",
        "a spring of this stiffness between each pad and the finger carriage its "
        "actuator drives (slipmj.gripper.compliance; scenes such as patch)",
        low=0,
        low_open=True,
        none="rigid fingers",
    )
    pad_stiffness: float | None = field(
        None,
        "N/m",
        "contact soft: each pad's normal stiffness",
        low=0,
        low_open=True,
        none=f"{DEFAULT_PAD_STIFFNESS:g} N/m",
        only_with=("contact", SOFT_CONTACTS),
    )
    pad_damping: float | None = field(
        None,
        "N s/m",
        "contact soft: each pad's damping",
        low=0,
        none="critical damping of the finger's mass, 2 sqrt(k m_finger)",
        only_with=("contact", SOFT_CONTACTS),
    )

    def __post_init__(self):
        checked(self)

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
    def soft(self) -> bool:
        """True where the pads are a stated spring-damper (``contact="soft"``)."""
        return self.contact in SOFT_CONTACTS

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


#: Setting name -> its Quantity, in field order: what the schema, the command line and
#: the reference are made from.
SETTINGS: dict[str, Quantity] = quantities(GripperSettings)
