"""Atomic file writes, and the check that an output place can be written at all.

A file appears complete at its final name, or not at all: an interrupted run (Ctrl-C, a
crash, a full disk) then never leaves a half-written result, figure or clip behind for a
resumed run to trust. :func:`check_output_file` and :func:`check_output_folder` are
called before the work that produces an output starts, so an output that cannot be
written fails in seconds, not after an hour of computing.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import stat
from pathlib import Path

from slipmj.errors import OutputError


def _reason(err: OSError) -> str:
    return err.strerror or str(err)


def _nearest_existing(folder: Path) -> Path:
    """``folder`` or its nearest ancestor that exists (every missing level is made later)."""
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    return folder


def _kind(path: Path) -> str:
    """ "a file", or what else ``path`` is (a FIFO, a device, a socket)."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return "a file"
    for test, name in (
        (stat.S_ISFIFO, "a FIFO (named pipe)"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISSOCK, "a socket"),
    ):
        if test(mode):
            return name
    return "a file"


def _check_folder(folder: Path, what: str) -> None:
    existing = _nearest_existing(folder)
    if not existing.is_dir():
        raise OutputError(f"{existing}: is {_kind(existing)}, expected a folder ({what})")
    # A real probe, not os.access: it also sees read-only mounts and ACLs, and is right
    # for root (whose access() says yes to everything but read-only mounts).
    probe = existing / f".probe-{secrets.token_hex(6)}"
    try:
        os.close(os.open(probe, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o600))
        os.remove(probe)
    except OSError as err:
        where = folder if existing == folder else f"{folder} (in {existing})"
        raise OutputError(f"{where}: cannot write here ({_reason(err)})") from None


def check_output_file(path) -> Path:
    """Raises :class:`OutputError` unless a file can be written at ``path``.

    ``path`` must not be a folder, and its folder (or the nearest one of its ancestors
    that exists, if some are still to be made) must be a writable folder. Nothing is
    left behind.
    """
    path = Path(path)
    if path.is_dir():
        raise OutputError(f"{path}: is a folder, expected a file name")
    if path.exists() and not path.is_file():
        raise OutputError(f"{path}: is not a regular file, expected a file name")
    _check_folder(path.parent, f"to hold {path.name}")
    return path


def check_output_folder(path) -> Path:
    """Raises :class:`OutputError` unless ``path`` is, or can be made as, a writable folder."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise OutputError(f"{path}: is {_kind(path)}, expected a folder")
    _check_folder(path, "an output folder")
    return path


@contextlib.contextmanager
def atomic_path(path):
    """Yields a temporary path beside ``path``; on success it is renamed to ``path``.

    The temporary file keeps ``path``'s suffix (writers that pick a format from it
    work) and is created with mode 0666 minus the process umask, as ``open`` would
    make the final file. On an exception the temporary file is removed and ``path``
    is untouched.

    Raises:
      OutputError: ``path`` is an existing folder (nothing is renamed onto a folder),
        or it cannot be written (read-only folder, full disk); the message names
        ``path``, not the temporary file.
    """
    path = Path(path)
    if path.is_dir():
        raise OutputError(f"{path}: is a folder, expected a file name")
    tmp = path.with_name(f".tmp-{secrets.token_hex(6)}-{path.name}")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666)  # umask applies
        os.close(fd)
    except OSError as err:
        raise OutputError(f"{path}: cannot write ({_reason(err)})") from None
    try:
        yield str(tmp)
        os.replace(tmp, path)
    except OSError as err:  # e.g. the disk filled while the writer wrote
        if isinstance(err, OutputError):
            raise
        raise OutputError(f"{path}: cannot write ({_reason(err)})") from None
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.remove(tmp)


def atomic_write(path, data: bytes | str) -> Path:
    """Writes ``data`` (text is UTF-8 encoded) to ``path`` atomically."""
    with atomic_path(path) as tmp:
        Path(tmp).write_bytes(data.encode("utf-8") if isinstance(data, str) else data)
    return Path(path)
