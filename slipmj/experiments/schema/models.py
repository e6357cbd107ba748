"""The experiment schema: pydantic models, strict (no strings read as numbers, no booleans
as integers), frozen, and closed (an unknown key is an error).

Checks that need slipmj's own words raise :class:`~.messages.Invalid` with the key they
concern; :mod:`.messages` turns the rest of pydantic's errors into slipmj's wording.
"""

from __future__ import annotations

import functools
import re
import unicodedata
from enum import Enum
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
import yaml
from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Discriminator,
    Field,
    Strict,
    Tag,
    field_validator,
    model_validator,
)

from slipmj.core.choices import Backend, Method
from slipmj.core.controllers import BUILTIN_NAMES, Controller, FrozenParams
from slipmj.core.grids import gain_grid
from slipmj.core.groups import Case
from slipmj.core.plant import FIELDS as PLANT_FIELDS
from slipmj.core.plant import NOMINAL_DURATION, Plant, quantity
from slipmj.core.user_controllers import load_class
from slipmj.errors import ConfigError, InputError, PlantError
from slipmj.experiments.schema.messages import Invalid, show
from slipmj.experiments.uncertainty import UncertaintySet
from slipmj.experiments.uncertainty import parse as parse_uncertainty

#: Gain pairs a ``time_response`` experiment may record (each keeps ~10^4 samples).
MAX_TIME_RESPONSE_PAIRS = 20
#: Gain pairs computed and stored together; a resumed run redoes at most one chunk.
DEFAULT_CHUNK_SIZE = 5000
#: Most gains on one sweep axis (80 MB of float64): more are refused before any grid is
#: made; the run's estimate (slipmj.core.budget) then judges the whole grid.
MAX_AXIS_GAINS = 10_000_000


class ExperimentKind(str, Enum):
    SWEEP = "sweep"  # metrics over a gain grid: fronts, Pareto gains
    TIME_RESPONSE = "time_response"  # a few gain pairs with their time series


#: Figures each kind can draw (slipmj.figures.experiment draws them).
FIGURES = {
    ExperimentKind.TIME_RESPONSE: ("time_response",),
    ExperimentKind.SWEEP: (
        "pareto",
        "gains_vs_objectives",
        "fronts",
        "feasible",
        "robust",
        "ladder",
    ),
}
#: What ``vary`` may change: plant fields, the friction scale, and (MuJoCo) the rung of
#: the realism ladder: its scene and gripper settings (slipmj.ladder.rungs).
RUNG_KEY = "rung"
VARY_KEYS = tuple(f"plant.{f}" for f in PLANT_FIELDS if f != "lag_start") + (
    "plant.friction_scale",
    RUNG_KEY,
)
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")


# -- the models ---------------------------------------------------------------------


class _Spec(BaseModel):
    """Strict, frozen, closed: an unknown key is an error (messages list the known ones)."""

    model_config = ConfigDict(
        strict=True, frozen=True, allow_inf_nan=False, extra="forbid", arbitrary_types_allowed=True
    )


_Gain = Annotated[float, Field(ge=0)]
#: YAML lists kept as tuples (frozen), their items strict.
_Gains = Annotated[tuple[Annotated[_Gain, Strict()], ...], Field(strict=False, min_length=1)]
_Names = Annotated[tuple[Annotated[str, Strict()], ...], Field(strict=False)]
_Positive = Annotated[float, Field(gt=0)]
_Choice = Field(strict=False)  # enums from their names ("mpi"), as YAML gives them


class GainRange(_Spec):
    """``num`` gains evenly spaced from ``start`` to ``stop`` (inclusive)."""

    start: _Gain
    stop: _Gain
    num: Annotated[int, Field(ge=1, le=MAX_AXIS_GAINS)]

    @model_validator(mode="after")
    def _ordered(self):
        if self.stop < self.start:
            raise Invalid("stop", f"expected a number >= {self.start:g}, got {self.stop!r}")
        if self.num == 1 and self.stop != self.start:
            raise Invalid("num", "expected num >= 2 when stop != start")
        return self

    @property
    def values(self) -> tuple[float, ...]:
        return tuple(float(v) for v in np.linspace(self.start, self.stop, self.num))

    def to_dict(self) -> dict:
        return self.model_dump()


