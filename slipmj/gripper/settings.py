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
from dataclasses import dataclass

from slipmj.core.quantity import Quantity, checked, field, quantities
from slipmj.errors import InputError
from slipmj.gripper.soft_contact import (
    DEFAULT_PAD_STIFFNESS,
    REGULARISED,
    RESOLVED,
    critical_damping,
)

#: Each finger's mass in the bar gripper's gripper.xml (kg); a run keeps the model's own
#: finger masses unless ``finger_mass`` is given.
DEFAULT_FINGER_MASS = 0.05  # (kg)
#: The ways to solve the pads' contact friction (module doc); the first is the default.
CONTACTS = ("noslip", "coupled", "soft", "soft-regularised")
#: The contact solvers that take the pads' stiffness and damping.
SOFT_CONTACTS = ("soft", "soft-regularised")
#: How hard MuJoCo's solvers work (the first is the default): "shipped", the scene's
#: options; "tight", the solver-sensitivity check's (:data:`TIGHT`).
SOLVERS = ("shipped", "tight")
#: Where the controller's slip velocity comes from (the first is the default):
#: "state": the object's velocity relative to the pads, from qvel through the scene;
#: "tactile": the scene's MuJoCo tactile sensors (slipmj.gripper.tactile).
SLIP_SENSORS = ("state", "tactile")


@dataclass(frozen=True)
class TightSolver:
    """The solver-sensitivity check's solver (``solver="tight"``): a finding of a MuJoCo
    run must hold with more iterations, a smaller tolerance and half the step.

    Attributes:
      iterations: factor on the main solver's iterations (-).
      tolerance: the main solver's tolerance (-).
      noslip_iterations: factor on the scene's noslip passes (-; none stay none: adding a
        noslip pass would change the contact model, not its convergence).
      noslip_tolerance: noslip's tolerance (-).
      step: factor on the time step of the check (-; applied by :meth:`tightened`, the
        timestep being its own setting).
    """

    iterations: int = 10
    tolerance: float = 1e-12
    noslip_iterations: int = 10
    noslip_tolerance: float = 1e-12
    step: float = 0.5


#: The solver-sensitivity check's numbers, in this one place.
TIGHT = TightSolver()


@dataclass(frozen=True)
class GripperSettings:
    """The gripper's own choices for a MuJoCo run, each checked on construction against
    its :class:`~slipmj.core.quantity.Quantity` (:data:`SETTINGS`); a bad value raises
    :class:`~slipmj.errors.FieldError` (``finger_mass: expected a value > 0 kg, got -1``).

    ``control_period`` also has to be a whole number of timesteps: the timestep is known
    only once the model is built, so :meth:`control_steps` refuses it then.
    """

    finger_mass: float | None = field(
        None,
        "kg",
        "each finger's mass (the bodies that carry the pads; their inertia scales with it)",
        low=0,
        low_open=True,
        none="the model's own",
    )
    contact: str = field(
        CONTACTS[0],
        "",
        "contact solver: noslip (Coulomb friction), coupled (MuJoCo's standard friction, "
        "chatters more with heavier fingers), soft (pads of pad_stiffness and "
        "pad_damping, Coulomb friction: needs a 2.5e-4 s step; docs/ladder.md) or "
        "soft-regularised (the same pads with MuJoCo's regularised friction: a held "
        "object creeps)",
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
        "contact soft or soft-regularised: each pad's normal stiffness",
        low=0,
        low_open=True,
        none=f"{DEFAULT_PAD_STIFFNESS:g} N/m",
        only_with=("contact", SOFT_CONTACTS),
    )
    pad_damping: float | None = field(
        None,
        "N s/m",
        "contact soft or soft-regularised: each pad's damping",
        low=0,
        none="critical damping of the finger's mass, 2 sqrt(k m_finger)",
        only_with=("contact", SOFT_CONTACTS),
    )

    solver: str = field(
        SOLVERS[0],
        "",
        "how hard MuJoCo's solvers work: shipped (the scene's options) or tight (the "
        f"solver-sensitivity check's: {TIGHT.iterations}x the iterations, tolerance "
        f"{TIGHT.tolerance:g} on the main solver and noslip, {TIGHT.noslip_iterations}x the "
        "noslip passes; the check also halves the step)",
        choices=SOLVERS,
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
        """True where the pads are a stated spring-damper (``SOFT_CONTACTS``)."""
        return self.contact in SOFT_CONTACTS

    @property
    def pad_friction(self) -> str:
        """How a soft pad's friction rows are solved: ``soft_contact.RESOLVED`` for
        "soft", ``soft_contact.REGULARISED`` for "soft-regularised"."""
        return RESOLVED if self.contact == "soft" else REGULARISED

    def pad(self, finger_mass: float | None = None) -> tuple[float, float]:
        """The pads' (stiffness N/m, damping N s/m) with the defaults filled in, on fingers
        of ``finger_mass`` kg (the built model's; None: this setting's, else the bar
        gripper's ``DEFAULT_FINGER_MASS``)."""
        if finger_mass is None:
            finger_mass = DEFAULT_FINGER_MASS if self.finger_mass is None else self.finger_mass
        k = DEFAULT_PAD_STIFFNESS if self.pad_stiffness is None else self.pad_stiffness
        c = critical_damping(k, finger_mass) if self.pad_damping is None else self.pad_damping
        return k, c

    def replace(self, **changes) -> GripperSettings:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def tightened(self, scene_timestep: float) -> GripperSettings:
        """These settings under the solver-sensitivity check: ``solver="tight"`` and
        ``TIGHT.step`` times the step (``scene_timestep`` s where the settings give none);
        the control period, a stated sample rate, stays."""
        step = self.timestep if self.timestep is not None else scene_timestep
        return self.replace(solver="tight", timestep=TIGHT.step * step)

    def with_timestep(self, timestep: float | None) -> GripperSettings:
        """These settings, with ``timestep`` if it is not None (an explicit argument
        wins over the settings' own)."""
        return self if timestep is None else self.replace(timestep=timestep)


#: Setting name -> its Quantity, in field order: what the schema, the command line and
#: the reference are made from.
SETTINGS: dict[str, Quantity] = quantities(GripperSettings)
