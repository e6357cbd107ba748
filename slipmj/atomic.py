"""Atomic file writes: a file appears complete at its final name, or not at all.

An interrupted run (Ctrl-C, a crash, a full disk) then never leaves a half-written
result, figure or clip behind for a resumed run to trust.
"""

from __future__ import annotations

import contextlib
import os
import secrets
from pathlib import Path

from slipmj.errors import InputError


@contextlib.contextmanager
def atomic_path(path):
    """Yields a temporary path beside ``path``; on success it is renamed to ``path``.

    The temporary file keeps ``path``'s suffix (writers that pick a format from it
    work) and is created with mode 0666 minus the process umask, as ``open`` would
    make the final file. On an exception the temporary file is removed and ``path``
    is untouched.

    Raises:
      InputError: ``path`` is an existing folder (nothing is renamed onto a folder).
      OSError: the folder cannot be made or written (before anything is computed by
        the caller's writer, since the temporary file is made first).
    """
    path = Path(path)
    if path.is_dir():
        raise InputError(f"{path}: is a folder, expected a file name")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".tmp-{secrets.token_hex(6)}-{path.name}")
    fd = os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666)  # umask applies
    os.close(fd)
    try:
        yield str(tmp)
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.remove(tmp)


def atomic_write(path, data: bytes | str) -> Path:
    """Writes ``data`` (text is UTF-8 encoded) to ``path`` atomically."""
    with atomic_path(path) as tmp:
        Path(tmp).write_bytes(data.encode("utf-8") if isinstance(data, str) else data)
    return Path(path)
