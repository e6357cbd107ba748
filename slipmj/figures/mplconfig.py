"""A writable configuration folder for matplotlib, chosen before it is imported.

matplotlib keeps its font cache in ``MPLCONFIGDIR`` (default ``~/.config/matplotlib``);
where that is not a writable folder it makes a temporary one itself, but says so in
several raw log lines on stderr, in the middle of slipmj's output. slipmj makes the same
choice quietly: where the folder matplotlib would use cannot be written, ``MPLCONFIGDIR``
is pointed at a private temporary folder for this process (the cache is then rebuilt
each time, a second or so). Nothing changes where the folder is fine.
"""

from __future__ import annotations

import atexit
import os
import shutil
import sys
import tempfile
from pathlib import Path


def default_config_dir() -> Path:
    """The folder matplotlib would use: MPLCONFIGDIR, else XDG_CONFIG_HOME/matplotlib,
    else ~/.config/matplotlib (matplotlib's rule on Linux)."""
    chosen = os.environ.get("MPLCONFIGDIR")
    if chosen:
        return Path(chosen)
    xdg = os.environ.get("XDG_CONFIG_HOME") or str(Path.home() / ".config")
    return Path(xdg) / "matplotlib"


def _usable(folder: Path) -> bool:
    """A folder this process can write (made if it can be), as matplotlib needs it."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return False
    return folder.is_dir() and os.access(folder, os.W_OK | os.X_OK)


def ensure_config_dir() -> None:
    """Points MPLCONFIGDIR at a private temporary folder where matplotlib's own would
    not be writable. Must run before matplotlib is imported (it reads it once)."""
    if "matplotlib" in sys.modules:
        return
    try:
        if _usable(default_config_dir()):
            return
    except RuntimeError:  # Path.home() without a home
        pass
    private = tempfile.mkdtemp(prefix="slipmj-matplotlib-")
    atexit.register(shutil.rmtree, private, ignore_errors=True)  # the cache goes with us
    os.environ["MPLCONFIGDIR"] = private