class GainValues(_Spec):
    """An explicit list of gains."""

    values: _Gains

    def to_dict(self) -> dict:
        return {"values": list(self.values)}


def _axis_form(value):
    """``[10, 20]`` and ``10`` mean ``{values: [...]}``; a mapping picks its own form."""
    if isinstance(value, (list, int, float)) and not isinstance(value, bool):
        return {"values": value if isinstance(value, list) else [value]}
    if isinstance(value, dict) and "values" in value:
        extra = sorted(set(value) & {"start", "stop", "num"})
        if extra:
            raise Invalid(extra[0], "give either values or start/stop/num, not both")
    return value


GainAxis = Annotated[
    Annotated[GainRange, Tag("range")] | Annotated[GainValues, Tag("values")],
    Discriminator(
        lambda v: None if not isinstance(v, dict) else "values" if "values" in v else "range"
    ),
    BeforeValidator(_axis_form),
]


class SweepMethod(str, Enum):
    GRID = "grid"  # every pair of the kp x ki grid
    SEARCH = "search"  # a multi-objective search in the grid's box (slipmj.search)


class Baseline(str, Enum):
    RANDOM = "random"  # a uniform sample of the search's budget in the same box
    NONE = "none"


class Sweep(_Spec):
    """The gains: a grid, or (``method: search``) the grid's box searched with ``budget``
    simulations per controller and case (slipmj.experiments.search_run, docs/search.md)."""

    kp: GainAxis  # (N s/m)
    ki: GainAxis  # (N/m)
    method: Annotated[SweepMethod, _Choice] = SweepMethod.GRID
    budget: Annotated[int, Field(ge=1)] = 900  # simulations per controller and case
    seed: int = 0
    baseline: Annotated[Baseline, _Choice] = Baseline.RANDOM
    reference: str = "auto"  # auto | none | a finished grid run's folder

    def search_dict(self) -> dict:
        """The search's settings, as the config records them (nothing for a grid)."""
        if self.method is SweepMethod.GRID:
            return {}
        return {
            "method": self.method.value,
            "budget": self.budget,
            "seed": self.seed,
            "baseline": self.baseline.value,
            "reference": self.reference,
        }


class Variation(_Spec):
    """One front per value of ``key`` (``plant.v0``, ``plant.friction_scale``, ...)."""

    key: str
    values: tuple[float | str, ...]  # str for a choice field (plant.friction)
    labels: tuple[str, ...]

    def apply(self, plant: Plant, value) -> Plant:
        if self.key == RUNG_KEY:  # a rung changes the gripper, not the plant
            return plant
        field = self.key.split(".", 1)[1]
        if field == "friction_scale":
            return plant.scaled_friction(value)
        return plant.replace(**{field: int(value) if field == "seed" else value})

    def to_dict(self) -> dict:
        values = [int(v) if self.key == "plant.seed" else v for v in self.values]
        return {self.key: {"values": values, "labels": list(self.labels)}}


class Bounds(_Spec):
    """The feasible rectangle of Sec. V: MNF <= max_force (N), TSD <= max_slip (m)."""

    max_force: _Positive
    max_slip: _Positive


def _snapshots_form(value):
    """``snapshots: true`` asks for the default pictures; ``false`` for none."""
    return Snapshots() if value is True else None if value is False else value


class Snapshots(_Spec):
    """Pictures of the MuJoCo grasp for each gain pair of a time response (slipmj render):
    ``width`` x ``height`` pixels from ``cameras`` (empty = every camera of the scene);
    ``series``: also each picture beside the run's time series, with a cursor at its
    instant (``*_series.png``)."""

    width: Annotated[int, Field(ge=1)] = 480
    height: Annotated[int, Field(ge=1)] = 360
    cameras: _Names = ()
    series: bool = False


def _plant_form(value):
    """A mapping of plant fields -> :class:`Plant`, each field checked by its Quantity."""
    if value is None or isinstance(value, Plant):
        return value or Plant()
    if not isinstance(value, dict):
        raise Invalid("", f"expected a mapping of plant fields, got {show(value)}")
    for key in value:
        if key not in PLANT_FIELDS:
            raise Invalid(str(key), f"unknown key (expected one of: {', '.join(PLANT_FIELDS)})")
    try:
        return Plant(**value)
    except PlantError as err:
        raise Invalid(err.key, err.reason) from None


