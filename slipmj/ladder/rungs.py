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
* L2 holds the ``patch`` scene's 3.2 m, 1 kg stick (inertia 0.85 kg m^2 about the pad
  normal): long enough that the paper's slowest PI (1.40 m of slip) stays in the grasp,
  and centred, so that it reduces to the 1-D model.
* L3: a real object, the ``block`` scene's 100 mm, 1 kg block (its own inertia, 9.7e-4
  kg m^2), which leaves the grasp after 40.5 mm of slip (a drop is an outcome), centred
  and with its centre of mass 10 and 15 mm off the grasp axis (inside its 40 mm width);
  a finger compliance of 1e4 N/m (1 mm at 10 N, a compliant fingertip mount); the second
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
#: The real-object rungs: L2's gripper, sensor and control on the 100 mm block.
_BLOCK = _L2.replace(scene="block")
_BLOCK_TEXT = "block scene (100 mm, 1 kg), tactile slip, 1 kHz control over 0.25 ms"
#: The block's centre of mass off the grasp axis (m): inside its 40 mm width.
BLOCK_OFFSETS = (0.01, 0.015)  # (m)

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
        "free 3.2 m, 1 kg stick between flat pads (centred: the 1-D model's plant), patch "
        "contact, condim 4, " + _L2_TEXT,
        _L2,
        _L2_TEXT,
    ),
    Rung(
        "L3-block",
        "L2 with a real object: a free 100 mm, 1 kg block that leaves the grasp after "
        "40.5 mm of slip",
        _BLOCK,
        _BLOCK_TEXT,
    ),
    *(
        Rung(
            f"L3-block-com{round(1000 * off)}mm",
            f"L3-block with the block's centre of mass {1000 * off:g} mm off the grasp axis",
            _BLOCK.replace(com_offset=off),
            f"{_BLOCK_TEXT}, com offset {1000 * off:g} mm",
        )
        for off in BLOCK_OFFSETS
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
