"""Experiment files: YAML in, a validated, typed :class:`Experiment` out.

Shape of a file (``experiments/fig08_mpi_pareto.yaml``)::

    name: fig08_mpi_pareto
    description: MPI, Pareto front of MNF vs TSD, v0 = 1 m/s (paper Fig. 8)
    kind: sweep                 # sweep | time_response
    backend: 1d                 # 1d | mujoco
    controller: [mpi, pi]       # pi | mpi | path/to/file.py:ClassName, or a list of them
    params: {}                  # keyword arguments of a user's controller class
    plant: {mass: 1.0, mu: 0.7, mu_static: 1.0, v0: 1.0, tau: 0.0, noise_psd: 0.0}
    duration: 10.0              # (s)
    sweep:
      kp: {start: 10, stop: 100, num: 91}   # (N s/m); or {values: [10, 20]}, or [10, 20]
      ki: {start: 10, stop: 500, num: 491}  # (N/m)
    vary: {plant.v0: [1, 2, 3]}             # optional: one front per value
    bounds: {max_force: 40, max_slip: 0.05} # optional: the feasible rectangle (N, m)
    uncertainty: {plant.mu: {min: 0.5, max: 0.9, num: 5}}  # optional: robust gains
    figures: [pareto]                       # optional: which figures to draw

``plant`` takes the fields of :class:`slipmj.core.plant.Plant`, each checked against
its own description (unit, range; ``lag_start`` is ``zero`` or ``command``). ``vary``
takes one key: a plant field (``plant.v0``, ``plant.tau``, ``plant.noise_dt``,
``plant.seed``, ``plant.friction`` with names, ...) or ``plant.friction_scale``,
which multiplies both ``mu`` and ``mu_static``. Its value is a list, or
``{values: [...], labels: [...]}`` to name the curves.

Every problem raises :class:`~slipmj.errors.ConfigError`, one line:
``FILE: KEY.PATH: what was expected``. ``--set KEY=VALUE`` overrides
(:func:`apply_overrides`) act on the raw mapping before validation, so they are checked
exactly like the file.

The schema is a set of pydantic models (strict: no strings read as numbers, no
booleans as integers). :func:`_message` turns pydantic's errors into slipmj's wording;
checks that need slipmj's own words raise :class:`_Invalid` with the key they concern.

YAML note: PyYAML follows YAML 1.1, where ``1e-5`` (no dot) is a string. The loader
here is ``yaml.SafeLoader`` with the YAML 1.2 float rule added, so ``noise_psd: 1e-5``
means the number.
"""

from __future__ import annotations

import copy
import dataclasses
import re
from enum import Enum
from pathlib import Path
from typing import Annotated, Any, ClassVar

import numpy as np
import yaml
from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Discriminator,
    Field,
    Tag,
    ValidationError,
    field_validator,
    model_validator,
)

from slipmj.core.choices import Backend, Method
from slipmj.core.controllers import BUILTIN_NAMES, Controller, FrozenParams
from slipmj.core.grids import gain_grid
from slipmj.core.plant import FIELDS as PLANT_FIELDS
from slipmj.core.plant import NOMINAL_DURATION, Plant, quantity
from slipmj.core.uncertainty import UncertaintyError, UncertaintySet
from slipmj.core.uncertainty import parse as parse_uncertainty
from slipmj.core.user_controllers import load_class
from slipmj.errors import ConfigError, InputError, PlantError

#: Gain pairs a ``time_response`` experiment may record (each keeps ~10^4 samples).
MAX_TIME_RESPONSE_PAIRS = 20
#: Gain pairs computed and stored together; a resumed run redoes at most one chunk.
DEFAULT_CHUNK_SIZE = 5000


class ExperimentKind(str, Enum):
    SWEEP = "sweep"  # metrics over a gain grid: fronts, Pareto gains
    TIME_RESPONSE = "time_response"  # a few gain pairs with their time series


#: Figures each kind can draw (slipmj.figures.experiment draws them).
FIGURES = {
    ExperimentKind.TIME_RESPONSE: ("time_response",),
    ExperimentKind.SWEEP: ("pareto", "gains_vs_objectives", "fronts", "feasible", "robust"),
}
#: What ``vary`` may change: plant fields, and the friction scale.
VARY_KEYS = tuple(f"plant.{f}" for f in PLANT_FIELDS if f != "lag_start") + (
    "plant.friction_scale",)
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")


