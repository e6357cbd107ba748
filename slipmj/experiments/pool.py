"""Where the chunks of a run are computed: here, one after the other, or on a Dask cluster.

A pool runs ``fn(*args)`` for a list of tasks and yields ``(index, result)`` as each one
finishes, in any order; the runner stores each result as it arrives (atomically, so an
interrupted run resumes) and assembles the tables in plan order, so a run's files do not
depend on the pool.

* :class:`SerialPool`: this process, in order.
* :class:`DaskPool`: ``dask.distributed``, either an existing cluster (``address`` of a
  scheduler started with ``dask scheduler``, workers with ``dask worker ADDRESS``, or
  dask-jobqueue on Slurm/PBS) or a local cluster of ``workers`` processes. Dask is an
  optional dependency: ``pip install 'slipmj[distributed]'``. A worker that dies loses only
  the chunk it was computing: Dask runs that task again on another worker.

Workers import slipmj (and a user's controller file, by the same path) themselves: run
them where the package and the files are installed alike.
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import socket
import struct
import warnings
from collections.abc import Callable, Iterator, Sequence

from slipmj import allocator
from slipmj.errors import InputError, SlipmjError, UnavailableError

#: Times Dask runs a chunk again after an exception in it (a lost worker does not count:
#: Dask reschedules those by itself).
TASK_RETRIES = 1
#: Seconds to connect to a scheduler and to receive its greeting (Dask's handshake, ~60
#: bytes, sent as soon as it accepts): a scheduler answers in milliseconds.
PROBE_TIMEOUT = 5.0
#: Largest greeting believed, bytes: Dask's is under 100; a peer that announces more
#: (garbage read as a length once announced 3 EiB) is not a Dask scheduler.
MAX_GREETING_BYTES = 64 * 1024
#: Dask's setting of the environment its local workers start with (see DaskPool).
SPAWN_ENVIRON = "distributed.nanny.pre-spawn-environ"
#: Local worker processes per core at most (each is a Python process of ~100 MB).
MAX_WORKERS_PER_CORE = 4
#: Dask's protocols that reach another process (not inproc); HOST:PORT means tcp.
SCHEMES = ("tcp", "tls", "ucx", "ws", "wss")


def _verbose() -> bool:
    return os.environ.get("SLIPMJ_DEBUG", "") not in ("", "0")


def _quiet_dask_logs() -> None:
    """Dask's loggers in this process (the client, and a local cluster's scheduler and
    nannies) at CRITICAL: their warnings and tracebacks (a failed task, a worker lost or
    restarted, streams closed at Ctrl-C) came before and after slipmj's own one-line
    error. ``SLIPMJ_DEBUG=1`` (or ``--debug``) keeps them."""
    if _verbose():
        return
    for name in ("distributed", "tornado", "asyncio"):
        logging.getLogger(name).setLevel(logging.CRITICAL)


@contextlib.contextmanager
def _workers_ignore_ctrl_c():
    """Local workers start with SIGINT ignored (a disposition a new process inherits, and
    Python then leaves alone): the terminal's Ctrl-C reaches every process of the
    command, and workers that took it printed a traceback each after slipmj's own line.
    slipmj itself still takes it, stops its tasks and closes the cluster."""
    try:
        before = signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread: leave it
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, before)


class WorkerLostError(SlipmjError, RuntimeError):
    """A task's workers all died while running it (Dask's ``KilledWorker``)."""


class SerialPool:
    """Every task in this process, in order."""

    #: MuJoCo threads per chunk (None: the batch's default, all of this machine's cores).
    nthread = None

    def run(self, fn: Callable, tasks: Sequence[tuple]) -> Iterator[tuple[int, object]]:
        for i, args in enumerate(tasks):
            yield i, fn(*args)

    def close(self) -> None:
        pass

    def workers(self) -> int:
        """Tasks it runs at once: one."""
        return 1

    def describe(self) -> str:
        return "this process"


class DaskPool:
    """Tasks on a Dask cluster: ``address`` of a running scheduler, or ``workers`` local
    worker processes (one thread each).

    Raises:
      UnavailableError: dask.distributed is not installed, the scheduler cannot be
        reached, or what answers at ``address`` is not a Dask scheduler
        (:func:`check_scheduler`, within :data:`PROBE_TIMEOUT`).
      InputError: ``address`` is not a Dask address, or ``workers`` is past
        :data:`MAX_WORKERS_PER_CORE` per core.
    """

    #: One MuJoCo thread per task: the cluster's parallelism is its workers.
    nthread = 1

    def __init__(
        self, *, address: str | None = None, workers: int | None = None, timeout: float = 30.0
    ):
        if (address is None) == (workers is None):
            raise InputError("pool: expected a scheduler address or a number of workers")
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError:
            raise UnavailableError(
                "running on a Dask cluster needs dask.distributed: pip "
                "install 'slipmj[distributed]'"
            ) from None
        self._cluster = None
        _quiet_dask_logs()
        if address is not None:
            check_scheduler(address, timeout=min(timeout, PROBE_TIMEOUT))
        else:
            most = MAX_WORKERS_PER_CORE * (os.cpu_count() or 1)
            if workers is None or not 1 <= workers <= most:
                raise InputError(
                    f"workers: expected a number from 1 to {most} ("
                    f"{MAX_WORKERS_PER_CORE} per core of this machine), got "
                    f"{workers}"
                )
        try:
            if address is not None:
                self.client = Client(address, timeout=timeout)
            else:
                import dask

                # Dask starts its workers with MALLOC_TRIM_THRESHOLD_=65536, so glibc hands
                # freed memory back to the kernel at once; the solvers free and allocate
                # (n, 5, 5) temporaries all the time and then pay page faults for them:
                # measured on the piecewise-exact fold, 1.4-1.7x the CPU of the same task
                # outside Dask, most of it system time. The workers start instead with
                # slipmj.allocator's thresholds (glibc keeps up to 256 MiB of freed memory:
                # another 10 % of the fold's CPU, see that module); a value the user set in
                # the environment still wins (None unsets Dask's, and the worker inherits
                # the user's). Its statistical profiler, which samples the workers' stacks
                # every 10 ms for a dashboard this pool does not open, cost 11 % of the CPU
                # of a lag-set run.
                mine = allocator.worker_environ()
                environ = {f"{SPAWN_ENVIRON}.{k}": mine.get(k) for k in allocator.ENVIRON}
                with (
                    dask.config.set(
                        {
                            **environ,
                            "distributed.worker.profile.enabled": False,
                            # a task whose worker died is run once more, not three times
                            # (a task that kills its worker would cost four restarts)
                            "distributed.scheduler.allowed-failures": 1,
                        }
                    ),
                    warnings.catch_warnings(),
                ):
                    # its scheduler still serves HTTP (health checks) on 8787 by default,
                    # and says so when that port is taken: nothing the user needs
                    warnings.filterwarnings("ignore", message="Port .* is already in use")
                    with _workers_ignore_ctrl_c():
                        self._cluster = LocalCluster(
                            n_workers=workers,
                            threads_per_worker=1,
                            processes=True,
                            dashboard_address=None,
                            # the workers' own log lines (a task's failure with its
                            # traceback, a worker's restart) say nothing slipmj's one line
                            # does not; --debug keeps them
                            silence_logs=False if _verbose() else logging.CRITICAL,
                        )
                self.client = Client(self._cluster)
        except Exception as err:  # noqa: BLE001 - whatever Dask raises (timeouts are OSError)
            self.close()
            reason = " ".join(str(err).split()) or type(err).__name__
            where = (
                f"cannot reach the Dask scheduler at {address}"
                if address is not None
                else f"cannot start a local Dask cluster of {workers} worker(s)"
            )
            raise UnavailableError(f"{where}: {reason}") from None
        self.address = address

    def run(self, fn: Callable, tasks: Sequence[tuple]) -> Iterator[tuple[int, object]]:
        from dask.distributed import as_completed

        futures = {
            self.client.submit(fn, *args, pure=False, retries=TASK_RETRIES): i
            for i, args in enumerate(tasks)
        }
        try:
            for future in as_completed(futures):
                try:
                    result = future.result()
                except Exception as err:  # noqa: BLE001 - Dask's own, by name below
                    if type(err).__name__ != "KilledWorker":
                        raise
                    raise WorkerLostError(
                        f"task {futures[future] + 1} of {len(futures)}: every Dask worker "
                        "that ran it died while running it (out of memory, a crash, or code "
                        "it runs, e.g. a user's controller, ended the worker's process); the "
                        "chunks finished before it are stored"
                    ) from None
                yield futures[future], result
        finally:
            for future in futures:  # a stopped run (Ctrl-C, an error) stops its tasks
                future.cancel()

    def close(self) -> None:
        client = getattr(self, "client", None)
        if client is not None:
            client.close()
        if self._cluster is not None:
            self._cluster.close()

    def workers(self) -> int:
        """Tasks it runs at once: its workers now (at least 1; a cluster may grow)."""
        return max(1, len(self.client.scheduler_info().get("workers", {})))

    def describe(self) -> str:
        n = len(self.client.scheduler_info().get("workers", {}))
        where = f"the Dask scheduler at {self.address}" if self.address else "a local cluster"
        return f"{where} ({n} worker(s))"


def check_scheduler(address: str, *, timeout: float = PROBE_TIMEOUT) -> None:
    """Refuses, in one line, an ``address`` that is not a Dask scheduler's, before Dask
    itself connects (Dask waits on a peer that says nothing, and believes the length a
    peer sending garbage announces).

    ``tcp://HOST:PORT`` (or ``HOST:PORT``) is probed: connected to within ``timeout``
    seconds, it must send Dask's greeting (frames holding a msgpack mapping with
    ``compression`` and ``python``) within ``timeout``. Other Dask protocols (tls, ucx,
    ...) are left to Dask, with its own timeout.

    Raises:
      InputError: the address is not of a Dask protocol, or has no port.
      UnavailableError: nothing answers there, or what answers is not Dask.
    """
    scheme, sep, rest = address.partition("://")
    if not sep:
        scheme, rest = "tcp", address
    if scheme not in SCHEMES:
        raise InputError(
            f"--scheduler {address}: unknown protocol {scheme!r} (expected "
            f"tcp://HOST:PORT; Dask also speaks {', '.join(SCHEMES[1:])})"
        )
    if scheme != "tcp":
        return
    host, colon, port = rest.rpartition(":")
    host = host.strip("[]")  # [::1]:8786
    if not colon or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise InputError(
            f"--scheduler {address}: expected tcp://HOST:PORT (a port from 1 to 65535)"
        )
    where = f"the Dask scheduler at {address}"
    received = [0]  # bytes the peer sent, for the message
    try:
        with socket.create_connection((host, int(port)), timeout=timeout) as conn:
            conn.settimeout(timeout)
            greeting = _read_greeting(conn, received)
    except TimeoutError:
        said = f"sent {received[0]} byte(s), then nothing more," if received[0] else "said nothing"
        raise UnavailableError(
            f"{where} {said} within {timeout:g} s (a Dask scheduler "
            "greets at once): is it a Dask scheduler?"
        ) from None
    except OSError as err:
        raise UnavailableError(f"cannot reach {where}: {err.strerror or err}") from None
    if greeting is None:
        raise UnavailableError(
            f"{where} does not speak Dask's protocol (it answered "
            "something else): is it a Dask scheduler?"
        )


def _read_greeting(conn: socket.socket, received: list[int]) -> dict | None:
    """Dask's handshake as sent by a server (distributed.comm.tcp): a length (uint64),
    then frames: their count, their lengths (uint64 each), and the msgpack message. None
    where the bytes are not that. ``received[0]`` counts the bytes read."""
    head = _recv(conn, 8, received)
    if head is None:
        return None
    (total,) = struct.unpack("Q", head)
    if not 16 <= total <= MAX_GREETING_BYTES:
        return None
    body = _recv(conn, total, received)
    if body is None:
        return None
    (nframes,) = struct.unpack_from("Q", body)
    if not 1 <= nframes <= 16 or len(body) < 8 * (1 + nframes):
        return None
    lengths = struct.unpack_from(f"{nframes}Q", body, 8)
    start = 8 * (1 + nframes)
    if sum(lengths) != len(body) - start:
        return None
    try:
        import msgpack  # type: ignore[import-untyped]  # Dask's own dependency

        message = msgpack.unpackb(body[start : start + lengths[0]], raw=False)
    except Exception:  # noqa: BLE001 - any failure to decode means "not Dask"
        return None
    if not isinstance(message, dict) or not {"compression", "python"} <= set(message):
        return None
    return message


def _recv(conn: socket.socket, n: int, received: list[int]) -> bytes | None:
    """Exactly ``n`` bytes, or None if the peer closes first."""
    data = b""
    while len(data) < n:
        chunk = conn.recv(n - len(data))
        if not chunk:
            return None
        data += chunk
        received[0] += len(chunk)
    return data
