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

import contextlib
import hashlib
import importlib
import importlib.util
import inspect
import os
import sys
import weakref
from pathlib import Path

import numpy as np

from slipmj.errors import ControllerError, InputError, SimulationError, SlipmjError, one_line


def build_user(name: str, params: dict, kp, ki) -> CheckedController:
    """The user's class ``name`` built for gains ``kp``, ``ki`` (each ``(n,)``) as
    ``Class(kp=..., ki=..., **params)``, wrapped in :class:`CheckedController`."""
    cls = load_class(name)
    kp, ki = (
        np.array(g, dtype=float)
        for g in np.broadcast_arrays(
            np.atleast_1d(np.asarray(kp, float)), np.atleast_1d(np.asarray(ki, float))
        )
    )
    try:
        with user_code(name, "__init__"):
            obj = cls(kp=kp.copy(), ki=ki.copy(), **params)
    except ControllerError as err:
        if not isinstance(err.__cause__, TypeError):
            raise
        raise InputError(
            f"controller: {name}: cannot be built as "
            f"{cls.__name__}(kp=..., ki=..., **params): "
            f"{one_line(err.__cause__)}"
        ) from None
    return CheckedController(obj, name, kp, ki)


class user_code:  # noqa: N801 - used as a context manager, like contextlib's
    """Runs a user's code (``with user_code(name, method): ...``) so that it cannot break
    slipmj's own output: what it prints goes to stderr (stdout may be ``--json``), and an
    exception or ``sys.exit`` in it becomes :class:`~slipmj.errors.ControllerError`, one
    line naming ``name``, ``method`` and the exception. slipmj's own errors (raised by
    the checks inside) and Ctrl-C pass unchanged. A working folder it changes
    (``os.chdir``) is changed back, so that slipmj's relative paths (``--out runs/x``)
    still name the folders the user meant and nothing is written elsewhere.

    ``home``: a descriptor of the working folder to return to, held by the caller (a
    control step then costs two attribute writes, a ``try`` and one system call);
    without one, the folder is opened here and closed again.
    """

    __slots__ = ("name", "method", "_stdout", "_home", "_own")

    def __init__(self, name: str, method: str, home: int | None = None):
        self.name, self.method, self._home = name, method, home

    def __enter__(self):
        self._stdout = sys.stdout
        sys.stdout = sys.stderr
        self._own = self._home is None
        if self._own:
            self._home = working_folder()
        return self

    def __exit__(self, kind, err, tb) -> None:
        sys.stdout = self._stdout
        if self._home is not None:
            with contextlib.suppress(OSError):
                os.fchdir(self._home)
            if self._own:
                os.close(self._home)
                self._home = None
        if err is None or isinstance(err, (SlipmjError, KeyboardInterrupt)):
            return
        if isinstance(err, SystemExit):
            what = (
                f"called sys.exit({err.code!r}) (a controller returns forces; it cannot end slipmj)"
            )
        elif isinstance(err, Exception):
            text = one_line(err)
            what = f"raised {type(err).__name__}" + (f": {text}" if text else "")
        else:
            return  # GeneratorExit and the like: Python's own business
        raise ControllerError(f"controller: {self.name}: {self.method} {what}") from err


def working_folder() -> int | None:
    """A descriptor of the current working folder (None where it cannot be opened)."""
    try:
        return os.open(".", os.O_RDONLY)
    except OSError:
        return None


def load_class(name: str):
    """The class named ``file.py:ClassName`` or ``module:ClassName``; InputError if not."""
    where, sep, cls_name = name.rpartition(":")
    if not sep or not where or not cls_name.isidentifier():
        raise InputError(
            f"controller: expected path/to/file.py:ClassName or "
            f"package.module:ClassName, got {name!r}"
        )
    module = _load_file(where) if where.endswith(".py") else _import(where)
    cls = getattr(module, cls_name, None)
    if not inspect.isclass(cls):
        raise InputError(f"controller: {where} has no class {cls_name!r}")
    for method, signature in (("reset", "reset(velocity)"), ("step", "step(velocity, dt)")):
        if not callable(getattr(cls, method, None)):
            raise InputError(
                f"controller: {cls_name} has no method {signature} "
                "(see slipmj.core.controllers.SlipController)"
            )
    return cls


#: The user's own modules each loaded controller module imported (module name -> files).
_IMPORTED: dict[str, tuple[Path, ...]] = {}