class _Invalid(ValueError):
    """Raised inside a validator: ``key`` (relative to the value checked) and ``reason``."""

    def __init__(self, key: str, reason: str):
        super().__init__(reason)
        self.key, self.reason = key, reason


# -- the models ---------------------------------------------------------------------


class _Spec(BaseModel):
    """Strict, frozen; an unknown key is an error that lists the known ones."""

    model_config = ConfigDict(strict=True, frozen=True, allow_inf_nan=False)
    _internal: ClassVar[tuple[str, ...]] = ()

    @model_validator(mode="before")
    @classmethod
    def _known_keys(cls, value):
        if isinstance(value, dict):
            known = [k for k in cls.model_fields if k not in cls._internal]
            for key in value:
                if key not in known:
                    raise _Invalid(str(key), f"unknown key (expected one of: {', '.join(known)})")
        return value


def _as_tuple(value):
    """YAML gives lists; the frozen config keeps tuples."""
    return tuple(value) if isinstance(value, list) else value


_Gain = Annotated[float, Field(ge=0)]
_Positive = Annotated[float, Field(gt=0)]
_Choice = Field(strict=False)  # enums from their names ("mpi"), as YAML gives them


class GainRange(_Spec):
    """``num`` gains evenly spaced from ``start`` to ``stop`` (inclusive)."""

    start: _Gain
    stop: _Gain
    num: Annotated[int, Field(ge=1)]

    @model_validator(mode="after")
    def _ordered(self):
        if self.stop < self.start:
            raise _Invalid("stop", f"expected a number >= {self.start:g}, got {self.stop!r}")
        if self.num == 1 and self.stop != self.start:
            raise _Invalid("num", "expected num >= 2 when stop != start")
        return self

    @property
    def values(self) -> tuple[float, ...]:
        return tuple(float(v) for v in np.linspace(self.start, self.stop, self.num))

    def to_dict(self) -> dict:
        return self.model_dump()


class GainValues(_Spec):
    """An explicit list of gains."""

    values: Annotated[tuple[_Gain, ...], Field(min_length=1), BeforeValidator(_as_tuple)]

    def to_dict(self) -> dict:
        return {"values": list(self.values)}


def _axis_form(value):
    """``[10, 20]`` and ``10`` mean ``{values: [...]}``; a mapping picks its own form."""
    if isinstance(value, (list, int, float)) and not isinstance(value, bool):
        return {"values": value if isinstance(value, list) else [value]}
    if isinstance(value, dict) and "values" in value:
        extra = sorted(set(value) & {"start", "stop", "num"})
        if extra:
            raise _Invalid(extra[0], "give either values or start/stop/num, not both")
    return value


GainAxis = Annotated[
    Annotated[GainRange, Tag("range")] | Annotated[GainValues, Tag("values")],
    Discriminator(lambda v: None if not isinstance(v, dict) else
                  "values" if "values" in v else "range"),
    BeforeValidator(_axis_form),
]


class Sweep(_Spec):
    kp: GainAxis  # (N s/m)
    ki: GainAxis  # (N/m)


class Variation(_Spec):
    """One front per value of ``key`` (``plant.v0``, ``plant.friction_scale``, ...)."""

    key: str
    values: tuple[float | str, ...]  # str for a choice field (plant.friction)
    labels: tuple[str, ...]

    def apply(self, plant: Plant, value) -> Plant:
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
    cameras: Annotated[tuple[str, ...], BeforeValidator(_as_tuple)] = ()
    series: bool = False


@dataclasses.dataclass(frozen=True)
class Case:
    """One (variation value, plant) of an experiment; ``label`` is "" without ``vary``."""

    index: int
    label: str
    value: float | None
    plant: Plant


def _plant_form(value):
    """A mapping of plant fields -> :class:`Plant`, each field checked by its Quantity."""
    if value is None or isinstance(value, Plant):
        return value or Plant()
    if not isinstance(value, dict):
        raise _Invalid("", f"expected a mapping of plant fields, got {_show(value)}")
    for key in value:
        if key not in PLANT_FIELDS:
            raise _Invalid(str(key), f"unknown key (expected one of: {', '.join(PLANT_FIELDS)})")
    try:
        return Plant(**value)
    except PlantError as err:
        raise _Invalid(err.key, err.reason) from None