def control_character(text: str) -> str | None:
    """The first control character of ``text`` as ``U+000D``, or None. Names and labels
    go into the run's CSV tables, one row a line: a carriage return, a line separator or
    any C0/C1 control would break a row (or a terminal's line), so they are refused."""
    for ch in text:
        if unicodedata.category(ch) in ("Cc", "Zl", "Zp"):
            return f"U+{ord(ch):04X}"
    return None


def _controllers_form(value):
    """``mpi`` means ``[mpi]``; each controller at most once; a user's class must load."""
    listed = isinstance(value, list)
    names = value if listed else [value]
    for i, name in enumerate(names):
        where = f"[{i}]" if listed else ""
        name = name.name if isinstance(name, Controller) else name
        if not isinstance(name, str) or (":" not in name and name not in BUILTIN_NAMES):
            raise Invalid(
                where,
                f"expected one of {', '.join(BUILTIN_NAMES)} or "
                f"path/to/file.py:ClassName, got {show(name)}",
            )
        bad = control_character(name)
        if bad is not None:
            raise Invalid(
                where, f"expected a name without control characters, got {bad} in {name!r}"
            )
        if ":" in name:
            try:
                load_class(name)
            except InputError as err:
                raise Invalid(where, str(err).removeprefix("controller: ")) from None
    if len(set(map(str, names))) != len(names):
        raise Invalid("", "expected each controller at most once")
    return tuple(n.name if isinstance(n, Controller) else n for n in names)


class GripperSpec(_Spec):
    """``gripper:`` of an experiment file: the MuJoCo gripper's own settings
    (:class:`slipmj.gripper.settings.GripperSettings`)."""

    finger_mass: _Positive = 0.05  # (kg)
    contact: Literal["noslip", "coupled", "soft"] = "noslip"
    timestep: _Positive | None = None  # (s); ``dt`` wins over it
    # the realism ladder's rungs (docs/ladder-physics.md); GripperSettings checks the rest
    slip_sensor: Literal["state", "tactile"] = "state"
    control_period: _Positive | None = None  # (s), a whole number of timesteps
    com_offset: float = 0.0  # (m), free objects only
    finger_stiffness: _Positive | None = None  # (N/m); None = rigid
    #: contact "soft" only (rung L1, docs/ladder.md): the pads' stiffness and damping
    pad_stiffness: _Positive | None = None  # (N/m); None = 1e5
    pad_damping: Annotated[float, Field(ge=0)] | None = None  # (N s/m); None = critical

    @model_validator(mode="after")
    def _pads_only_soft(self):
        for key in ("pad_stiffness", "pad_damping"):
            if getattr(self, key) is not None and self.contact != "soft":
                raise Invalid(key, f"expected only with contact soft, got contact {self.contact}")
        return self


