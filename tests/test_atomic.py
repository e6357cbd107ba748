"""Atomic writes: complete at the final name, or nothing; usual permissions."""

import os
import stat

import pytest

from slipmj.atomic import atomic_path, atomic_write


def test_written_file_has_the_umask_permissions(tmp_path):
    umask = os.umask(0)
    os.umask(umask)
    path = atomic_write(tmp_path / "sub" / "a.txt", "hello")
    assert path.read_text() == "hello"
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~umask


def test_failure_leaves_neither_target_nor_temporary(tmp_path):
    target = tmp_path / "fig.png"
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        with open(tmp, "w") as half:
            half.write("half")
        raise RuntimeError("interrupted")
    assert list(tmp_path.iterdir()) == []