def source_files(cls) -> tuple[Path, ...]:
    """The files a user's class ``cls`` comes from: its module's file and the files of
    the user's own modules that loading it imported (not the standard library's or
    installed packages', which the environment versions), in a fixed order. A chunk's
    key hashes them, so editing a helper module the controller imports computes again;
    files the controller opens itself are not among them."""
    files = []
    with contextlib.suppress(OSError, TypeError):
        files.append(Path(inspect.getfile(cls)))
    files.extend(_IMPORTED.get(cls.__module__, ()))
    return tuple(dict.fromkeys(files))


def _users_files(before: set) -> tuple[Path, ...]:
    """Files of the modules imported since ``before`` (names in sys.modules) that are the
    user's own: not in the standard library, site-packages or slipmj."""
    import sysconfig

    skip = {Path(p).resolve() for k, p in sysconfig.get_paths().items() if k != "scripts"}
    skip.add(Path(__file__).resolve().parents[1])  # slipmj itself
    found = []
    for name in sorted(set(sys.modules) - before):
        file = getattr(sys.modules.get(name), "__file__", None)
        if not file or not file.endswith(".py"):
            continue
        path = Path(file).resolve()
        if not any(path.is_relative_to(s) for s in skip):
            found.append(path)
    return tuple(found)


def _load_file(path: str):
    file = Path(path)
    if not file.is_file():
        what = "no such file" if not file.exists() else "not a regular file"
        raise InputError(f"controller: {path}: {what}")
    key = "slipmj_user_controller_" + hashlib.sha256(str(file.resolve()).encode()).hexdigest()[:12]
    if key in sys.modules:
        return sys.modules[key]
    spec = importlib.util.spec_from_file_location(key, file)
    # A path ending in .py (the only kind that reaches here) always gets a spec with a loader.
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    before = set(sys.modules)
    with _loading(path, imports_pass=False):
        spec.loader.exec_module(module)
    sys.modules[key] = module
    _IMPORTED[key] = _users_files(before)
    return module


def _import(module_name: str):
    before = set(sys.modules)
    try:
        with _loading(module_name, imports_pass=True):
            module = importlib.import_module(module_name)
    except ImportError as err:
        raise InputError(f"controller: cannot import {module_name} ({one_line(err)})") from None
    if module_name in set(sys.modules) - before:
        _IMPORTED[module_name] = _users_files(before)
    return module


@contextlib.contextmanager
def _loading(where: str, *, imports_pass: bool):
    """A user's file or module runs its top level: whatever it raises (or a sys.exit)
    is one InputError naming ``where``; with ``imports_pass`` an ImportError passes, for
    the caller to word."""
    try:
        with user_code(where, "loading"):
            yield
    except ControllerError as err:
        cause = err.__cause__
        if imports_pass and isinstance(cause, ImportError):
            raise cause from None
        why = (
            f"it calls sys.exit({cause.code!r})"
            if isinstance(cause, SystemExit)
            else f"{type(cause).__name__}: {one_line(cause)}"
        )
        raise InputError(f"controller: {where}: cannot be loaded ({why})") from cause


class CheckedController:
    """A user's controller whose every command is checked: shape ``(n,)``, finite.

    Attributes ``kp``, ``ki`` are the gains it was built with (for the results).
    """

    def __init__(self, inner, name: str, kp: np.ndarray, ki: np.ndarray):
        self.inner, self.name = inner, name
        self.kp, self.ki = kp, ki
        self.n = kp.shape[0]
        self._home = working_folder()  # returned to after every call (user_code)
        if self._home is not None:
            weakref.finalize(self, os.close, self._home)

    def _checked(self, force, method: str) -> np.ndarray:
        try:
            force = np.asarray(force, dtype=float)
        except (TypeError, ValueError):
            raise InputError(
                f"controller: {self.name}.{method} returned "
                f"{type(force).__name__}, expected a float array of shape "
                f"({self.n},)"
            ) from None
        if force.shape != (self.n,):
            raise InputError(
                f"controller: {self.name}.{method} returned shape "
                f"{force.shape}, expected ({self.n},): one force per simulation"
            )
        if not np.all(np.isfinite(force)):
            bad = int(np.sum(~np.isfinite(force)))
            raise SimulationError(
                f"controller: {self.name}.{method} returned a non-finite "
                f"force for {bad} of {self.n} simulation(s)"
            )
        return force

    def reset(self, velocity) -> np.ndarray:
        with user_code(self.name, "reset", self._home):
            return self._checked(self.inner.reset(np.array(velocity, dtype=float)), "reset")

    def step(self, velocity, dt: float) -> np.ndarray:
        with user_code(self.name, "step", self._home):
            return self._checked(self.inner.step(np.array(velocity, dtype=float), dt), "step")
