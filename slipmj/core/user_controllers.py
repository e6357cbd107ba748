"""Which controller a run uses: a built-in law (``pi``, ``mpi``) or a user's class.

A user's controller is named ``path/to/file.py:ClassName`` (a file, relative to the
current folder) or ``package.module:ClassName`` (an importable module), and follows
:class:`~slipmj.core.controllers.SlipController`. The value that names it, with the
``params`` its constructor gets, is :class:`~slipmj.core.controllers.Controller`;
:func:`build_user` makes the object for ``n`` gain pairs and wraps it in
:class:`CheckedController`, which turns a wrong shape or a non-finite command into one
clear error naming the class.

Problems with the name (no such file, no such class, a missing method, a constructor that
refuses the arguments) are :class:`~slipmj.errors.InputError`, one line.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import inspect
import sys
from pathlib import Path

import numpy as np

from slipmj.errors import InputError, SimulationError


def build_user(name: str, params: dict, kp, ki) -> CheckedController:
    """The user's class ``name`` built for gains ``kp``, ``ki`` (each ``(n,)``) as
    ``Class(kp=..., ki=..., **params)``, wrapped in :class:`CheckedController`."""
    cls = load_class(name)
    kp, ki = (np.array(g, dtype=float) for g in np.broadcast_arrays(
        np.atleast_1d(np.asarray(kp, float)), np.atleast_1d(np.asarray(ki, float))))
    try:
        obj = cls(kp=kp.copy(), ki=ki.copy(), **params)
    except TypeError as err:
        raise InputError(f"controller: {name}: cannot be built as "
                         f"{cls.__name__}(kp=..., ki=..., **params): {err}") from None
    return CheckedController(obj, name, kp, ki)


def load_class(name: str):
    """The class named ``file.py:ClassName`` or ``module:ClassName``; InputError if not."""
    where, sep, cls_name = name.rpartition(":")
    if not sep or not where or not cls_name.isidentifier():
        raise InputError(f"controller: expected path/to/file.py:ClassName or "
                         f"package.module:ClassName, got {name!r}")
    module = _load_file(where) if where.endswith(".py") else _import(where)
    cls = getattr(module, cls_name, None)
    if not inspect.isclass(cls):
        raise InputError(f"controller: {where} has no class {cls_name!r}")
    for method, signature in (("reset", "reset(velocity)"), ("step", "step(velocity, dt)")):
        if not callable(getattr(cls, method, None)):
            raise InputError(f"controller: {cls_name} has no method {signature} "
                             "(see slipmj.core.controllers.SlipController)")
    return cls


def _load_file(path: str):
    file = Path(path)
    if not file.is_file():
        raise InputError(f"controller: {path}: no such file")
    key = "slipmj_user_controller_" + hashlib.sha256(
        str(file.resolve()).encode()).hexdigest()[:12]
    if key in sys.modules:
        return sys.modules[key]
    spec = importlib.util.spec_from_file_location(key, file)
    module = importlib.util.module_from_spec(spec)
    try:
        spec.loader.exec_module(module)
    except Exception as err:  # the user's file: whatever it raises, say where
        raise InputError(f"controller: {path}: cannot be loaded "
                         f"({type(err).__name__}: {err})") from None
    sys.modules[key] = module
    return module


def _import(module_name: str):
    try:
        return importlib.import_module(module_name)
    except ImportError as err:
        raise InputError(f"controller: cannot import {module_name} ({err})") from None


class CheckedController:
    """A user's controller whose every command is checked: shape ``(n,)``, finite.

    Attributes ``kp``, ``ki`` are the gains it was built with (for the results).
    """

    def __init__(self, inner, name: str, kp: np.ndarray, ki: np.ndarray):
        self.inner, self.name = inner, name
        self.kp, self.ki = kp, ki
        self.n = kp.shape[0]

    def _checked(self, force, method: str) -> np.ndarray:
        try:
            force = np.asarray(force, dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"controller: {self.name}.{method} returned "
                             f"{type(force).__name__}, expected a float array of shape "
                             f"({self.n},)") from None
        if force.shape != (self.n,):
            raise InputError(f"controller: {self.name}.{method} returned shape "
                             f"{force.shape}, expected ({self.n},): one force per simulation")
        if not np.all(np.isfinite(force)):
            bad = int(np.sum(~np.isfinite(force)))
            raise SimulationError(f"controller: {self.name}.{method} returned a non-finite "
                                  f"force for {bad} of {self.n} simulation(s)")
        return force

    def reset(self, velocity) -> np.ndarray:
        return self._checked(self.inner.reset(np.array(velocity, dtype=float)), "reset")

    def step(self, velocity, dt: float) -> np.ndarray:
        return self._checked(self.inner.step(np.array(velocity, dtype=float), dt), "step")
