"""What many test modules share: the repository's experiment files, small grids of them,
the one-line error check, and running the ``slipmj`` command in a child process, as a
user's shell would."""

from __future__ import annotations

import ctypes
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
#: The shipped experiment files.
EXPERIMENTS = REPO / "experiments"


def small_grid(kp: int = 3, ki: int = 4, *more: str, duration: float | None = 3.0) -> list[str]:
    """``--set`` overrides (KEY=VALUE) that shrink a shipped experiment: ``kp`` x ``ki``
    gains over the file's own range, ``duration`` s (None: the file's), and ``more``."""
    keys = [f"sweep.kp.num={kp}", f"sweep.ki.num={ki}"]
    return keys + ([] if duration is None else [f"duration={duration:g}"]) + list(more)


def set_options(overrides) -> list[str]:
    """``["--set", KEY=VALUE, ...]`` for a command line."""
    return [x for o in overrides for x in ("--set", o)]


def error_line(capsys, command: str = "run") -> str:
    """The one line a failed ``slipmj COMMAND`` printed (nothing on stdout, no
    traceback), read from ``capsys``."""
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and "Traceback" not in err, (out, err)
    assert err.startswith(f"slipmj {command}: error: "), err
    return err


#: Linux capabilities that let root write where the permission bits say no.
_CAP_DAC_OVERRIDE, _CAP_DAC_READ_SEARCH = 1, 2
_PR_CAPBSET_DROP = 24


def slipmj_env(**extra) -> dict:
    """The environment of a child ``slipmj``: this checkout first on the path, and the
    default block-buffered stdout of a pipe (PYTHONUNBUFFERED would hide a late flush)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    env.update(extra)
    return env


def _drop_root_override():
    """In the child: root keeps its uid but obeys permission bits, like any user.

    Dropping the two capabilities from the bounding set takes them from the next exec.
    """
    libc = ctypes.CDLL(None, use_errno=True)
    for cap in (_CAP_DAC_OVERRIDE, _CAP_DAC_READ_SEARCH):
        if libc.prctl(_PR_CAPBSET_DROP, cap, 0, 0, 0) != 0:
            os._exit(99)


def run_slipmj(
    *args, as_plain_user: bool = False, cwd=None, timeout: float = 120, env: dict | None = None
):
    """``python -m slipmj ARGS`` in a child process: CompletedProcess with text output.

    ``as_plain_user``: where the tests run as root, the child cannot bypass permission
    bits (so a read-only folder is read-only to it); skips if that cannot be arranged.
    ``env``: variables added to the child's environment (MuJoCo reads MUJOCO_GL once per
    process, so a case that changes it needs its own).
    """
    preexec = _drop_root_override if as_plain_user and os.geteuid() == 0 else None
    done = subprocess.run(
        [sys.executable, "-m", "slipmj", *map(str, args)],
        cwd=cwd,
        env=slipmj_env(**(env or {})),
        capture_output=True,
        text=True,
        timeout=timeout,
        preexec_fn=preexec,
    )
    if preexec is not None and done.returncode == 99:
        pytest.skip("cannot drop root's permission override here")
    return done


def make_read_only(folder: Path) -> None:
    """Files 0444 and folders 0555 under ``folder`` (undo with :func:`make_writable`)."""
    for p in [folder, *folder.rglob("*")]:
        p.chmod(0o555 if p.is_dir() else 0o444)


def make_writable(folder: Path) -> None:
    for p in [folder, *folder.rglob("*")]:
        p.chmod(0o755 if p.is_dir() else 0o644)