class Experiment(_Spec):
    """A validated experiment file; ``source`` is the file it came from."""

    name: str
    description: Annotated[str, BeforeValidator(lambda v: "" if v is None else v)] = ""
    kind: Annotated[ExperimentKind, _Choice] = ExperimentKind.SWEEP
    backend: Annotated[Backend, _Choice] = Backend.ONE_D
    controller: Annotated[tuple[str, ...], Field(min_length=1), BeforeValidator(_controllers_form)]
    params: dict[str, Any] = Field(default_factory=dict)  # for a user's controller class
    plant: Annotated[Plant, BeforeValidator(_plant_form)] = Plant()
    duration: _Positive = NOMINAL_DURATION
    sweep: Sweep
    vary: Variation | None = None
    bounds: Bounds | None = None
    # The plants the gains must hold for (slipmj.experiments.uncertainty), around ``plant``.
    uncertainty: UncertaintySet | None = None
    figures: _Names = ()
    method: Annotated[Method, _Choice] = Method.AUTO
    dt: _Positive | None = None
    chunk_size: Annotated[int, Field(ge=1)] = DEFAULT_CHUNK_SIZE
    snapshots: Annotated[Snapshots | None, BeforeValidator(_snapshots_form)] = None
    #: MuJoCo only: a shipped scene's short name or a scene description / MJCF file
    #: (relative to the experiment file), and the gripper's settings.
    scene: str | None = None
    gripper: GripperSpec | None = None
    source: str = Field(default="<string>", exclude=True)

    @field_validator("name")
    @classmethod
    def _name(cls, value):
        if not _NAME.match(value):
            raise Invalid("", f"expected letters, digits, '_', '-' or '.', got {value!r}")
        return value

    @field_validator("params")
    @classmethod
    def _params(cls, value):
        try:
            FrozenParams(value)  # what the controller value will hold: plain data only
        except InputError as err:
            where, _, reason = str(err).partition(": ")  # "params.w[0]: expected ..."
            raise Invalid(where.removeprefix("params").lstrip("."), reason) from None
        return value

    @field_validator("vary", mode="before")
    @classmethod
    def _vary_form(cls, value, info):
        """``{plant.mass: [..]}`` or ``{plant.mass: {values: [..], labels: [..]}}``."""
        if value is None or value == {} or isinstance(value, Variation):
            return value or None
        if not isinstance(value, dict):
            raise Invalid("", f"expected a mapping of one key to its values, got {show(value)}")
        for key in value:
            if key not in VARY_KEYS:
                raise Invalid(str(key), f"unknown key (expected one of: {', '.join(VARY_KEYS)})")
        if len(value) != 1:
            raise Invalid("", f"expected one key, got {len(value)} ({', '.join(value)})")
        ((key, spec),) = value.items()
        labels, at = None, key
        if isinstance(spec, dict):
            for k in spec:
                if k not in ("values", "labels"):
                    raise Invalid(f"{key}.{k}", "unknown key (expected one of: values, labels)")
            if "values" not in spec:
                raise Invalid(f"{key}.values", "missing (expected a list of numbers)")
            labels, spec, at = spec.get("labels"), spec["values"], f"{key}.values"
        field = key.split(".", 1)[-1]
        if key == RUNG_KEY:
            values = _rung_list(spec, at)
        elif field in PLANT_FIELDS and not quantity(field).numeric:
            values = _choice_list(spec, at, quantity(field).choices)
        else:
            values = _number_list(spec, at, integer=key == "plant.seed")
        if labels is None:
            labels = [_default_label(key, v) for v in values]
        elif (
            not isinstance(labels, list)
            or len(labels) != len(values)
            or not all(isinstance(x, str) for x in labels)
        ):
            raise Invalid(
                f"{key}.labels",
                f"expected a list of {len(values)} strings, one per value, got {show(labels)}",
            )
        for i, label in enumerate(labels):
            bad = control_character(label)
            if bad is not None:  # a carriage return once made the run's pareto.csv unreadable
                raise Invalid(
                    f"{key}.labels[{i}]",
                    f"expected a label without control characters, got {bad} in {label!r}",
                )
        if len(set(labels)) != len(values) or len(set(values)) != len(values):
            raise Invalid(key, "expected distinct values (and labels)")
        variation = Variation(key=key, values=values, labels=tuple(labels))
        for i, v in enumerate(values):
            try:
                variation.apply(info.data.get("plant", Plant()), v)
            except PlantError as err:
                raise Invalid(f"{at}[{i}]", f"plant.{err.key}: {err.reason}") from None
        return variation

    @field_validator("uncertainty", mode="before")
    @classmethod
    def _uncertainty_form(cls, value, info):
        """A set around the validated ``plant``; UncertaintyError has a line per entry."""
        if value is None or isinstance(value, UncertaintySet):
            return value
        return parse_uncertainty(value, info.data.get("plant", Plant()))

    @model_validator(mode="after")
    def _consistent(self):
        if "robust" in self.figures and self.uncertainty is None:
            raise Invalid("uncertainty", "missing (the robust figure needs a set)")
        if self.uncertainty is not None:
            if self.vary is not None:
                raise Invalid(
                    "uncertainty", "expected no vary beside it (the set already varies the plant)"
                )
            if self.backend is not Backend.ONE_D or self.kind is not ExperimentKind.SWEEP:
                raise Invalid(
                    "uncertainty",
                    "expected only in a sweep on the 1d backend "
                    "(check chosen gains in MuJoCo with "
                    "slipmj.analysis.robust_mujoco)",
                )
        if self.kind is ExperimentKind.TIME_RESPONSE and self.n_pairs > MAX_TIME_RESPONSE_PAIRS:
            raise Invalid(
                "sweep",
                f"expected at most {MAX_TIME_RESPONSE_PAIRS} gain pairs "
                f"for a time_response, got {self.n_pairs}",
            )
        allowed = FIGURES[self.kind]
        for i, f in enumerate(self.figures):
            if f not in allowed:
                raise Invalid(
                    f"figures[{i}]",
                    f"expected one of {', '.join(allowed)} for kind "
                    f"{self.kind.value}, got {show(f)}",
                )
        figures = self.figures or _default_figures(self.kind, self.vary, self.bounds) + (
            ("robust",) if self.uncertainty is not None else ()
        )
        object.__setattr__(self, "figures", tuple(dict.fromkeys(figures)))
        rung_vary = self.vary is not None and self.vary.key == RUNG_KEY
        if "ladder" in self.figures and not rung_vary:
            raise Invalid("figures", "expected ladder only with vary.rung (one front per rung)")
        if "feasible" in self.figures and self.bounds is None:
            raise Invalid("bounds", "missing (the feasible figure needs max_force and max_slip)")
        if self.snapshots is not None and self.kind is not ExperimentKind.TIME_RESPONSE:
            raise Invalid(
                "snapshots",
                "expected only in a time_response experiment (one picture set per gain pair)",
            )
        if self.method is not Method.AUTO and self.backend is not Backend.ONE_D:
            raise Invalid(
                "method",
                f"expected only with backend 1d (MuJoCo has one "
                f"solver; its step is dt), got {self.method.value}",
            )
        for key in ("scene", "gripper"):
            if getattr(self, key) is not None and self.backend is not Backend.MUJOCO:
                raise Invalid(key, "expected only with backend mujoco")
        if self.vary is not None and self.vary.key == RUNG_KEY:
            if self.backend is not Backend.MUJOCO:
                raise Invalid("vary.rung", "expected only with backend mujoco")
            for key in ("scene", "gripper"):
                if getattr(self, key) is not None:
                    raise Invalid(key, "expected none beside vary.rung (each rung sets its own)")
            if self.sweep.method is not SweepMethod.GRID:
                raise Invalid(
                    "sweep.method", "expected grid with vary.rung (a search runs one gripper)"
                )
        if self.sweep.method is SweepMethod.SEARCH:
            if self.kind is not ExperimentKind.SWEEP:
                raise Invalid(
                    "sweep.method", "expected grid for a time_response (a search is for sweeps)"
                )
            for axis in ("kp", "ki"):
                values = getattr(self.sweep, axis).values
                if not min(values) < max(values):
                    raise Invalid(
                        f"sweep.{axis}",
                        "expected a range (min < max) for method search, got one value",
                    )
        if self.params and all(c in BUILTIN_NAMES for c in self.controller):
            raise Invalid(
                "params", "expected only with a user's controller class (pi and mpi take none)"
            )
        return self

    # -- what the runner uses -----------------------------------------------------------

    @property
    def controllers(self) -> tuple[Controller, ...]:
        """The controllers as values: PI, MPI, or a user's class with ``params`` (equal
        on every call, so they key dicts and compare with ``==``)."""
        return tuple(
            Controller(c, {} if c in BUILTIN_NAMES else self.params) for c in self.controller
        )

    def gripper_settings(self):
        """The MuJoCo gripper's settings (``scene`` and ``gripper``), or None when the file
        names neither. A scene path is read relative to the experiment file."""
        if self.scene is None and self.gripper is None:
            return None
        from slipmj.gripper import scene as sc
        from slipmj.gripper.settings import GripperSettings

        chosen = {} if self.gripper is None else self.gripper.model_dump()
        if self.scene is not None:
            name = self.scene
            if name not in sc.shipped() and not Path(name).is_absolute():
                beside = Path(self.source).parent / name
                name = str(beside.resolve()) if beside.exists() else name
            try:
                sc.resolve(name)
            except sc.SceneError as err:
                raise ConfigError(self.source, "scene", str(err)) from None
            chosen["scene"] = name
        return GripperSettings(**chosen)

    @property
    def kp(self) -> GainRange | GainValues:
        return self.sweep.kp

    @property
    def ki(self) -> GainRange | GainValues:
        return self.sweep.ki

    def gains(self):
        """All (kp, ki) pairs, K_P-major, each ``(n,)``."""
        return gain_grid(self.kp.values, self.ki.values)

    @property
    def n_pairs(self) -> int:
        return len(self.kp.values) * len(self.ki.values)

    def cases(self) -> list[Case]:
        if self.vary is None:
            return [Case(0, "", None, self.plant)]
        rungs = self.vary.key == RUNG_KEY
        return [
            Case(
                i,
                label,
                value,
                self.vary.apply(self.plant, value),
                _rung_settings(value) if rungs else None,
            )
            for i, (label, value) in enumerate(zip(self.vary.labels, self.vary.values))
        ]

    def to_dict(self) -> dict:
        """The resolved config as plain data; :func:`from_mapping` reads it back unchanged."""
        out = self.model_dump(
            mode="json", exclude={"vary", "plant", "sweep", "uncertainty"}, exclude_none=True
        )
        if not self.params:
            del out["params"]
        out["plant"] = self.plant.to_dict()
        out["sweep"] = {
            "kp": self.kp.to_dict(),
            "ki": self.ki.to_dict(),
            **self.sweep.search_dict(),
        }
        out["dt"] = self.dt
        if self.vary is not None:
            out["vary"] = self.vary.to_dict()
        if self.uncertainty is not None:
            out["uncertainty"] = self.uncertainty.spec.to_dict()
        return out

    def to_yaml(self) -> str:
        return yaml.safe_dump(self.to_dict(), sort_keys=False)

    def replace(self, **changes) -> Experiment:
        """A copy with some fields changed (not validated again)."""
        return self.model_copy(update=changes)


