"""What one field of a parameter set means: its unit, range, default and help text.

Two parameter sets are described this way, each a frozen dataclass whose fields carry a
:class:`Quantity` in their metadata (:func:`field`): the paper's plant
(:class:`slipmj.core.plant.Plant`) and the MuJoCo gripper's own settings
(:class:`slipmj.gripper.settings.GripperSettings`). Everything that shows or reads such a
field is made from its Quantity, so a field is described once: the command-line options
(:mod:`slipmj.cli.options`), the experiment schema's ``plant:`` and ``gripper:`` blocks,
the experiment-file reference (docs/gen_reference.py) and the figure labels.
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass

from slipmj.errors import FieldError


@dataclass(frozen=True)
class Quantity:
    """What one field means: unit, allowed values, help text, plot symbol.

    Attributes:
      unit: SI unit ("" for dimensionless).
      help: one phrase for option help and messages.
      low: lower bound, or None; ``low_open`` makes it strict (> instead of >=).
      high: upper bound (inclusive), or None: where a larger value is no longer the
        physics the field describes (its reason is stated beside the field).
      integer: the value must be an integer (the seed).
      choices: the value is one of these names instead of a number (lag_start).
      text: the value is any non-empty text instead of a number (a scene's name or file).
      none: what None means where the field may be None (``"rigid fingers"``); "" = None
        is refused.
      only_with: ``(other field, its values)``: a value other than None (or the default)
        is refused unless the other field has one of those values (a soft pad's
        stiffness beside a soft contact only).
      symbol: how figures label it (matplotlib mathtext).
    """

    unit: str
    help: str
    low: float | None = None
    low_open: bool = False
    high: float | None = None
    integer: bool = False
    choices: tuple[str, ...] = ()
    text: bool = False
    none: str = ""
    only_with: tuple[str, tuple[str, ...]] | None = None
    symbol: str = ""

    def check(self, key: str, value):
        """``value`` as float (int for integers, str for choices and text, None where
        allowed), or FieldError naming ``key``."""
        if value is None and self.none:
            return None
        if self.choices:
            if value not in self.choices:
                raise FieldError(key, f"expected one of {', '.join(self.choices)}, got {value!r}")
            return value
        if self.text:
            value = os.fspath(value) if isinstance(value, os.PathLike) else value
            if not isinstance(value, str) or not value:
                raise FieldError(key, f"expected a name or a file, got {value!r}")
            return value
        if self.integer:
            if not isinstance(value, int) or isinstance(value, bool):
                raise FieldError(key, f"expected an integer, got {value!r}")
        elif isinstance(value, bool) or not isinstance(value, (int, float)):
            raise FieldError(key, f"expected a number, got {value!r}")
        elif not math.isfinite(value):
            raise FieldError(key, f"expected a finite number, got {value!r}")
        if self.low is not None and (value <= self.low if self.low_open else value < self.low):
            op = ">" if self.low_open else ">="
            unit = f" {self.unit}" if self.unit else ""
            raise FieldError(key, f"expected a value {op} {self.low:g}{unit}, got {value!r}")
        if self.high is not None and value > self.high:
            unit = f" {self.unit}" if self.unit else ""
            raise FieldError(key, f"expected a value <= {self.high:g}{unit}, got {value!r}")
        return int(value) if self.integer else float(value)

    @property
    def kind(self) -> str:
        """``number > 0, <= 1e+04``, ``integer >= 0``, ``one of a, b``, ``text``; ``or
        null`` where None is allowed (for references and help)."""
        if self.choices:
            text = "one of " + ", ".join(self.choices)
        elif self.text:
            text = "text"
        else:
            text = "integer" if self.integer else "number"
            if self.low is not None:
                text += f" {'>' if self.low_open else '>='} {self.low:g}"
            if self.high is not None:
                text += f"{',' if self.low is not None else ''} <= {self.high:g}"
        return text + (" or null" if self.none else "")


def field(default, unit: str, help: str, **meaning):
    """A dataclass field with its :class:`Quantity` (``meaning``: its other attributes)."""
    return dataclasses.field(
        default=default, metadata={"quantity": Quantity(unit, help, **meaning)}
    )


def quantities(cls) -> dict[str, Quantity]:
    """Field name -> :class:`Quantity` of a dataclass made with :func:`field`, in order."""
    return {f.name: f.metadata["quantity"] for f in dataclasses.fields(cls)}


def checked(obj) -> None:
    """Checks every field of the frozen dataclass ``obj`` against its Quantity and stores
    the checked value (2 and 2.0 behave alike), then each ``only_with``. Raises
    FieldError naming the field."""
    described = quantities(type(obj))
    for name, q in described.items():
        object.__setattr__(obj, name, q.check(name, getattr(obj, name)))
    defaults = {f.name: f.default for f in dataclasses.fields(obj)}
    for name, q in described.items():
        value = getattr(obj, name)
        if q.only_with is None or value is None or value == defaults[name]:
            continue
        other, allowed = q.only_with
        if getattr(obj, other) not in allowed:
            raise FieldError(
                name,
                f"expected only with {other} {' or '.join(allowed)} (not with {other} "
                f"{getattr(obj, other)!r}), got {value!r}",
            )