def _controllers_form(value):
    """``mpi`` means ``[mpi]``; each controller at most once; a user's class must load."""
    listed = isinstance(value, list)
    names = value if listed else [value]
    for i, name in enumerate(names):
        where = f"[{i}]" if listed else ""
        name = name.name if isinstance(name, Controller) else name
        if not isinstance(name, str) or (":" not in name and name not in _BUILTIN):
            raise _Invalid(where, f"expected one of {', '.join(_BUILTIN)} or "
                                  f"path/to/file.py:ClassName, got {_show(name)}")
        if ":" in name:
            try:
                load_class(name)
            except InputError as err:
                raise _Invalid(where, str(err).removeprefix("controller: ")) from None
    if len(set(map(str, names))) != len(names):
        raise _Invalid("", "expected each controller at most once")
    return tuple(n.name if isinstance(n, Controller) else n for n in names)


_BUILTIN = BUILTIN_NAMES


class Experiment(_Spec):
    """A validated experiment file; ``source`` is the file it came from."""

    model_config = ConfigDict(strict=True, frozen=True, allow_inf_nan=False,
                              arbitrary_types_allowed=True)
    _internal: ClassVar[tuple[str, ...]] = ("source",)

    name: str
    description: Annotated[str, BeforeValidator(lambda v: "" if v is None else v)] = ""
    kind: Annotated[ExperimentKind, _Choice] = ExperimentKind.SWEEP
    backend: Annotated[Backend, _Choice] = Backend.ONE_D
    controller: Annotated[tuple[str, ...], Field(min_length=1),
                          BeforeValidator(_controllers_form)]
    params: dict[str, Any] = Field(default_factory=dict)  # for a user's controller class
    plant: Annotated[Plant, BeforeValidator(_plant_form)] = Plant()
    duration: _Positive = NOMINAL_DURATION
    sweep: Sweep
    vary: Variation | None = None
    bounds: Bounds | None = None
    # The plants the gains must hold for (slipmj.core.uncertainty), around ``plant``.
    uncertainty: UncertaintySet | None = None
    figures: Annotated[tuple[str, ...], BeforeValidator(_as_tuple)] = ()
    method: Annotated[Method, _Choice] = Method.AUTO
    dt: _Positive | None = None
    chunk_size: Annotated[int, Field(ge=1)] = DEFAULT_CHUNK_SIZE
    snapshots: Annotated[Snapshots | None, BeforeValidator(_snapshots_form)] = None
    source: str = Field(default="<string>", exclude=True)

    @field_validator("name")
    @classmethod
    def _name(cls, value):
        if not _NAME.match(value):
            raise _Invalid("", f"expected letters, digits, '_', '-' or '.', got {value!r}")
        return value

    @field_validator("params")
    @classmethod
    def _params(cls, value):
        try:
            FrozenParams(value)  # what the controller value will hold: plain data only
        except InputError as err:
            where, _, reason = str(err).partition(": ")  # "params.w[0]: expected ..."
            raise _Invalid(where.removeprefix("params").lstrip("."), reason) from None
        return value

    @field_validator("vary", mode="before")
    @classmethod
    def _vary_form(cls, value, info):
        """``{plant.mass: [..]}`` or ``{plant.mass: {values: [..], labels: [..]}}``."""
        if value is None or value == {} or isinstance(value, Variation):
            return value or None
        if not isinstance(value, dict):
            raise _Invalid("", f"expected a mapping of one key to its values, got {_show(value)}")
        for key in value:
            if key not in VARY_KEYS:
                raise _Invalid(str(key), f"unknown key (expected one of: {', '.join(VARY_KEYS)})")
        if len(value) != 1:
            raise _Invalid("", f"expected one key, got {len(value)} ({', '.join(value)})")
        (key, spec), = value.items()
        labels, at = None, key
        if isinstance(spec, dict):
            for k in spec:
                if k not in ("values", "labels"):
                    raise _Invalid(f"{key}.{k}", "unknown key (expected one of: values, labels)")
            if "values" not in spec:
                raise _Invalid(f"{key}.values", "missing (expected a list of numbers)")
            labels, spec, at = spec.get("labels"), spec["values"], f"{key}.values"
        field = key.split(".", 1)[1]
        if field in PLANT_FIELDS and not quantity(field).numeric:
            values = _choice_list(spec, at, quantity(field).choices)
        else:
            values = _number_list(spec, at, integer=key == "plant.seed")
        if labels is None:
            labels = [_default_label(key, v) for v in values]
        elif (not isinstance(labels, list) or len(labels) != len(values)
              or not all(isinstance(x, str) for x in labels)):
            raise _Invalid(f"{key}.labels", f"expected a list of {len(values)} strings, one "
                                            f"per value, got {_show(labels)}")
        if len(set(labels)) != len(values) or len(set(values)) != len(values):
            raise _Invalid(key, "expected distinct values (and labels)")
        variation = Variation(key=key, values=values, labels=tuple(labels))
        for i, v in enumerate(values):
            try:
                variation.apply(info.data.get("plant", Plant()), v)
            except PlantError as err:
                raise _Invalid(f"{at}[{i}]", f"plant.{err.key}: {err.reason}") from None
        return variation

    @field_validator("uncertainty", mode="before")
    @classmethod
    def _uncertainty_form(cls, value, info):
        if value is None or isinstance(value, UncertaintySet):
            return value
        return parse_uncertainty(value, info.data.get("plant", Plant()))

    @model_validator(mode="after")
    def _consistent(self):
        if "robust" in self.figures and self.uncertainty is None:
            raise _Invalid("uncertainty", "missing (the robust figure needs a set)")
        if self.uncertainty is not None:
            if self.vary is not None:
                raise _Invalid("uncertainty", "expected no vary beside it (the set already "
                                              "varies the plant)")
            if self.backend is not Backend.ONE_D or self.kind is not ExperimentKind.SWEEP:
                raise _Invalid("uncertainty", "expected only in a sweep on the 1d backend "
                                              "(check chosen gains in MuJoCo with "
                                              "slipmj.analysis.robust_mujoco)")
        if self.kind is ExperimentKind.TIME_RESPONSE and self.n_pairs > MAX_TIME_RESPONSE_PAIRS:
            raise _Invalid("sweep", f"expected at most {MAX_TIME_RESPONSE_PAIRS} gain pairs "
                                    f"for a time_response, got {self.n_pairs}")
        allowed = FIGURES[self.kind]
        for i, f in enumerate(self.figures):
            if f not in allowed:
                raise _Invalid(f"figures[{i}]", f"expected one of {', '.join(allowed)} for kind "
                                                f"{self.kind.value}, got {_show(f)}")
        figures = self.figures or _default_figures(self.kind, self.vary, self.bounds) + (
            ("robust",) if self.uncertainty is not None else ())
        object.__setattr__(self, "figures", tuple(dict.fromkeys(figures)))
        if "feasible" in self.figures and self.bounds is None:
            raise _Invalid("bounds", "missing (the feasible figure needs max_force and max_slip)")
        if self.snapshots is not None and self.kind is not ExperimentKind.TIME_RESPONSE:
            raise _Invalid("snapshots", "expected only in a time_response experiment (one "
                                        "picture set per gain pair)")
        if self.params and all(c in _BUILTIN for c in self.controller):
            raise _Invalid("params", "expected only with a user's controller class (pi and "
                                     "mpi take none)")
        return self

    # -- what the runner uses -----------------------------------------------------------

    @property
    def controllers(self) -> tuple[Controller, ...]:
        """The controllers as values: PI, MPI, or a user's class with ``params`` (equal
        on every call, so they key dicts and compare with ``==``)."""
        return tuple(Controller(c, {} if c in _BUILTIN else self.params)
                     for c in self.controller)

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
        return [Case(i, label, value, self.vary.apply(self.plant, value))
                for i, (label, value) in enumerate(zip(self.vary.labels, self.vary.values))]

    def to_dict(self) -> dict:
        """The resolved config as plain data; :func:`from_mapping` reads it back unchanged."""
        out = self.model_dump(mode="json", exclude={"vary", "plant", "sweep", "uncertainty"},
                              exclude_none=True)
        if not self.params:
            del out["params"]
        out["plant"] = self.plant.to_dict()
        out["sweep"] = {"kp": self.kp.to_dict(), "ki": self.ki.to_dict()}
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


