"""The process around a command: what slipmj promises holds whatever a plug-in does.

A user's controller class is arbitrary Python code running inside slipmj's process
(docs/controllers.md says so). It can write to file descriptor 1 directly, or end the
process with ``os._exit(0)``, and a script would read the first as part of ``--json``'s
one document and the second as success. Two defences, each cheap:

* :func:`private_stdout`: slipmj's own output goes to a private duplicate of the
  process's stdout, and descriptor 1 points at stderr while the command runs, so bytes
  written to descriptor 1 by anyone else (a plug-in's ``os.write(1, ...)``, a C
  library's ``printf``, a child process) land on stderr. Nothing is added per step.
* :func:`supervised`: the command runs in a forked child; the parent (which runs no
  plug-in code) only waits. The child reports the status it is about to exit with
  through a pipe just before it exits; a child that ends without reporting (``os._exit``,
  a crash, the kernel's out-of-memory killer) makes the parent print one error line and
  exit with status 2, never 0. Signals sent to the parent (``kill -INT PID``, ``kill
  -TERM``) are passed on to the child; the terminal's Ctrl-C reaches both, and the
  parent leaves it to the child. If the parent itself is killed (SIGKILL), the kernel
  kills the child too (Linux's parent-death signal), so the run-folder lock is freed as
  before. Where fork, ``sigtimedwait`` or the parent-death signal are missing (not
  Linux), the command runs unsupervised in the one process.

Used only for the process's own command line (``main()`` with no ``argv``), never when
``slipmj.cli.main([...])`` is called from Python.
"""

from __future__ import annotations

import contextlib
import ctypes
import io
import os
import signal
import sys
from collections.abc import Callable

#: Signals passed on from the parent to the child when another process sent them.
FORWARDED = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP, signal.SIGQUIT)
#: ``siginfo.si_code`` of a signal the kernel sent (the terminal's Ctrl-C among them).
_SI_KERNEL = 0x80
#: Linux prctl option: the signal this process gets when its parent ends.
_PR_SET_PDEATHSIG = 1
#: Set in the environment to run commands unsupervised (debugging with a profiler).
NO_SUPERVISOR = "SLIPMJ_NO_SUPERVISOR"


@contextlib.contextmanager
def private_stdout():
    """While the block runs, ``sys.stdout`` writes to a private copy of descriptor 1 and
    descriptor 1 itself points at stderr (module doc). Does nothing unless ``sys.stdout``
    is the process's own stdout on descriptor 1 (under pytest's capture it is not)."""
    try:
        own = sys.stdout is sys.__stdout__ and sys.stdout.fileno() == 1
    except (AttributeError, ValueError, io.UnsupportedOperation):
        own = False
    if not own:
        yield
        return
    sys.stdout.flush()
    private = os.dup(1)
    old = sys.stdout
    stream = io.TextIOWrapper(
        os.fdopen(private, "wb", closefd=False, buffering=-1),
        encoding=old.encoding,
        errors=old.errors,
        line_buffering=old.line_buffering,
    )
    os.dup2(2, 1)
    sys.stdout = stream
    try:
        yield
    finally:
        with contextlib.suppress(OSError, ValueError):
            stream.flush()
        sys.stdout = old
        os.dup2(private, 1)  # the reader's pipe, or a closed one (BrokenPipe: main's)
        os.close(private)


def available() -> bool:
    """This platform can supervise (Linux: fork, sigtimedwait, the parent-death signal)."""
    return (
        hasattr(os, "fork")
        and hasattr(signal, "sigtimedwait")
        and sys.platform.startswith("linux")
        and not os.environ.get(NO_SUPERVISOR)
    )


def supervised(command: Callable[[], int], prog: str) -> int:
    """Runs ``command()`` in a forked child (module doc) and returns the status this
    process should exit with. ``prog``: ``slipmj <command>``, for the error line."""
    if not available():
        return command()
    sys.stdout.flush()
    sys.stderr.flush()
    read_end, write_end = os.pipe()
    waited = {*FORWARDED, signal.SIGCHLD}
    old_mask = signal.pthread_sigmask(signal.SIG_BLOCK, waited)
    pid = os.fork()
    if pid == 0:  # the child: the command itself
        os.close(read_end)
        signal.pthread_sigmask(signal.SIG_SETMASK, old_mask)
        _die_with_parent()
        status = 2
        try:
            status = command()
        except SystemExit as exc:  # argparse's own exits: --help (0), a usage error (2)
            code = exc.code
            status = code if isinstance(code, int) else (0 if code is None else 1)
            raise
        finally:
            with contextlib.suppress(OSError):
                os.write(write_end, bytes([int(status) & 0xFF]))
        return status
    os.close(write_end)
    try:
        return _wait(pid, read_end, prog, waited)
    finally:
        os.close(read_end)
        signal.pthread_sigmask(signal.SIG_SETMASK, old_mask)


def _die_with_parent() -> None:
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):
        return
    if os.getppid() == 1:  # the parent is gone already
        os._exit(2)


def _wait(pid: int, fd: int, prog: str, waited: set) -> int:
    while True:
        info = signal.sigtimedwait(waited, 1.0)
        if info is not None and info.si_signo != signal.SIGCHLD:
            if info.si_code != _SI_KERNEL:  # sent by a process: pass it on
                with contextlib.suppress(ProcessLookupError):
                    os.kill(pid, info.si_signo)
            continue  # the terminal's Ctrl-C reached the child itself
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            break
    os.set_blocking(fd, False)
    try:
        said = os.read(fd, 1)
    except (BlockingIOError, OSError):
        said = b""
    if os.WIFSIGNALED(status):
        sig = os.WTERMSIG(status)
        if sig in FORWARDED:  # ended by a signal meant for it: end the same way
            sys.stdout.flush()
            signal.signal(sig, signal.SIG_DFL)
            signal.pthread_sigmask(signal.SIG_UNBLOCK, {sig})
            os.kill(os.getpid(), sig)
        name = signal.Signals(sig).name
        hint = " (out of memory?)" if sig == signal.SIGKILL else ""
        return _say(prog, f"the command was killed by {name}{hint} before it finished")
    code = os.WEXITSTATUS(status)
    if said and said[0] == code:
        return code
    return _say(
        prog,
        f"the command ended with exit status {code} before it finished, without slipmj's "
        "own result or error: code it ran (a user's controller?) ended the process "
        "(os._exit); slipmj's results are not complete",
    )


def _say(prog: str, text: str) -> int:
    print(f"{prog}: error: {text}", file=sys.stderr, flush=True)
    return 2
