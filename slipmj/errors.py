"""slipmj's errors: one small hierarchy, raised by the domain, shown by the command line.

Every error slipmj raises on purpose is a :class:`SlipmjError`. Its ``str()`` is one
line that says *what* was wrong and *why* (``FILE: plant.mass: expected a value > 0 kg,
got -1.0``), so the command line can print it as it is and exit with status 2; Python
callers can catch a subclass. The classes also derive from the built-in exception a
Python user would expect (``ValueError`` for a bad value, ``RuntimeError`` for a
missing capability), so ``except ValueError`` keeps working.

Only :mod:`slipmj.cli` turns errors into messages and exit codes.
"""

from __future__ import annotations

from pathlib import Path


class SlipmjError(Exception):
    """Base of every error slipmj raises on purpose; ``str()`` is one line."""


class InputError(SlipmjError, ValueError):
    """A value given by the user is out of range or of the wrong kind."""


class FieldError(InputError):
    """A field of a described parameter set (:mod:`slipmj.core.quantity`: the plant, the
    gripper's settings) is out of its range or of the wrong kind; ``key`` names it."""

    def __init__(self, key: str, reason: str):
        super().__init__(f"{key}: {reason}")
        self.key = key
        self.reason = reason


class PlantError(FieldError):
    """A plant parameter is out of its physical range; ``key`` names the field."""


class ConfigError(InputError):
    """A bad experiment file or override: ``FILE: KEY.PATH: expected ...``, one line."""

    def __init__(self, source, key: str, reason: str):
        self.source, self.key, self.reason = str(source), key, reason
        where = f"{self.source}: {key}" if key else self.source
        super().__init__(f"{where}: {reason}")


class LimitError(InputError):
    """The work asked for cannot finish or fit; the message gives the estimate and the
    setting that lifts the limit."""


class NotApplicableError(InputError):
    """A solver was asked for a case it does not cover (e.g. the closed form with lag)."""


class ModelError(SlipmjError, ValueError):
    """A MuJoCo model file lacks an element slipmj needs, or cannot be compiled."""


class DamagedFileError(SlipmjError, ValueError):
    """A file slipmj wrote earlier (a table, a chunk, a config) cannot be read back."""

    def __init__(self, path, reason: str):
        self.path, self.reason = Path(path), reason
        super().__init__(f"{path}: {reason}")


class OutputError(SlipmjError, OSError):
    """An output place cannot be written: a folder where a file name is expected (or the
    other way round), a read-only folder, a full disk. Raised before the work starts
    where it can be foreseen (:func:`slipmj.atomic.check_output_file`)."""


class RunFolderError(SlipmjError):
    """A run folder is in use by another writer, or holds another run's results."""


class UnavailableError(SlipmjError, RuntimeError):
    """Something this machine lacks: a headless GL library, a video writer, a backend."""


class SimulationError(SlipmjError, RuntimeError):
    """A simulation blew up or left the physical range it is valid in."""


class ControllerError(SlipmjError, RuntimeError):
    """A user's controller class raised or called ``sys.exit`` while being loaded, built,
    reset or stepped; the message names the class, the method and the exception (the
    original is its ``__cause__``, shown by ``slipmj --debug``)."""


def one_line(text: object) -> str:
    """``text`` with its line breaks (and runs of blanks) folded into single spaces: an
    error from elsewhere (MuJoCo, a user's class) may span lines; slipmj's are one."""
    return " ".join(str(text).split())