def _show(value) -> str:
    if isinstance(value, (dict, list)):
        return "a mapping" if isinstance(value, dict) else "a list"
    return "nothing (null)" if value is None else f"{type(value).__name__} {value!r}"


def _choice_list(value, key: str, choices) -> tuple:
    value = value if isinstance(value, list) else [value]
    for i, v in enumerate(value):
        if v not in choices:
            raise _Invalid(f"{key}[{i}]", f"expected one of {', '.join(choices)}, got {_show(v)}")
    return tuple(value)


def _number_list(value, key: str, *, integer: bool = False) -> tuple:
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        value = [value]
    if not isinstance(value, list) or not value:
        raise _Invalid(key, f"expected a non-empty list of numbers, got {_show(value)}")
    for i, v in enumerate(value):
        ok = isinstance(v, int) if integer else isinstance(v, (int, float))
        if isinstance(v, bool) or not ok or not np.isfinite(v):
            raise _Invalid(f"{key}[{i}]", f"expected {'an integer' if integer else 'a number'}"
                                          f", got {_show(v)}")
    return tuple(float(v) for v in value)


def _default_label(key: str, value: float) -> str:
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
    figs = ("fronts",) if vary is not None else ("pareto", "gains_vs_objectives")
    return figs + (("feasible",) if bounds is not None else ())


