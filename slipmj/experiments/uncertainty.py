"""Uncertainty sets: the plants a gripper may meet when it knows its friction (mass,
approach speed, ...) only as a range.

A set is given per plant key as a list of values or a range ``{min, max, num}``::

    uncertainty:
      plant.mu: {min: 0.5, max: 0.9, num: 5}   # 5 values, ends included
      plant.mass: [0.8, 1.0, 1.2]              # (kg)
      plant.v0: {min: 0.5, max: 2.0, num: 3}   # (m/s)
      sample: 50        # optional: 50 seeded points instead of the full product
      seed: 0           # optional: the generator's seed (sample only)

Without ``sample`` the members are the full product of the axes, the first key varying
slowest. With ``sample: N`` they are N points drawn by ``numpy.random.default_rng(seed)``:
a range is drawn uniformly in ``[min, max]`` (``num`` is then not needed), a list by a
uniform choice of its values. Every other plant field is the nominal plant's.

Validation is pydantic with unknown keys forbidden; :func:`parse` reports every bad entry
on a line of its own (``uncertainty.plant.mu.max: expected a number >= 0.5, got 0.3``),
and every member that is not a valid plant (``mu`` above the nominal ``mu_static``, say).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Annotated, Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from slipmj.core.plant import Plant, quantity
from slipmj.errors import FieldError, InputError, PlantError

#: Plant keys an uncertainty set may cover: friction, body, approach, actuator,
#: sensor, disturbance.
KEYS = (
    "plant.mu",
    "plant.mu_static",
    "plant.mass",
    "plant.v0",
    "plant.tau",
    "plant.noise_psd",
    "plant.disturbance",
)
#: Members a set may hold: each member is one run of the whole gain grid.
MAX_MEMBERS = 10_000
#: Bad members named one per line before "... and N more".
_LISTED = 5


class UncertaintyError(InputError):
    """A bad uncertainty set; ``str()`` holds one line per bad entry."""

    def __init__(self, lines: list[str]):
        self.lines = list(lines)
        super().__init__("\n".join(self.lines))


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True, allow_inf_nan=False)


class Range(_Strict):
    """``num`` values evenly spaced from ``min`` to ``max``, both included (or, with
    ``sample``, the interval drawn uniformly)."""

    min: float
    max: float
    # an axis of more values than a set may have members is refused before any is made
    num: Annotated[int, Field(ge=1, le=MAX_MEMBERS)] | None = None

    @model_validator(mode="after")
    def _ordered(self):
        if self.max < self.min:
            raise ValueError(f"max: expected a number >= min = {self.min:g}, got {self.max!r}")
        if self.num == 1 and self.max != self.min:
            raise ValueError("num: expected num >= 2 when max != min")
        return self

    def values(self) -> tuple[float, ...]:
        if self.num is None:
            raise ValueError("num: missing (needed without sample)")
        return tuple(float(v) for v in np.linspace(self.min, self.max, self.num))


_Axis = Range | Annotated[list[float], Field(min_length=1)]


def _field(key: str):
    return Field(default=None, alias=key)


class UncertaintySpec(_Strict):
    """The validated file form of a set (see the module doc)."""

    model_config = ConfigDict(
        extra="forbid", strict=True, frozen=True, allow_inf_nan=False, populate_by_name=True
    )

    mu: _Axis | None = _field("plant.mu")
    mu_static: _Axis | None = _field("plant.mu_static")
    mass: _Axis | None = _field("plant.mass")
    v0: _Axis | None = _field("plant.v0")
    tau: _Axis | None = _field("plant.tau")
    noise_psd: _Axis | None = _field("plant.noise_psd")
    disturbance: _Axis | None = _field("plant.disturbance")
    sample: Annotated[int, Field(ge=1, le=MAX_MEMBERS)] | None = None
    seed: Annotated[int, Field(ge=0)] = 0

    def axes(self) -> dict[str, Range | list[float]]:
        """The given axes by plant field name, in the order of :data:`KEYS`."""
        return {
            k.split(".", 1)[1]: getattr(self, k.split(".", 1)[1])
            for k in KEYS
            if getattr(self, k.split(".", 1)[1]) is not None
        }

    def to_dict(self) -> dict:
        out: dict[str, Any] = {}
        for name, axis in self.axes().items():
            out[f"plant.{name}"] = (
                axis.model_dump(exclude_none=True) if isinstance(axis, Range) else list(axis)
            )
        if self.sample is not None:
            out["sample"], out["seed"] = self.sample, self.seed
        return out


@dataclass(frozen=True)
class Member:
    """One plant of a set: ``values`` the uncertain fields' values, ``plant`` the whole."""

    index: int
    values: tuple[tuple[str, float], ...]
    plant: Plant

    @property
    def label(self) -> str:
        """``mu = 0.5, m = 0.8 kg``, for tables and legends."""
        parts = []
        for name, value in self.values:
            q = quantity(name)
            parts.append(f"{name} = {value:g}{' ' + q.unit if q.unit else ''}")
        return ", ".join(parts)


@dataclass(frozen=True)
class UncertaintySet:
    """A validated set: its spec, the nominal plant, and the member plants."""

    spec: UncertaintySpec
    nominal: Plant
    members: tuple[Member, ...]

    @property
    def keys(self) -> tuple[str, ...]:
        """The uncertain plant fields, in table order."""
        return tuple(self.spec.axes())

    def __len__(self) -> int:
        return len(self.members)

    def corners(self) -> list[Member]:
        """The members at the extremes of every axis (the box's corners present in the set)."""
        lo_hi = {
            k: (
                min(v for m in self.members for n, v in m.values if n == k),
                max(v for m in self.members for n, v in m.values if n == k),
            )
            for k in self.keys
        }
        return [m for m in self.members if all(v in lo_hi[n] for n, v in m.values)]


