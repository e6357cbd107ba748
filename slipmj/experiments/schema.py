"""Experiment files: YAML in, a validated, typed :class:`Experiment` out.

Shape of a file (``experiments/fig08_mpi_pareto.yaml``)::

    name: fig08_mpi_pareto
    description: MPI, Pareto front of MNF vs TSD, v0 = 1 m/s (paper Fig. 8)
    kind: sweep                 # sweep | time_response
    backend: 1d                 # 1d | mujoco
    controller: [mpi, pi]       # pi | mpi, or a list of both
    plant: {mass: 1.0, mu: 0.7, mu_static: 1.0, v0: 1.0, tau: 0.0, noise_psd: 0.0}
    duration: 10.0              # (s)
    sweep:
      kp: {start: 10, stop: 100, num: 91}   # (N s/m); or {values: [10, 20]}, or [10, 20]
      ki: {start: 10, stop: 500, num: 491}  # (N/m)
    vary: {plant.v0: [1, 2, 3]}             # optional: one front per value
    bounds: {max_force: 40, max_slip: 0.05} # optional: the feasible rectangle (N, m)
    figures: [pareto, pareto_gains]         # optional: which figures to draw

``vary`` takes one key: ``plant.v0``, ``plant.tau``, ``plant.mass``, ``plant.noise_psd``
(or any other plant field) or ``plant.friction_scale``, which multiplies both ``mu`` and
``mu_static``. Its value is a list, or ``{values: [...], labels: [...]}`` to name the
curves (``Model-``, ``Model_n``, ``Model+``).

Every problem raises :class:`ConfigError`, one line: ``FILE: KEY.PATH: what was
expected``. ``--set KEY=VALUE`` overrides (:func:`apply_overrides`) act on the raw
mapping before validation, so they are checked exactly like the file.

YAML note: PyYAML follows YAML 1.1, where ``1e-5`` (no dot) is a string. The loader
here is ``yaml.SafeLoader`` with the YAML 1.2 float rule added, so ``noise_psd: 1e-5``
means the number.
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass
from enum import Enum
from pathlib import Path

import numpy as np
import yaml

from slipmj.core.choices import Backend, Method
from slipmj.core.controllers import ControllerKind
from slipmj.core.grids import gain_grid
from slipmj.core.plant import NOMINAL_DURATION, Plant
from slipmj.errors import ConfigError, PlantError

#: Gain pairs a ``time_response`` experiment may record (each keeps ~10^4 samples).
MAX_TIME_RESPONSE_PAIRS = 20
#: Gain pairs computed and stored together; a resumed run redoes at most one chunk.
DEFAULT_CHUNK_SIZE = 5000


class ExperimentKind(str, Enum):
    SWEEP = "sweep"  # metrics over a gain grid: fronts, Pareto gains
    TIME_RESPONSE = "time_response"  # a few gain pairs with their time series


#: Figures each kind can draw (experiment_plots draws them).
FIGURES = {
    ExperimentKind.TIME_RESPONSE: ("time_response",),
    ExperimentKind.SWEEP: ("pareto", "pareto_gains", "gains_vs_objectives", "fronts",
                           "front_gains", "feasible"),
}

#: Plant fields and their units, for labels and messages.
PLANT_UNITS = {
    "mass": "kg", "gravity": "m/s^2", "mu": "", "mu_static": "", "v0": "m/s",
    "disturbance": "N", "tau": "s", "noise_psd": "(m/s)^2/Hz", "noise_dt": "s", "seed": "",
}
#: What ``vary`` may change: plant fields, and the friction scale.
VARY_KEYS = tuple(f"plant.{f}" for f in PLANT_UNITS) + ("plant.friction_scale",)
_VARY_SYMBOLS = {"plant.v0": "$v_0$", "plant.tau": "$T_{act}$", "plant.mass": "$m$",
                 "plant.noise_psd": "PSD", "plant.friction_scale": "friction x",
                 "plant.mu": r"$\mu$", "plant.mu_static": r"$\mu_{st}$"}

_TOP_KEYS = ("name", "description", "kind", "backend", "controller", "plant", "duration",
             "sweep", "vary", "bounds", "figures", "method", "dt", "chunk_size", "snapshots")
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")


class _Loader(yaml.SafeLoader):
    """SafeLoader that also reads ``1e-5`` as a float (YAML 1.2)."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                   |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
                   |\.[0-9_]+(?:[eE][-+][0-9]+)?
                   |[-+]?\.(?:inf|Inf|INF)
                   |\.(?:nan|NaN|NAN))$""", re.X),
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


# -- typed pieces -------------------------------------------------------------------


@dataclass(frozen=True)
class GainAxis:
    """Values of one gain, from ``{start, stop, num}`` (inclusive) or ``values``."""

    values: tuple[float, ...]
    start: float | None = None
    stop: float | None = None
    num: int | None = None

    def to_dict(self):
        if self.num is not None:
            return {"start": self.start, "stop": self.stop, "num": self.num}
        return {"values": list(self.values)}


@dataclass(frozen=True)
class Variation:
    """One front per value of ``key`` (``plant.v0``, ``plant.friction_scale``, ...)."""

    key: str
    values: tuple[float, ...]
    labels: tuple[str, ...]

    def apply(self, plant: Plant, value) -> Plant:
        field = self.key.split(".", 1)[1]
        if field == "friction_scale":
            return plant.scaled_friction(value)
        return plant.replace(**{field: value})

    def to_dict(self):
        return {self.key: {"values": list(self.values), "labels": list(self.labels)}}


@dataclass(frozen=True)
class Bounds:
    """The feasible rectangle of Sec. V: MNF <= max_force (N), TSD <= max_slip (m)."""

    max_force: float
    max_slip: float


@dataclass(frozen=True)
class Snapshots:
    """Pictures of the MuJoCo grasp for each gain pair of a time response (slipmj render).

    Attributes:
      width, height: pixels.
      cameras: camera names of the scene; empty = all of them.
    """

    width: int = 480
    height: int = 360
    cameras: tuple[str, ...] = ()


@dataclass(frozen=True)
class Case:
    """One (variation value, plant) of an experiment; ``label`` is "" without ``vary``."""

    index: int
    label: str
    value: float | None
    plant: Plant


@dataclass(frozen=True)
class Experiment:
    """A validated experiment file. ``source`` is the file it came from."""

    name: str
    description: str
    kind: ExperimentKind
    backend: Backend
    controllers: tuple[ControllerKind, ...]
    plant: Plant
    duration: float
    kp: GainAxis
    ki: GainAxis
    vary: Variation | None
    bounds: Bounds | None
    figures: tuple[str, ...]
    method: Method
    dt: float | None
    chunk_size: int
    source: str = "<string>"
    snapshots: Snapshots | None = None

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
        out = {
            "name": self.name,
            "description": self.description,
            "kind": self.kind.value,
            "backend": self.backend.value,
            "controller": [c.value for c in self.controllers],
            "plant": dataclasses.asdict(self.plant),
            "duration": self.duration,
            "sweep": {"kp": self.kp.to_dict(), "ki": self.ki.to_dict()},
            "figures": list(self.figures),
            "method": self.method.value,
            "dt": self.dt,
            "chunk_size": self.chunk_size,
        }
        if self.vary is not None:
            out["vary"] = self.vary.to_dict()
        if self.bounds is not None:
            out["bounds"] = dataclasses.asdict(self.bounds)
        if self.snapshots is not None:
            snaps = dataclasses.asdict(self.snapshots)
            snaps["cameras"] = list(self.snapshots.cameras)
            out["snapshots"] = snaps
        return out

    def to_yaml(self) -> str:
        return yaml.safe_dump(self.to_dict(), sort_keys=False)


# -- validation ---------------------------------------------------------------------


class _Checker:
    def __init__(self, source: str, overridden=()):
        self.source = source
        self.overridden = tuple(overridden)

    def fail(self, key: str, message: str):
        if any(key == o or key.startswith(o + ".") or key.startswith(o + "[")
               for o in self.overridden):
            message += " (set with --set)"
        raise ConfigError(self.source, key, message)

    def mapping(self, value, key: str, allowed) -> dict:
        if not isinstance(value, dict):
            self.fail(key, f"expected a mapping with keys {', '.join(allowed)}, "
                           f"got {_show(value)}")
        for k in value:
            if k not in allowed:
                path = f"{key}.{k}" if key else str(k)
                self.fail(path, f"unknown key (expected one of: {', '.join(allowed)})")
        return value

    def number(self, value, key: str, *, low=None, low_open=False, integer=False):
        if integer:
            ok = isinstance(value, int) and not isinstance(value, bool)
            what = "an integer"
        else:
            ok = isinstance(value, (int, float)) and not isinstance(value, bool)
            what = "a number"
        if not ok:
            self.fail(key, f"expected {what}, got {_show(value)}")
        if not math.isfinite(value):
            self.fail(key, f"expected a finite number, got {value!r}")
        if low is not None and (value <= low if low_open else value < low):
            self.fail(key, f"expected {what} {'>' if low_open else '>='} {low:g}, got {value!r}")
        return value if integer else float(value)

    def string(self, value, key: str) -> str:
        if not isinstance(value, str):
            self.fail(key, f"expected a string, got {_show(value)}")
        return value

    def choice(self, value, key: str, enum):
        names = [e.value for e in enum]
        if not isinstance(value, str) or value not in names:
            self.fail(key, f"expected one of {', '.join(names)}, got {_show(value)}")
        return enum(value)

    def number_list(self, value, key: str, *, low=None, low_open=False) -> tuple[float, ...]:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            value = [value]
        if not isinstance(value, list) or not value:
            self.fail(key, f"expected a non-empty list of numbers, got {_show(value)}")
        return tuple(self.number(v, f"{key}[{i}]", low=low, low_open=low_open)
                     for i, v in enumerate(value))


def _show(value) -> str:
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    if value is None:
        return "nothing (null)"
    return f"{type(value).__name__} {value!r}"


def _axis(c: _Checker, value, key: str) -> GainAxis:
    if isinstance(value, (list, int, float)) and not isinstance(value, bool):
        return GainAxis(c.number_list(value, key, low=0))
    c.mapping(value, key, ("start", "stop", "num", "values"))
    if "values" in value:
        extra = sorted(set(value) & {"start", "stop", "num"})
        if extra:
            c.fail(f"{key}.{extra[0]}", "give either values or start/stop/num, not both")
        return GainAxis(c.number_list(value["values"], f"{key}.values", low=0))
    for k in ("start", "stop", "num"):
        if k not in value:
            c.fail(f"{key}.{k}", "missing (expected start, stop and num, or values)")
    start = c.number(value["start"], f"{key}.start", low=0)
    stop = c.number(value["stop"], f"{key}.stop", low=start)
    num = c.number(value["num"], f"{key}.num", low=1, integer=True)
    if num == 1 and stop != start:
        c.fail(f"{key}.num", "expected num >= 2 when stop != start")
    values = tuple(float(v) for v in np.linspace(start, stop, num))
    return GainAxis(values, start, stop, num)


def _plant(c: _Checker, value, key: str = "plant") -> Plant:
    if value is None:
        return Plant()
    fields = tuple(f.name for f in dataclasses.fields(Plant))
    c.mapping(value, key, fields)
    kwargs = {}
    for k, v in value.items():
        if k == "seed":
            kwargs[k] = c.number(v, f"{key}.seed", low=0, integer=True)
        else:
            kwargs[k] = c.number(v, f"{key}.{k}")
    try:
        return Plant(**kwargs)
    except PlantError as err:
        c.fail(f"{key}.{err.key}", err.reason)


def _default_label(key: str, value: float) -> str:
    unit = PLANT_UNITS.get(key.split(".", 1)[1], "")
    symbol = _VARY_SYMBOLS.get(key, key.split(".", 1)[1])
    if key == "plant.friction_scale":
        return f"friction x {value:g}"
    return f"{symbol} = {value:g} {unit}".strip()


def _vary(c: _Checker, value, plant: Plant) -> Variation | None:
    if value is None or value == {}:
        return None
    c.mapping(value, "vary", VARY_KEYS)
    if len(value) != 1:
        c.fail("vary", f"expected one key, got {len(value)} ({', '.join(value)})")
    (key, spec), = value.items()
    path = f"vary.{key}"
    labels = None
    if isinstance(spec, dict):
        c.mapping(spec, path, ("values", "labels"))
        if "values" not in spec:
            c.fail(f"{path}.values", "missing (expected a list of numbers)")
        values = c.number_list(spec["values"], f"{path}.values")
        if spec.get("labels") is not None:
            labels = spec["labels"]
            if (not isinstance(labels, list) or len(labels) != len(values)
                    or not all(isinstance(s, str) for s in labels)):
                c.fail(f"{path}.labels", f"expected a list of {len(values)} strings, "
                                         f"one per value, got {_show(labels)}")
            labels = tuple(labels)
        values_key = f"{path}.values"
    else:
        values = c.number_list(spec, path)
        values_key = path
    if key == "plant.seed":
        c.fail(path, "expected a physical parameter (vary the seed by running again)")
    variation = Variation(key, values, labels or tuple(_default_label(key, v) for v in values))
    for i, v in enumerate(values):
        try:
            variation.apply(plant, v)
        except PlantError as err:
            c.fail(f"{values_key}[{i}]", f"plant.{err.key}: {err.reason}")
    if len(set(variation.labels)) != len(values):
        c.fail(path, "expected distinct values (and labels)")
    return variation


def from_mapping(raw, source: str = "<string>", *, overridden=()) -> Experiment:
    """Validates the parsed YAML ``raw`` (a dict) into an :class:`Experiment`."""
    c = _Checker(source, overridden)
    if raw is None:
        c.fail("", "the file is empty (expected a mapping with name, controller, sweep)")
    c.mapping(raw, "", _TOP_KEYS)
    for required in ("name", "controller", "sweep"):
        if required not in raw:
            c.fail(required, "missing (required key)")
    name = c.string(raw["name"], "name")
    if not _NAME.match(name):
        c.fail("name", f"expected letters, digits, '_', '-' or '.', got {name!r}")
    description = c.string(raw.get("description", ""), "description") if raw.get(
        "description") is not None else ""
    kind = c.choice(raw.get("kind", "sweep"), "kind", ExperimentKind)
    backend = c.choice(raw.get("backend", "1d"), "backend", Backend)
    ctrl = raw["controller"]
    if isinstance(ctrl, list):
        if not ctrl:
            c.fail("controller", "expected pi, mpi or a list of them, got an empty list")
        controllers = tuple(c.choice(v, f"controller[{i}]", ControllerKind)
                            for i, v in enumerate(ctrl))
        if len(set(controllers)) != len(controllers):
            c.fail("controller", "expected each controller at most once")
    else:
        controllers = (c.choice(ctrl, "controller", ControllerKind),)
    plant = _plant(c, raw.get("plant"))
    duration = c.number(raw.get("duration", NOMINAL_DURATION), "duration", low=0,
                        low_open=True)
    sweep = c.mapping(raw["sweep"], "sweep", ("kp", "ki"))
    for k in ("kp", "ki"):
        if k not in sweep:
            c.fail(f"sweep.{k}", "missing (expected {start, stop, num} or {values: [...]})")
    kp, ki = _axis(c, sweep["kp"], "sweep.kp"), _axis(c, sweep["ki"], "sweep.ki")
    n_pairs = len(kp.values) * len(ki.values)
    if kind is ExperimentKind.TIME_RESPONSE and n_pairs > MAX_TIME_RESPONSE_PAIRS:
        c.fail("sweep", f"expected at most {MAX_TIME_RESPONSE_PAIRS} gain pairs for a "
                        f"time_response, got {n_pairs}")
    vary = _vary(c, raw.get("vary"), plant)
    bounds = None
    if raw.get("bounds") is not None:
        b = c.mapping(raw["bounds"], "bounds", ("max_force", "max_slip"))
        for k in ("max_force", "max_slip"):
            if k not in b:
                c.fail(f"bounds.{k}", "missing (expected max_force in N and max_slip in m)")
        bounds = Bounds(c.number(b["max_force"], "bounds.max_force", low=0, low_open=True),
                        c.number(b["max_slip"], "bounds.max_slip", low=0, low_open=True))
    allowed = FIGURES[kind]
    if raw.get("figures") is None:
        figures = _default_figures(kind, vary, bounds)
    else:
        figs = raw["figures"]
        if not isinstance(figs, list) or not figs:
            c.fail("figures", f"expected a list from {', '.join(allowed)}, got {_show(figs)}")
        for i, f in enumerate(figs):
            if f not in allowed:
                c.fail(f"figures[{i}]", f"expected one of {', '.join(allowed)} for kind "
                                        f"{kind.value}, got {_show(f)}")
        if "feasible" in figs and bounds is None:
            c.fail("bounds", "missing (the feasible figure needs max_force and max_slip)")
        figures = tuple(dict.fromkeys(figs))
    method = c.choice(raw.get("method", "auto"), "method", Method)
    dt = None if raw.get("dt") is None else c.number(raw["dt"], "dt", low=0, low_open=True)
    chunk = c.number(raw.get("chunk_size", DEFAULT_CHUNK_SIZE), "chunk_size", low=1,
                     integer=True)
    snapshots = _snapshots(c, raw.get("snapshots"), kind)
    return Experiment(name, description, kind, backend, controllers, plant, duration, kp, ki,
                      vary, bounds, figures, method, dt, chunk, str(source), snapshots)


def _snapshots(c: _Checker, value, kind) -> Snapshots | None:
    """``snapshots: true`` or ``{width, height, cameras}``; time responses only."""
    if value is None or value is False:
        return None
    if kind is not ExperimentKind.TIME_RESPONSE:
        c.fail("snapshots", "expected only in a time_response experiment (one picture set "
                            "per gain pair)")
    if value is True:
        return Snapshots()
    m = c.mapping(value, "snapshots", ("width", "height", "cameras"))
    d = Snapshots()
    width = c.number(m.get("width", d.width), "snapshots.width", low=1, integer=True)
    height = c.number(m.get("height", d.height), "snapshots.height", low=1, integer=True)
    cams = m.get("cameras", [])
    if not isinstance(cams, list) or not all(isinstance(x, str) for x in cams):
        c.fail("snapshots.cameras", f"expected a list of camera names, got {_show(cams)}")
    return Snapshots(int(width), int(height), tuple(cams))


def _default_figures(kind, vary, bounds) -> tuple[str, ...]:
    if kind is ExperimentKind.TIME_RESPONSE:
        return ("time_response",)
    figs = ("fronts", "front_gains") if vary is not None else (
        "pareto", "pareto_gains", "gains_vs_objectives")
    return figs + (("feasible",) if bounds is not None else ())


# -- overrides and loading ------------------------------------------------------------


def parse_override(text: str, source: str = "--set") -> tuple[str, object]:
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
    import copy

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
    raw = parse_yaml(text, source)
    pairs = [parse_override(o, source) if isinstance(o, str) else tuple(o) for o in overrides]
    if pairs:
        if raw is not None and not isinstance(raw, dict):
            raise ConfigError(source, "", f"expected a mapping at the top, got {_show(raw)}")
        raw = apply_overrides(raw or {}, pairs, source)
    return from_mapping(raw, source, overridden=[k for k, _ in pairs])
