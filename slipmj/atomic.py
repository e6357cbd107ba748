"""Atomic file writes: a file appears complete at its final name, or not at all.

An interrupted run (Ctrl-C, a crash, a full disk) then never leaves a half-written
result, figure or clip behind for a resumed run to trust.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

# The process umask, read once (os.umask can only be read by setting it).
_UMASK = os.umask(0)
os.umask(_UMASK)


@contextlib.contextmanager
def atomic_path(path):
    """Yields a temporary path beside ``path``; on success it is renamed to ``path``.

    The temporary file keeps ``path``'s suffix (writers that pick a format from it
    work) and gets the usual permissions (mkstemp would leave 0600). On an exception
    the temporary file is removed and ``path`` is untouched.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=path.suffix)
    os.close(fd)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~_UMASK)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def atomic_write(path, data: bytes | str) -> Path:
    """Writes ``data`` (text is UTF-8 encoded) to ``path`` atomically."""
    with atomic_path(path) as tmp:
        Path(tmp).write_bytes(data.encode("utf-8") if isinstance(data, str) else data)
    return Path(path)
