"""MuJoCo's own messages, as slipmj's: Python warnings, and no log file.

MuJoCo's default log handler prints every warning raw to stderr (``WARNING: XML contains
a 'NaN'. Please check it carefully.``, and a blank line) and appends it to
``MUJOCO_LOG.TXT`` in the current folder, the user's. :func:`route` installs a warning
handler of slipmj's (the bindings' ``set_mju_user_warning``) that turns each distinct
message into one Python warning (``MuJoCo: <message>``; the command line prints it as
``slipmj <command>: warning: MuJoCo: ...``), and turns the default handler's log file
off. MuJoCo's errors are exceptions already (the bindings raise ``ValueError`` or
``mujoco.FatalError``); with file logging off they write no file either.

A program that installed a warning handler of its own before importing slipmj keeps it.
"""

from __future__ import annotations

import contextlib
import re
import threading
import warnings

import mujoco

from slipmj.errors import one_line

#: The part of a simulation warning that differs from step to step ("Time = 0.0150.").
_TIME = re.compile(r"\s*Time\s*=\s*[-+0-9.eE]+\.?\s*$")
#: Distinct messages warned about so far (a batch of 1,000 unstable simulations says the
#: same thing 1,000 times).
_SEEN: set[str] = set()
_LOCK = threading.Lock()
_INSTALLED = [False]


class MujocoWarning(UserWarning):
    """A warning MuJoCo itself raised (its text, folded into one line)."""


def _warn(text: str) -> None:
    try:
        message = one_line(_TIME.sub("", str(text)))
        with _LOCK:
            if message in _SEEN:
                return
            _SEEN.add(message)
        warnings.warn(f"MuJoCo: {message}", MujocoWarning, stacklevel=2)
    except Exception:  # noqa: BLE001, S110 - called from C: nothing may escape
        pass


def route() -> None:
    """Installs slipmj's MuJoCo warning handler (unless the program has its own) and
    stops MuJoCo's default handler writing ``MUJOCO_LOG.TXT``. Idempotent."""
    if _INSTALLED[0]:
        return
    _INSTALLED[0] = True
    if mujoco.get_mju_user_warning() is None:
        mujoco.set_mju_user_warning(_warn)
    with contextlib.suppress(AttributeError):  # the log configuration is mujoco >= 4.1's
        config = mujoco.MjLogConfig.get()
        config.logto_file = False
        config.set()


def forget() -> None:
    """Forgets the messages warned about (a new run warns about them again)."""
    with _LOCK:
        _SEEN.clear()