# -- small helpers of the validators ----------------------------------------------------


def _choice_list(value, key: str, choices) -> tuple:
    value = value if isinstance(value, list) else [value]
    for i, v in enumerate(value):
        if v not in choices:
            raise Invalid(f"{key}[{i}]", f"expected one of {', '.join(choices)}, got {show(v)}")
    return tuple(value)


def _number_list(value, key: str, *, integer: bool = False) -> tuple:
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        value = [value]
    if not isinstance(value, list) or not value:
        raise Invalid(key, f"expected a non-empty list of numbers, got {show(value)}")
    for i, v in enumerate(value):
        ok = isinstance(v, int) if integer else isinstance(v, (int, float))
        if isinstance(v, bool) or not ok or not np.isfinite(v):
            raise Invalid(
                f"{key}[{i}]", f"expected {'an integer' if integer else 'a number'}, got {show(v)}"
            )
    return tuple(float(v) for v in value)


def _rung_list(value, key: str) -> tuple:
    """Rung names, each known and available on this build (slipmj.ladder.rungs)."""
    from slipmj.ladder import rungs

    value = value if isinstance(value, list) else [value]
    for i, v in enumerate(value):
        if not isinstance(v, str) or v not in rungs.BY_NAME:
            raise Invalid(
                f"{key}[{i}]", f"expected one of {', '.join(rungs.BY_NAME)}, got {show(v)}"
            )
        why = rungs.unavailable(rungs.BY_NAME[v])
        if why is not None:
            raise Invalid(f"{key}[{i}]", f"rung {v} is not available on this build ({why})")
    return tuple(value)


@functools.lru_cache(maxsize=64)
def _rung_settings(name):
    """The rung's GripperSettings (cached: cases() is called often, and the check that
    the rung's scene exists reads its description)."""
    from slipmj.ladder import rungs

    return rungs.BY_NAME[name].gripper()


def _default_label(key: str, value: float) -> str:
    if key == RUNG_KEY:
        return str(value)
    field = key.split(".", 1)[1]
    if field == "friction_scale":
        return f"friction x {value:g}"
    if isinstance(value, str):
        return f"{field} {value}"
    q = quantity(field)
    return f"{q.symbol or field} = {value:g} {q.unit}".strip()


def _default_figures(kind, vary, bounds) -> tuple[str, ...]:
    if kind is ExperimentKind.TIME_RESPONSE:
        return ("time_response",)
    if vary is not None and vary.key == RUNG_KEY:
        return ("ladder", "fronts") + (("feasible",) if bounds is not None else ())
    figs = ("fronts",) if vary is not None else ("pareto", "gains_vs_objectives")
    return figs + (("feasible",) if bounds is not None else ())
