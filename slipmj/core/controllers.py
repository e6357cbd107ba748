"""Slip-suppression controllers: linear PI and monotonic PI (MPI).

Both controllers map the *measured* slip velocity ``v`` (m/s, positive = slipping
along gravity) to a commanded normal (grip) force (N):

    h' = v                        (integral of the measured slip velocity, m)
    p  = K_I h + K_P v            (the PI law, paper eqs. 8-9, N)
    PI : f = max(p, 0)
    MPI: f = max(max_{s <= t} p(s), 0)   (the force never decreases)

Gains are arrays of shape ``(n,)``: one controller object drives ``n`` simulations
at once, which is how a gain sweep runs in both the 1-D model and MuJoCo.

Two ways to use the same law:

* Continuous time (the 1-D integrator): the plant integrates ``h`` itself and asks
  :meth:`PIController.law` and :meth:`PIController.command` for the force.
* Discrete time (MuJoCo, a real gripper): :meth:`PIController.reset` then
  :meth:`PIController.step` once per control period; the object keeps ``integral``
  and ``peak`` as explicit state.

The discrete form is the :class:`SlipController` protocol: any class with ``reset`` and
``step`` on ``(n,)`` arrays, built as ``Class(kp=..., ki=..., **params)``, runs in both
models (:mod:`slipmj.core.user_controllers` loads a user's class by name).

Which controller a run uses is one frozen, hashable value, :class:`Controller`: the
built-in laws are the constants :data:`PI` and :data:`MPI`, a user's class is
``Controller("path/to/file.py:ClassName", {"key": value})`` with its params frozen.
Two values built from the same name and params are equal and hash alike, so they key
dicts and compare with ``==`` wherever they were made.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

from slipmj.errors import InputError

#: The names of the built-in laws, in the order tables and messages list them.
BUILTIN_NAMES = ("pi", "mpi")


class FrozenParams(Mapping):
    """A read-only, hashable mapping of a user's controller's keyword arguments.

    Values are frozen on the way in (a list becomes a tuple, a mapping a FrozenParams,
    NumPy scalars and arrays plain numbers and tuples) and :meth:`thaw` gives them back
    as plain lists and dicts, as YAML wrote them. Equality and hash are by value and
    ignore the order of the keys.
    """

    __slots__ = ("_items",)

    def __init__(self, items: Mapping | None = None, *, _where: str = "params"):
        if items is not None and not isinstance(items, Mapping):
            raise InputError(f"{_where}: expected a mapping, got {type(items).__name__}")
        self._items = {k: _freeze(v, f"{_where}.{k}") for k, v in (items or {}).items()}

    def __getitem__(self, key):
        return self._items[key]

    def __iter__(self) -> Iterator:
        return iter(self._items)

    def __len__(self) -> int:
        return len(self._items)

    def __hash__(self) -> int:  # not cached: a pickled copy lives in another process
        return hash(frozenset(self._items.items()))

    def __eq__(self, other) -> bool:
        return isinstance(other, Mapping) and dict(self.items()) == dict(other.items())

    def __repr__(self) -> str:
        return f"FrozenParams({self.thaw()!r})"

    def thaw(self) -> dict:
        """The params as plain data (dicts, lists, scalars): what the constructor gets."""
        return {k: _thaw(v) for k, v in self._items.items()}


def _freeze(value, where: str):
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Mapping):
        return FrozenParams(value, _where=where)
    if isinstance(value, (list, tuple, np.ndarray)):
        items = value.tolist() if isinstance(value, np.ndarray) else value
        return tuple(_freeze(v, f"{where}[{i}]") for i, v in enumerate(items))
    raise InputError(
        f"{where}: expected numbers, strings, booleans, lists or mappings, "
        f"got {type(value).__name__}"
    )


def _thaw(value):
    if isinstance(value, FrozenParams):
        return value.thaw()
    if isinstance(value, tuple):
        return [_thaw(v) for v in value]
    return value


@dataclass(frozen=True, init=False)
class Controller:
    """Which controller a run uses: a built-in law or a user's class, by value.

    Attributes:
      name: ``"pi"``, ``"mpi"``, ``"path/to/file.py:ClassName"`` (a file, relative to
        the current folder) or ``"package.module:ClassName"``; what tables and file
        names write.
      params: keyword arguments of a user's class (``Class(kp=..., ki=..., **params)``),
        frozen (:class:`FrozenParams`); the built-in laws take none.

    Equal names and params make equal values with equal hashes. Build one with
    ``Controller(name, params)`` or :meth:`of` (which also takes a Controller).
    """

    name: str
    params: FrozenParams

    def __init__(self, name: str, params: Mapping[str, Any] | None = None):
        if not isinstance(name, str):
            raise InputError(f"controller: expected a name, got {name!r}")
        object.__setattr__(self, "name", name)
        object.__setattr__(
            self, "params", params if isinstance(params, FrozenParams) else FrozenParams(params)
        )
        if not self.builtin and ":" not in self.name:
            raise InputError(
                f"controller: expected {', '.join(BUILTIN_NAMES)}, "
                "path/to/file.py:ClassName or package.module:ClassName, got "
                f"{self.name!r}"
            )
        if self.builtin and self.params:
            raise InputError(
                f"controller: {self.name} takes no params (they are for a user's controller class)"
            )

    @classmethod
    def of(cls, value: Controller | str, params: Mapping | None = None) -> Controller:
        """``value`` as a Controller: a Controller itself, or a name with ``params``."""
        if isinstance(value, Controller):
            if params:
                raise InputError("controller: params given twice")
            return value
        return cls(value, params)

    def __str__(self) -> str:
        return self.name

    @property
    def builtin(self) -> bool:
        """True for the paper's laws (PI, MPI), False for a user's class."""
        return self.name in BUILTIN_NAMES

    @property
    def monotonic(self) -> bool:
        """True for MPI (the commanded force never decreases)."""
        return self.name == "mpi"

    @property
    def label(self) -> str:
        """How figures name it: "PI", "MPI", or the class name."""
        return self.name.upper() if self.builtin else self.name.rpartition(":")[2]

    def fingerprint(self) -> dict:
        """What identifies the controller's behaviour, for chunk keys: the name, the params
        and, for a user's class, the SHA-256 of its source files (its own and the user's
        modules it imports: :func:`slipmj.core.user_controllers.source_files`; an edited
        controller is a new computation). JSON-ready."""
        if self.builtin:
            return {"name": self.name}
        from slipmj.core.user_controllers import load_class, source_files

        cls = load_class(self.name)
        h = hashlib.sha256()
        files = source_files(cls)
        for file in files:  # its own file, then the user's modules it imports
            try:
                data = file.read_bytes()
            except OSError:
                data = b""
            h.update(f"{file}\0{len(data)}\0".encode() if file != files[0] else b"")
            h.update(data)
        if not files:
            h.update(self.name.encode())
        return {
            "name": self.name,
            "params": self.params.thaw(),
            "source_sha256": h.hexdigest(),
        }

    def build(self, kp, ki) -> Any:
        """The controller object for gains ``kp``, ``ki`` (each scalar or ``(n,)``): a
        :class:`PIController`, or the user's class wrapped in
        :class:`~slipmj.core.user_controllers.CheckedController`."""
        if self.builtin:
            return PIController(kp, ki, monotonic=self.monotonic)
        from slipmj.core.user_controllers import build_user

        return build_user(self.name, self.params.thaw(), kp, ki)


#: The paper's linear PI law (paper eqs. 8-9), f = max(K_I h + K_P v, 0).
PI = Controller("pi")
#: The monotonic PI law: the running maximum of the PI output (the force never drops).
MPI = Controller("mpi")


def builtin(controller: Controller | str) -> Controller:
    """:data:`PI` or :data:`MPI` from ``controller`` (or its name); InputError for a
    user's class (for the solvers that know only the paper's laws)."""
    controller = Controller.of(controller)
    if not controller.builtin:
        raise InputError(
            f"controller: {controller.name} is not a built-in law "
            f"(expected {', '.join(BUILTIN_NAMES)})"
        )
    return controller


@runtime_checkable
class SlipController(Protocol):
    """What slipmj needs of a slip controller, in the 1-D model and in MuJoCo alike.

    A controller drives ``n`` simulations at once. It is built as
    ``Class(kp=kp, ki=ki, **params)`` with ``kp`` (N s/m) and ``ki`` (N/m) float arrays of
    shape ``(n,)`` (a controller may ignore them) and the experiment's ``params``, and has
    two methods, each taking the *measured* slip velocity (m/s, positive = slipping along
    gravity) of every simulation, ``(n,)``, and returning the commanded total normal force
    (N), ``(n,)`` finite:

    * ``reset(velocity)``: clears the state at t = 0 and returns the first command (the
      fingers apply it at t = 0, through the actuator's lag if there is one);
    * ``step(velocity, dt)``: advances the state by one control period ``dt`` (s) and
      returns the command held over the next period.

    The gripper only pushes: a negative command is applied as 0 N. :class:`PIController`
    follows this protocol; ``examples/user_pi.py`` is the same law written outside the
    package.
    """

    def reset(self, velocity: np.ndarray) -> np.ndarray: ...

    def step(self, velocity: np.ndarray, dt: float) -> np.ndarray: ...


def gain_arrays(kp, ki, *, check_values: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """The gains as two new float arrays of one shape ``(n,)``, from scalars or arrays.

    Raises InputError for any other shape and, with ``check_values``, for gains that are
    not finite or negative (the laws of this module need K_P, K_I >= 0; a user's
    controller may take any value).
    """
    kp = np.atleast_1d(np.asarray(kp, dtype=float))
    ki = np.atleast_1d(np.asarray(ki, dtype=float))
    kp, ki = (np.array(g) for g in np.broadcast_arrays(kp, ki))
    if kp.ndim != 1:
        raise InputError(f"gains: expected scalars or 1-D arrays, got shape {kp.shape}")
    if check_values:
        if not (np.all(np.isfinite(kp)) and np.all(np.isfinite(ki))):
            raise InputError("gains: expected finite numbers")
        if np.any(kp < 0) or np.any(ki < 0):
            raise InputError("gains: expected values >= 0 (kp in N s/m, ki in N/m)")
    return kp, ki


class PIController:
    """PI (``monotonic=False``) or MPI (``monotonic=True``) slip controller.

    Args:
      kp: proportional gains K_P, N s/m, scalar or shape ``(n,)``, each >= 0.
      ki: integral gains K_I, N/m, scalar or shape ``(n,)``, each >= 0.
      monotonic: True for MPI (the commanded force is the running maximum).

    State (after :meth:`reset`), each of shape ``(n,)``:
      integral: h, the integral of the measured slip velocity, m.
      peak: running maximum of the PI output p, N (used by MPI only).
      last_velocity: the previous measured velocity, m/s (trapezoidal integral).
    """

    def __init__(self, kp, ki, *, monotonic: bool = False):
        self.kp, self.ki = gain_arrays(kp, ki)
        self.monotonic = bool(monotonic)
        n = self.kp.shape[0]
        self.integral = np.zeros(n)
        self.peak = np.full(n, -np.inf)
        self.last_velocity = np.zeros(n)

    @classmethod
    def of(cls, controller: Controller | str, kp, ki) -> PIController:
        """The law ``controller`` (:data:`PI`, :data:`MPI` or their names) for these gains."""
        return cls(kp, ki, monotonic=builtin(controller).monotonic)

    @property
    def controller(self) -> Controller:
        """:data:`MPI` or :data:`PI`."""
        return MPI if self.monotonic else PI

    @property
    def n(self) -> int:
        """Number of simulations (gain pairs) this controller drives."""
        return self.kp.shape[0]

    # -- the law itself, shared by the continuous and discrete forms ---------------

    def law(self, integral, velocity):
        """Raw PI output p = K_I h + K_P v, N (may be negative)."""
        return self.ki * integral + self.kp * velocity

    def command(self, raw, peak):
        """Commanded force from the raw PI output and its running maximum, N.

        PI ignores ``peak``; MPI commands ``max(peak, raw)``. Both clamp at 0 because
        a gripper can only push.
        """
        if self.monotonic:
            raw = np.maximum(raw, peak)
        return np.maximum(raw, 0.0)

    # -- discrete-time use (MuJoCo, hardware) ---------------------------------------

    def reset(self, velocity=0.0) -> np.ndarray:
        """Clears the state and returns the first command for ``velocity`` (m/s).

        The integral starts at 0, so the first command is ``K_P v``: the fingers
        already squeeze with the controller's first output at t = 0.
        """
        velocity = np.broadcast_to(np.asarray(velocity, dtype=float), (self.n,))
        self.integral = np.zeros(self.n)
        self.last_velocity = velocity.copy()
        raw = self.law(self.integral, velocity)
        self.peak = raw.copy()
        return self.command(raw, self.peak)

    def step(self, velocity, dt: float) -> np.ndarray:
        """Advances the state by ``dt`` seconds and returns the new command, N.

        Args:
          velocity: measured slip velocity at the end of the period, m/s, ``(n,)``.
          dt: control period, s.

        The integral uses the trapezoidal rule between the previous and the current
        sample, second-order accurate in ``dt``.
        """
        velocity = np.broadcast_to(np.asarray(velocity, dtype=float), (self.n,))
        self.integral = self.integral + 0.5 * dt * (self.last_velocity + velocity)
        self.last_velocity = velocity.copy()
        raw = self.law(self.integral, velocity)
        self.peak = np.maximum(self.peak, raw)
        return self.command(raw, self.peak)