# -- pydantic's errors in slipmj's words -------------------------------------------------

_WHAT = {"float_type": "a number", "int_type": "an integer", "string_type": "a string",
         "dict_type": "a mapping", "model_type": "a mapping", "tuple_type": "a list",
         "finite_number": "a finite number", "int_from_float": "an integer"}


def _path(loc) -> str:
    """``("sweep", "kp", "range", "num")`` -> ``"sweep.kp.num"``; list indices as ``[i]``."""
    if len(loc) >= 3 and loc[0] == "sweep" and loc[2] in ("range", "values"):
        loc = loc[:2] + loc[3:]  # the tag of the gain-axis union is not a key of the file
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def _message(error: dict) -> tuple[str, str]:
    """(key path, reason) of one pydantic error, in the wording of slipmj's messages."""
    kind, ctx, given = error["type"], error.get("ctx") or {}, error.get("input")
    key, cause = _path(error["loc"]), ctx.get("error")
    if isinstance(cause, UncertaintyError):  # every bad entry of the set, one line each
        return "", "\n".join(cause.lines)
    if isinstance(cause, _Invalid):  # our own check: it names its key relative to loc
        if cause.key:
            key = f"{key}{cause.key}" if cause.key.startswith("[") or not key else \
                f"{key}.{cause.key}"
        return key, cause.reason
    if kind == "missing":
        return key, "missing (required key)"
    if kind in ("greater_than", "greater_than_equal"):
        bound = ctx.get("gt", ctx.get("ge"))
        what = "an integer" if isinstance(bound, int) else "a number"
        return key, f"expected {what} {'>' if 'gt' in ctx else '>='} {bound:g}, got {given!r}"
    if kind == "enum":
        names = ctx["expected"].replace("'", "").replace(" or ", ", ")
        return key, f"expected one of {names}, got {_show(given)}"
    if kind == "too_short":
        return key, f"expected a non-empty list, got {_show(given)}"
    if kind in ("union_tag_invalid", "union_tag_not_found"):
        return key, ("expected {start, stop, num}, {values: [...]} or a list of numbers, "
                     f"got {_show(given)}")
    if kind in _WHAT:
        return key, f"expected {_WHAT[kind]}, got {_show(given)}"
    return key, error["msg"]


def from_mapping(raw, source: str = "<string>", *, overridden=()) -> Experiment:
    """Validates the parsed YAML ``raw`` (a dict) into an :class:`Experiment`."""
    if raw is None:
        raise ConfigError(source, "", "the file is empty (expected a mapping with name, "
                                      "controller, sweep)")
    if not isinstance(raw, dict):
        raise ConfigError(source, "", f"expected a mapping at the top, got {_show(raw)}")
    try:
        return Experiment.model_validate(raw).replace(source=str(source))
    except ValidationError as err:
        key, reason = _message(err.errors(include_url=False)[0])
        if not key and "\n" in reason:  # one line per bad entry, each naming the file
            reason = reason.replace("\n", f"\n{source}: ")
        if any(key == o or key.startswith((o + ".", o + "[")) for o in overridden):
            reason += " (set with --set)"
        raise ConfigError(source, key, reason) from None


