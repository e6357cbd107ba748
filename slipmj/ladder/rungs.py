"""The rungs of the realism ladder: each a name and its GripperSettings, one line each.

A rung is named in an experiment file by ``vary: {rung: [L0, L1, ...]}`` (one front per
rung, :mod:`slipmj.experiments.schema.models`). Its settings are a
:class:`~slipmj.gripper.settings.GripperSettings` value (the scene included), so each
setting is checked by its one definition when this module is imported.

Every number here is stated physically, not fitted to the paper's results:

* L1's pad: 1e5 N/m (0.1 mm in at 10 N per pad, a rubber-covered fingertip), critically
  damped on the finger's own 50 g (141 N s/m); a 0.25 ms step resolves it (omega dt 0.35,
  :func:`slipmj.gripper.soft_contact.max_timestep`), and its friction rows (b dt = 1, the
  scene's noslip pass: Coulomb friction, :mod:`slipmj.gripper.soft_contact`).
* L2: control at 1 kHz (zero-order hold, one sample of delay) over a 0.25 ms physics step,
  the slip from MuJoCo's tactile sensor.
* L3: the box's centre of mass 1, 2, 4 cm off the grasp axis (the offsets docs/ladder.md gives); a
  finger compliance of 1e4 N/m (1 mm at 10 N, a compliant fingertip mount); the second
  gripper (``jaws``: hinged jaws, a free box, two contact points per pad).

Units: m, N/m, N s/m, s.
"""

from __future__ import annotations

from dataclasses import dataclass

from slipmj.errors import InputError
from slipmj.gripper.settings import SETTINGS, GripperSettings

#: The physics step of the rungs that need a finer one than the scenes' 1 ms (s).
FINE_STEP = 2.5e-4  # (s)
#: L2/L3's control period (s): 1 kHz.
CONTROL_PERIOD = 1e-3  # (s)
#: L1's pad stiffness (N/m); its damping is critical for the finger's mass (None).
PAD_STIFFNESS = 1e5  # (N/m)
#: L3's finger compliance (N/m).
FINGER_STIFFNESS = 1e4  # (N/m)


@dataclass(frozen=True)
class Rung:
    """One rung: ``name`` (as experiment files give it), a one-line ``description``, its
    ``settings`` (the scene included); ``deciding``: the settings that make it this
    rung, for captions."""

    name: str
    description: str
    settings: GripperSettings = GripperSettings()
    deciding: str = ""


_L2 = GripperSettings(
    scene="patch", slip_sensor="tactile", control_period=CONTROL_PERIOD, timestep=FINE_STEP
)
_L2_TEXT = "patch scene, tactile slip, 1 kHz control over 0.25 ms physics"

#: The ladder, in order (docs/ladder.md has the table).
RUNGS: tuple[Rung, ...] = (
    Rung(
        "L0",
        "bar on a slide joint, point pads, rigid Coulomb friction (noslip), slip from the joint",
        GripperSettings(),
        "bar, noslip, 1 ms",
    ),
    Rung(
        "L1",
        "L0 with soft pads: 1e5 N/m, critically damped, Coulomb friction (rows resolved)",
        GripperSettings(contact="soft", pad_stiffness=PAD_STIFFNESS, timestep=FINE_STEP),
        "bar, soft pads 1e5 N/m, 141 N s/m, 0.25 ms",
    ),
    Rung(
        "L2",
        "free box between flat pads, patch contact, condim 4, " + _L2_TEXT,
        _L2,
        _L2_TEXT,
    ),
    *(
        Rung(
            f"L3-com{round(1000 * off)}mm",
            f"L2 with the box's centre of mass {100 * off:g} cm off the grasp axis",
            _L2.replace(com_offset=off),
            f"L2, com offset {100 * off:g} cm",
        )
        for off in (0.01, 0.02, 0.04)
    ),
    Rung(
        "L3-finger",
        "L2 with a finger compliance of 1e4 N/m between actuator and pad",
        _L2.replace(finger_stiffness=FINGER_STIFFNESS),
        "L2, finger 1e4 N/m",
    ),
    Rung(
        "L3-jaws",
        "the second gripper: hinged jaws, a free box, two contact points per pad (noslip)",
        GripperSettings(scene="jaws"),
        "jaws scene, noslip, 1 ms",
    ),
)
BY_NAME = {r.name: r for r in RUNGS}
#: The rung every other is compared with.
REFERENCE = "L0"


def settings_text(settings: GripperSettings) -> str:
    """The settings that differ from the defaults, each with its unit from the settings'
    one definition: ``scene patch, slip_sensor tactile, timestep 0.00025 s``."""
    default = GripperSettings()
    parts = []
    for name, q in SETTINGS.items():
        value = getattr(settings, name)
        if value != getattr(default, name):
            shown = f"{value:g}" if isinstance(value, float) else str(value)
            parts.append(f"{name} {shown}" + (f" {q.unit}" if q.unit else ""))
    return ", ".join(parts) or "the defaults (bar, noslip)"


def table() -> str:
    """The ladder as a Markdown table: each rung's name, what it is and its settings."""
    rows = ["| rung | what it is | settings |", "|---|---|---|"]
    rows += [f"| {r.name} | {r.description} | {settings_text(r.settings)} |" for r in RUNGS]
    return "\n".join(rows) + "\n"


def rung(name: str) -> Rung:
    """The rung called ``name``; one line naming the known ones otherwise."""
    if name not in BY_NAME:
        raise InputError(f"rung: expected one of {', '.join(BY_NAME)}, got {name!r}")
    return BY_NAME[name]