def _location(loc) -> str:
    out = "uncertainty"
    for part in loc:
        if part in ("Range", "list[float]") or str(part).startswith(("function-", "list[")):
            continue  # pydantic's name of a union member, not a key of the file
        out += f"[{part}]" if isinstance(part, int) else f".{part}"
    return out


def _lines(err: ValidationError) -> list[str]:
    """One line per bad entry; of a union's alternatives only the most specific one."""
    best: dict[tuple, tuple[str, str, int]] = {}
    for e in err.errors(include_url=False):
        loc = tuple(e["loc"])
        head = loc[:1]
        kind, given = e["type"], e.get("input")
        if kind == "extra_forbidden":
            known = ", ".join((*KEYS, "sample", "seed")) if len(loc) == 1 else "min, max, num"
            reason = f"unknown key (expected one of: {known})"
        elif kind == "missing":
            reason = "missing (required key)"
        elif kind in ("float_type", "int_type", "finite_number"):
            reason = f"expected {'an integer' if kind == 'int_type' else 'a number'}, got {given!r}"
        elif kind in ("greater_than_equal", "less_than_equal"):
            bound = e["ctx"].get("ge", e["ctx"].get("le"))
            op = ">=" if kind == "greater_than_equal" else "<="
            reason = f"expected an integer {op} {bound}, got {given!r}"
        elif kind == "too_short":
            reason = "expected a non-empty list of numbers"
        elif kind == "value_error":
            key, _, reason = str(e["ctx"]["error"]).partition(": ")
            loc = (*loc, key)
        else:
            reason = e["msg"]
        # A mapping tried as the list alternative (or a list as the mapping) says only
        # "wrong type"; keep the alternative whose complaint goes deepest.
        if kind in ("list_type", "model_type", "model_attributes_type", "dict_type"):
            reason = f"expected a list of numbers or {{min, max, num}}, got {type(given).__name__}"
            loc = head
        if head not in best or len(loc) > best[head][2]:
            best[head] = (_location(loc), reason, len(loc))
    return [f"{where}: {reason}" for where, reason, _ in best.values()]


def parse(raw, nominal: Plant = Plant()) -> UncertaintySet:
    """The set given by the mapping ``raw`` around the ``nominal`` plant.

    Raises :class:`UncertaintyError` with one line per bad entry: a bad key or value, a
    value out of its plant field's range, a member that is no valid plant.
    """
    if not isinstance(raw, dict):
        raise UncertaintyError(
            [f"uncertainty: expected a mapping of plant keys to values, got {type(raw).__name__}"]
        )
    try:
        spec = UncertaintySpec.model_validate(raw)
    except ValidationError as err:
        raise UncertaintyError(_lines(err)) from None
    axes = spec.axes()
    lines = []
    if not axes:
        lines.append(f"uncertainty: expected at least one of {', '.join(KEYS)}")
    for name, axis in axes.items():
        key = f"uncertainty.plant.{name}"
        if isinstance(axis, Range) and spec.sample is None and axis.num is None:
            lines.append(f"{key}.num: missing (needed for the full product; or give sample)")
        given = [axis.min, axis.max] if isinstance(axis, Range) else axis
        for i, v in enumerate(given):
            where = f"{key}.{('min', 'max')[i]}" if isinstance(axis, Range) else f"{key}[{i}]"
            try:
                quantity(name).check(name, v)
            except FieldError as err:
                lines.append(f"{where}: {err.reason}")
    if spec.sample is None and not lines:
        # counted in Python integers, before any value is made (four axes of 65,536
        # values once wrapped NumPy's int64 product to 0)
        count = math.prod(_size(a) for a in axes.values())
        if count > MAX_MEMBERS:
            lines.append(
                f"uncertainty: the full product has {count:,} members, expected at "
                f"most {MAX_MEMBERS:,} (give sample: N)"
            )
    if lines:
        raise UncertaintyError(lines)
    points = _points(spec, axes)
    members: list[Member] = []
    bad: list[str] = []
    for i, point in enumerate(points):
        values: tuple[tuple[str, float], ...] = tuple(zip(axes, point))
        try:
            plant = nominal.replace(**dict(values))
        except PlantError as err:
            bad.append(f"uncertainty: member {i} ({_show(values)}): plant.{err.key}: {err.reason}")
            continue
        members.append(Member(i, values, plant))
    if bad:
        more = (
            [f"uncertainty: ... and {len(bad) - _LISTED} more invalid members"]
            if len(bad) > _LISTED
            else []
        )
        raise UncertaintyError(bad[:_LISTED] + more)
    return UncertaintySet(spec, nominal, tuple(members))


def _size(axis) -> int:
    if isinstance(axis, Range):
        return 0 if axis.num is None else axis.num  # no num: refused above
    return len(axis)


def _values(axis) -> tuple[float, ...]:
    return axis.values() if isinstance(axis, Range) else tuple(float(v) for v in axis)


def _points(spec: UncertaintySpec, axes: dict) -> list[tuple[float, ...]]:
    """The members' values: the full product, or ``sample`` seeded draws."""
    if spec.sample is None:
        return list(itertools.product(*(_values(a) for a in axes.values())))
    rng = np.random.default_rng(spec.seed)
    columns = []
    for axis in axes.values():
        if isinstance(axis, Range):
            columns.append(rng.uniform(axis.min, axis.max, spec.sample))
        else:
            columns.append(np.asarray(axis, float)[rng.integers(0, len(axis), spec.sample)])
    return [tuple(float(c[i]) for c in columns) for i in range(spec.sample)]


def _show(values) -> str:
    return ", ".join(f"plant.{k} = {v:g}" for k, v in values)