# -- YAML, overrides and loading --------------------------------------------------------


class _Loader(yaml.SafeLoader):
    """SafeLoader that also reads ``1e-5`` as a float (YAML 1.2)."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                   |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
                   |\.[0-9_]+(?:[eE][-+][0-9]+)?
                   |[-+]?\.(?:inf|Inf|INF)
                   |\.(?:nan|NaN|NAN))$""", re.VERBOSE),
    list("-+0123456789."),
)


def parse_yaml(text: str, source: str = "<string>"):
    """YAML text -> Python objects (safe loader); syntax errors become ConfigError."""
    try:
        return yaml.load(text, Loader=_Loader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else "?"
        problem = getattr(err, "problem", None) or str(err).splitlines()[0]
        raise ConfigError(source, "", f"YAML syntax error at {where}: {problem}") from None


def parse_override(text: str, source: str = "--set") -> tuple[str, Any]:
    """``"sweep.kp.num=5"`` -> ``("sweep.kp.num", 5)``; the value is read as YAML."""
    key, sep, value = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ConfigError(source, "--set", f"expected KEY=VALUE, got {text!r}")
    try:
        parsed = yaml.load(value, Loader=_Loader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError:
        parsed = value
    return key, parsed


def apply_overrides(raw: dict, overrides, source: str = "<string>") -> dict:
    """Sets each ``(dotted.key, value)`` in a copy of ``raw``.

    ``vary.plant.v0=[1, 2]`` replaces the variation (a file has at most one);
    ``vary=null`` removes it. Other paths create mappings as needed.
    """
    raw = copy.deepcopy(raw) if isinstance(raw, dict) else {}
    for key, value in overrides:
        parts = key.split(".")
        if parts[0] == "vary" and len(parts) > 1:
            vkey = ".".join(parts[1:])
            current = raw.get("vary")
            head = next((k for k in (current or {}) if vkey == k or vkey.startswith(k + ".")),
                        None)
            if head is not None and head != vkey:  # vary.plant.v0.labels=[...]
                spec = current[head]
                if not isinstance(spec, dict):
                    spec = {"values": spec}
                spec[vkey[len(head) + 1:]] = value
                raw["vary"] = {head: spec}
            else:
                raw["vary"] = {vkey: value}
            continue
        if parts[0] == "uncertainty" and len(parts) > 2 and parts[1] == "plant":
            parts = [parts[0], f"plant.{parts[2]}", *parts[3:]]  # its keys hold a dot
        node = raw
        for i, part in enumerate(parts[:-1]):
            nxt = node.get(part)
            if nxt is None:
                nxt = node[part] = {}
            if not isinstance(nxt, dict):
                raise ConfigError(source, ".".join(parts[: i + 1]),
                                  f"--set {key}: expected a mapping here, got {_show(nxt)}")
            node = nxt
        node[parts[-1]] = value
    return raw


def load(path, overrides=()) -> Experiment:
    """Reads, overrides and validates an experiment file.

    Args:
      path: the YAML file.
      overrides: ``["KEY=VALUE", ...]`` strings or ``(key, value)`` pairs.
    """
    source = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as err:
        raise ConfigError(source, "", f"cannot read the file ({err.strerror or err})") from None
    except UnicodeDecodeError as err:
        raise ConfigError(source, "", f"not UTF-8 text (byte {err.start}): expected a YAML "
                                      "experiment file") from None
    raw = parse_yaml(text, source)
    pairs = [parse_override(o, source) if isinstance(o, str) else tuple(o) for o in overrides]
    if pairs:
        if raw is not None and not isinstance(raw, dict):
            raise ConfigError(source, "", f"expected a mapping at the top, got {_show(raw)}")
        raw = apply_overrides(raw or {}, pairs, source)
    return from_mapping(raw, source, overridden=[k for k, _ in pairs])
