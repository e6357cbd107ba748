"""The experiment schema: pydantic models, strict (no strings read as numbers, no booleans
as integers), frozen, and closed (``extra="forbid"``: an unknown key is an error that
:mod:`.messages` words with the known ones).

Pydantic checks types, bounds, required and unknown keys (:mod:`.messages` words its
errors); what it cannot say (a key's meaning depends on another's) raises
:class:`~.messages.Invalid`. The plant and the gripper are the dataclasses whose fields
describe themselves (:mod:`slipmj.core.quantity`); they are read by their own checks.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import TYPE_CHECKING, Annotated, Any, Generic, Literal, TypeVar

import numpy as np
import yaml
from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Discriminator,
    Field,
    RootModel,
    Strict,
    Tag,
    create_model,
    field_serializer,
    field_validator,
    model_serializer,
    model_validator,
)

from slipmj.core.choices import Backend, Method
from slipmj.core.controllers import BUILTIN_NAMES, FrozenParams
from slipmj.core.plant import FIELDS as PLANT_FIELDS
from slipmj.core.plant import NOMINAL_DURATION, Plant, quantity
from slipmj.core.user_controllers import load_class
from slipmj.errors import FieldError, InputError, PlantError
from slipmj.experiments import catalog
from slipmj.experiments.schema.messages import Invalid, known_keys, plain_text, show
from slipmj.experiments.uncertainty import UncertaintySet
from slipmj.experiments.uncertainty import parse as parse_uncertainty
from slipmj.gripper.settings import SETTINGS, GripperSettings
from slipmj.ladder import rungs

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


#: Figures each kind can draw (the one table of them: slipmj.experiments.catalog).
FIGURES = {kind: catalog.names(kind.value) for kind in ExperimentKind}
#: What ``vary`` may change: plant fields, the friction scale, and (MuJoCo) the rung of
#: the realism ladder: its scene and gripper settings (slipmj.ladder.rungs).
RUNG_KEY = "rung"
VARY_KEYS = (*(f"plant.{f}" for f in PLANT_FIELDS if f != "lag_start"), "plant.friction_scale")
VARY_KEYS += (RUNG_KEY,)
#: An experiment's name (its run folder's): letters, digits, '_', '-' or '.'.
NAME = r"^[A-Za-z0-9][A-Za-z0-9_.-]*$"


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
_Count = Annotated[int, Field(ge=1)]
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


class GainValues(_Spec):
    """An explicit list of gains."""

    values: _Gains


def _axis_form(value):
    """``[10, 20]`` and ``10`` mean ``{values: [...]}``; a mapping picks its own form."""
    if isinstance(value, (list, int, float)) and not isinstance(value, bool):
        return {"values": value if isinstance(value, list) else [value]}
    if isinstance(value, dict) and "values" in value:
        extra = sorted(set(value) & {"start", "stop", "num"})
        if extra:
            raise Invalid(extra[0], "give either values or start/stop/num, not both")
    return value


def _axis_tag(value) -> str | None:
    """The form of a gain axis: a mapping (or model) with ``values`` or without."""
    keys = value if isinstance(value, dict) else getattr(type(value), "model_fields", None)
    return None if keys is None else "values" if "values" in keys else "range"


GainAxis = Annotated[
    Annotated[GainRange, Tag("range")] | Annotated[GainValues, Tag("values")],
    Discriminator(_axis_tag),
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
    budget: _Count = 900  # simulations per controller and case
    seed: int = 0
    baseline: Annotated[Baseline, _Choice] = Baseline.RANDOM
    reference: str = "auto"  # auto | none | a finished grid run's folder

    @model_serializer(mode="wrap")
    def _as_file(self, dump):
        """A grid's file form is its gains; a search's holds its settings too."""
        out = dump(self)
        return out if self.method is SweepMethod.SEARCH else {k: out[k] for k in ("kp", "ki")}


# -- vary: one front per value of one key -------------------------------------------------

_Item = TypeVar("_Item")
_Items = Annotated[tuple[_Item, ...], Field(strict=False, min_length=1)]  # _Item: strict


class _VaryList(RootModel[_Items[_Item]], Generic[_Item]):
    """``vary: {plant.mass: [1.0, 1.5]}`` (or a single value): the values alone."""

    model_config = ConfigDict(frozen=True)


class _VaryMapping(_Spec, Generic[_Item]):
    """``vary: {plant.mass: {values: [...], labels: [...]}}``."""

    values: _Items[_Item]
    labels: Annotated[tuple[Annotated[str, Strict()], ...], Field(strict=False)] | None = None


@dataclass(frozen=True)
class _Given:
    """One ``vary`` entry as validated (plain data, so that an experiment pickles for a
    pool's workers): its values, its labels (None: the defaults), and its form."""

    values: tuple
    labels: tuple[str, ...] | None
    mapping: bool  # given as {values: ..., labels: ...}


def _given(entry) -> _Given:
    if isinstance(entry, _VaryMapping):
        labels = None if entry.labels is None else tuple(entry.labels)
        return _Given(tuple(entry.values), labels, True)
    return _Given(tuple(entry.root), None, False)


def _vary_tag(value):
    """The form of one ``vary`` entry: a mapping, else a list (a single value: a list of one)."""
    return "mapping" if isinstance(value, (dict, _VaryMapping)) else "list"


def _item_type(key: str):
    """What one value of ``vary``'s ``key`` is: a rung's name, a choice field's name, an
    integer (``plant.seed``) or a number (no string read as one)."""
    if key == RUNG_KEY:
        return Literal[tuple(rungs.BY_NAME)]
    field = key.split(".", 1)[1]
    q = quantity(field) if field in PLANT_FIELDS else None
    if q is not None and q.choices:
        return Literal[q.choices]
    return Annotated[int if q is not None and q.integer else float, Strict()]


def _entry(key: str):
    item = _item_type(key)
    one = BeforeValidator(lambda v: v if isinstance(v, (list, dict)) else [v])
    either = (
        Annotated[_VaryList[item], Tag("list")]  # type: ignore[valid-type]
        | Annotated[_VaryMapping[item], Tag("mapping")]  # type: ignore[valid-type]
    )
    entry = Annotated[either, Discriminator(_vary_tag), one, AfterValidator(_given)]
    return entry | None, Field(None, alias=key)


class _VaryBase(_Spec):
    """One front per value of one key (``plant.v0``, ``plant.friction_scale``, ``rung``...):
    a mapping of that one key to its values."""

    @model_validator(mode="after")
    def _one_key(self):
        given = [
            f.alias for n, f in type(self).model_fields.items() if getattr(self, n) is not None
        ]
        if len(given) != 1:
            raise Invalid("", f"expected one key, got {len(given)} ({', '.join(given)})")
        labels, values = self.labels, self.values
        if len(labels) != len(values):
            got = show(list(labels))
            raise Invalid(
                f"{self.key}.labels",
                f"expected a list of {len(values)} strings, one per value, got {got}",
            )
        for i, label in enumerate(labels):  # a carriage return once broke the run's pareto.csv
            plain_text(label, f"{self.key}.labels[{i}]", "a label")
        if len(set(labels)) != len(values) or len(set(values)) != len(values):
            raise Invalid(self.key, "expected distinct values (and labels)")
        return self

    @property
    def _entry(self):
        return next(v for n in type(self).model_fields if (v := getattr(self, n)) is not None)

    @property
    def key(self) -> str:
        return next(
            f.alias or n for n, f in type(self).model_fields.items() if getattr(self, n) is not None
        )

    @property
    def at(self) -> str:
        """Where the values are in the file: ``plant.mass`` or ``plant.mass.values``."""
        return self.key + (".values" if self._entry.mapping else "")

    @property
    def values(self) -> tuple:
        """Names (a rung, a choice field), else numbers as floats."""
        given = self._entry.values
        return tuple(given) if isinstance(given[0], str) else tuple(float(v) for v in given)

    @property
    def labels(self) -> tuple[str, ...]:
        """The labels given, or each value's symbol, value and unit."""
        given = self._entry.labels
        return tuple(given) if given is not None else tuple(self._label(v) for v in self.values)

    def _label(self, value) -> str:
        if self.key == RUNG_KEY:
            return str(value)
        field = self.key.split(".", 1)[1]
        if field == "friction_scale":
            return f"friction x {value:g}"
        if isinstance(value, str):
            return f"{field} {value}"
        q = quantity(field)
        return f"{q.symbol or field} = {value:g} {q.unit}".strip()

    def apply(self, plant: Plant, value) -> Plant:
        if self.key == RUNG_KEY:  # a rung changes the gripper, not the plant
            return plant
        field = self.key.split(".", 1)[1]
        if field == "friction_scale":
            return plant.scaled_friction(value)
        return plant.replace(**{field: int(value) if field == "seed" else value})

    @model_serializer
    def _as_file(self) -> dict:
        """The resolved file form: the key, its values and their labels."""
        values = [int(v) if self.key == "plant.seed" else v for v in self.values]
        return {self.key: {"values": values, "labels": list(self.labels)}}


def _vary_mapping(value):
    """``vary:`` is a mapping of one key to its values; empty, none."""
    if value is None or value == {} or isinstance(value, (dict, _VaryBase)):
        return value or None
    raise Invalid("", f"expected a mapping of one key to its values, got {show(value)}")


if TYPE_CHECKING:
    Variation = _VaryBase
else:  # a field per key of VARY_KEYS (aliased: the key holds a dot), each of its own type
    Variation = create_model(
        "Variation",
        __base__=_VaryBase,
        __doc__=_VaryBase.__doc__,
        **{key.replace(".", "_"): _entry(key) for key in VARY_KEYS},
    )


class Bounds(_Spec):
    """The feasible rectangle of Sec. V: MNF <= max_force (N), TSD <= max_slip (m)."""

    max_force: _Positive
    max_slip: _Positive


class Ladder(_Spec):
    """``ladder:`` of a realism-ladder experiment (``vary: {rung: [...]}``; docs/ladder.md).

    ``reference``: the rung every other is compared with in the claims table, one of the
    run's rungs (never chosen by a label). ``solver_check``: also run every rung with the
    tighter solver (``GripperSettings(solver="tight")`` at half the step) and say, per
    claim and per shift, whether it holds under both (slipmj.ladder.claims).
    """

    reference: str = "L0"
    solver_check: bool = False


class Snapshots(_Spec):
    """Pictures of the MuJoCo grasp for each gain pair of a time response (slipmj render):
    ``width`` x ``height`` pixels from ``cameras`` (empty = every camera of the scene);
    ``series``: also each picture beside the run's time series, with a cursor at its
    instant (``*_series.png``)."""

    width: _Count = 480
    height: _Count = 360
    cameras: _Names = ()
    series: bool = False


def _plant_form(value):
    """A mapping of plant fields -> :class:`Plant`, each field checked by its Quantity."""
    if value is None or isinstance(value, Plant):
        return value or Plant()
    if not isinstance(value, dict):
        raise Invalid("", f"expected a mapping of plant fields, got {show(value)}")
    known_keys(value, PLANT_FIELDS)
    try:
        return Plant(**value)
    except PlantError as err:
        raise Invalid(err.key, err.reason) from None


def _controllers_form(value):
    """``mpi`` means ``[mpi]``; each controller at most once; a user's class must load."""
    names = value if isinstance(value, list) else [value]
    for i, name in enumerate(names):
        where = f"[{i}]" if isinstance(value, list) else ""
        if not isinstance(name, str) or (":" not in name and name not in BUILTIN_NAMES):
            raise Invalid(
                where,
                f"expected one of {', '.join(BUILTIN_NAMES)} or "
                f"path/to/file.py:ClassName, got {show(name)}",
            )
        plain_text(name, where, "a name")
        if ":" in name:
            try:
                load_class(name)
            except InputError as err:
                raise Invalid(where, str(err).removeprefix("controller: ")) from None
    if len(set(names)) != len(names):
        raise Invalid("", "expected each controller at most once")
    return tuple(names)


#: The keys of ``gripper:``: every gripper setting but the scene, which is the file's own
#: ``scene:`` (a path in it is read relative to the file; RunPlan.gripper joins them).
GRIPPER_KEYS = tuple(k for k in SETTINGS if k != "scene")


def _gripper_form(value):
    """A mapping of gripper settings -> :class:`GripperSettings`, each setting checked by
    its Quantity (slipmj.gripper.settings, the one definition)."""
    if value is None or isinstance(value, GripperSettings):
        return value
    if not isinstance(value, dict):
        raise Invalid("", f"expected a mapping of gripper settings, got {show(value)}")
    known_keys(value, GRIPPER_KEYS)
    try:
        return GripperSettings(**value)
    except FieldError as err:
        raise Invalid(err.key, err.reason) from None


class Experiment(_Spec):
    """A validated experiment file; ``source`` is the file it came from."""

    name: Annotated[str, Field(pattern=NAME)]  # the run folder's: messages.py words it
    description: Annotated[str, BeforeValidator(lambda v: "" if v is None else v)] = ""
    kind: Annotated[ExperimentKind, _Choice] = ExperimentKind.SWEEP
    backend: Annotated[Backend, _Choice] = Backend.ONE_D
    controller: Annotated[tuple[str, ...], Field(min_length=1), BeforeValidator(_controllers_form)]
    #: for a user's controller class; none (or ``{}``): no keyword arguments
    params: Annotated[dict[str, Any] | None, BeforeValidator(lambda v: v or None)] = None
    plant: Annotated[Plant, BeforeValidator(_plant_form)] = Plant()
    duration: _Positive = NOMINAL_DURATION
    sweep: Sweep
    vary: Annotated[Variation | None, BeforeValidator(_vary_mapping)] = None
    bounds: Bounds | None = None
    ladder: Ladder | None = None  # vary.rung only: the claims' reference and solver check
    # The plants the gains must hold for (slipmj.experiments.uncertainty), around ``plant``.
    uncertainty: UncertaintySet | None = None
    figures: _Names = ()
    method: Annotated[Method, _Choice] = Method.AUTO
    dt: _Positive | None = None
    chunk_size: _Count = DEFAULT_CHUNK_SIZE
    snapshots: Annotated[  # ``true``: the default pictures; ``false``: none
        Snapshots | None, BeforeValidator(lambda v: {} if v is True else None if v is False else v)
    ] = None
    #: MuJoCo only: a shipped scene's short name or a scene description / MJCF file
    #: (relative to the experiment file), and the gripper's settings.
    scene: str | None = None
    gripper: Annotated[GripperSettings | None, BeforeValidator(_gripper_form)] = None
    source: str = Field(default="<string>", exclude=True)

    @field_validator("params")
    @classmethod
    def _params(cls, value):
        if value is None:
            return None
        try:
            FrozenParams(value)  # what the controller value will hold: plain data only
        except InputError as err:
            where, _, reason = str(err).partition(": ")  # "params.w[0]: expected ..."
            raise Invalid(where.removeprefix("params").lstrip("."), reason) from None
        return value

    @field_validator("vary")
    @classmethod
    def _vary_fits_the_plant(cls, vary, info):
        """Each value of ``vary`` makes a valid plant (``plant.mass: [-1]`` does not)."""
        for i, v in enumerate(() if vary is None else vary.values):
            try:
                vary.apply(info.data.get("plant", Plant()), v)
            except PlantError as err:
                raise Invalid(f"{vary.at}[{i}]", f"plant.{err.key}: {err.reason}") from None
        return vary

    @field_validator("uncertainty", mode="before")
    @classmethod
    def _uncertainty_form(cls, value, info):
        """A set around the validated ``plant``; UncertaintyError has a line per entry."""
        return None if value is None else parse_uncertainty(value, info.data.get("plant", Plant()))

    @model_validator(mode="after")
    def _consistent(self):
        """The rules between keys, checked on the figures the run draws (the file's, or
        its kind's defaults), which the validated experiment then holds, each once."""
        drawn = self.model_copy(update={"figures": self.figures or catalog.defaults(self)})
        broken = next(_broken_rules(drawn), None)
        if broken is not None:
            raise Invalid(*broken)
        return drawn.model_copy(update={"figures": tuple(dict.fromkeys(drawn.figures))})

    @property
    def kp(self) -> GainRange | GainValues:
        return self.sweep.kp

    @property
    def ki(self) -> GainRange | GainValues:
        return self.sweep.ki

    @property
    def is_ladder(self) -> bool:
        """A realism-ladder run: ``vary: {rung: [...]}``, one front per rung (its cases carry
        the rungs' gripper settings; the run writes the claims tables)."""
        return self.vary is not None and self.vary.key == RUNG_KEY

    @property
    def n_pairs(self) -> int:
        return len(self.kp.values) * len(self.ki.values)

    @field_serializer("uncertainty")
    def _set_as_file(self, uset: UncertaintySet | None):
        return None if uset is None else uset.spec.to_dict()

    def to_dict(self) -> dict:
        """The resolved config as plain data (:func:`from_mapping` reads it back unchanged):
        every key the run depends on, none that is null, the gripper without the scene (the
        file's own ``scene:``)."""
        return self.model_dump(mode="json", exclude_none=True, exclude={"gripper": {"scene"}})

    def to_yaml(self) -> str:
        return yaml.safe_dump(self.to_dict(), sort_keys=False)

    def replace(self, **changes) -> Experiment:
        """A copy with some fields changed (not validated again)."""
        return self.model_copy(update=changes)


# -- what the validators share ----------------------------------------------------------


def _broken_rules(e: Experiment):
    """``(key, what was expected)`` for each rule between keys that ``e`` breaks, in the
    order they are reported."""
    one_d, mujoco = e.backend is Backend.ONE_D, e.backend is Backend.MUJOCO
    sweep, search = e.kind is ExperimentKind.SWEEP, e.sweep.method is SweepMethod.SEARCH
    rung = e.is_ladder
    if e.uncertainty is not None and e.vary is not None:
        yield "uncertainty", "expected no vary beside it (the set already varies the plant)"
    if e.uncertainty is not None and not (one_d and sweep):
        yield (
            "uncertainty",
            (
                "expected only in a sweep on the 1d backend "
                "(check chosen gains in MuJoCo with slipmj robust verify)"
            ),
        )
    if not sweep and e.n_pairs > MAX_TIME_RESPONSE_PAIRS:
        yield (
            "sweep",
            (
                f"expected at most {MAX_TIME_RESPONSE_PAIRS} gain pairs "
                f"for a time_response, got {e.n_pairs}"
            ),
        )
    allowed = FIGURES[e.kind]
    for i, f in enumerate(e.figures):
        if f not in allowed:
            yield (
                f"figures[{i}]",
                (f"expected one of {', '.join(allowed)} for kind {e.kind.value}, got {show(f)}"),
            )
    yield from catalog.unmet(e)  # what each figure named needs of the file
    if e.snapshots is not None and sweep:
        yield (
            "snapshots",
            ("expected only in a time_response experiment (one picture set per gain pair)"),
        )
    if e.method is not Method.AUTO and not one_d:
        yield (
            "method",
            (
                "expected only with backend 1d (MuJoCo has one solver; its step is dt), "
                f"got {e.method.value}"
            ),
        )
    for key in ("scene", "gripper"):
        if getattr(e, key) is not None and not mujoco:
            yield key, "expected only with backend mujoco"
    if rung and not mujoco:
        yield "vary.rung", "expected only with backend mujoco"
    for key in ("scene", "gripper"):
        if rung and getattr(e, key) is not None:
            yield key, "expected none beside vary.rung (each rung sets its own)"
    if e.ladder is not None and not rung:
        yield "ladder", "expected only with vary.rung (the realism ladder's claims)"
    # the claims' reference rung, given or the default (L0): checked before anything
    # runs, not when the claims are written at the end of a long run
    reference = e.ladder.reference if e.ladder is not None else Ladder().reference
    if rung and e.vary is not None and reference not in e.vary.values:
        got = show(reference) if e.ladder is not None else f"{reference} (the default)"
        yield (
            "ladder.reference",
            f"expected one of the run's rungs ({', '.join(map(str, e.vary.values))}), got {got}",
        )
    if e.ladder is not None and e.ladder.solver_check and e.dt is not None:
        yield "dt", "expected none beside ladder.solver_check (the check halves each rung's step)"
    if e.ladder is not None and e.ladder.solver_check and search:
        yield (
            "ladder.solver_check",
            "expected only with sweep.method grid (the check reruns each rung's grid)",
        )
    if search and not sweep:
        yield "sweep.method", "expected grid for a time_response (a search is for sweeps)"
    for axis in ("kp", "ki"):
        values = getattr(e.sweep, axis).values
        if search and not min(values) < max(values):
            yield f"sweep.{axis}", "expected a range (min < max) for method search, got one value"
    if e.params and all(c in BUILTIN_NAMES for c in e.controller):
        yield "params", "expected only with a user's controller class (pi and mpi take none)"
