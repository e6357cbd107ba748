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

from collections.abc import Callable, Iterator, Sequence

from slipmj.errors import InputError, UnavailableError

#: Times Dask runs a chunk again after an exception in it (a lost worker does not count:
#: Dask reschedules those by itself).
TASK_RETRIES = 1


class SerialPool:
    """Every task in this process, in order."""

    #: MuJoCo threads per chunk (None: the batch's default, all of this machine's cores).
    nthread = None

    def run(self, fn: Callable, tasks: Sequence[tuple]) -> Iterator[tuple[int, object]]:
        for i, args in enumerate(tasks):
            yield i, fn(*args)

    def close(self) -> None:
        pass

    def describe(self) -> str:
        return "this process"


class DaskPool:
    """Tasks on a Dask cluster: ``address`` of a running scheduler, or ``workers`` local
    worker processes (one thread each).

    Raises:
      UnavailableError: dask.distributed is not installed, or the scheduler cannot be
        reached.
    """

    #: One MuJoCo thread per task: the cluster's parallelism is its workers.
    nthread = 1

    def __init__(self, *, address: str | None = None, workers: int | None = None,
                 timeout: float = 30.0):
        if (address is None) == (workers is None):
            raise InputError("pool: expected a scheduler address or a number of workers")
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError:
            raise UnavailableError("running on a Dask cluster needs dask.distributed: pip "
                                   "install 'slipmj[distributed]'") from None
        self._cluster = None
        try:
            if address is not None:
                self.client = Client(address, timeout=timeout)
            else:
                if workers < 1:
                    raise InputError(f"workers: expected a number >= 1, got {workers}")
                self._cluster = LocalCluster(n_workers=workers, threads_per_worker=1,
                                             processes=True, dashboard_address=None)
                self.client = Client(self._cluster)
        except OSError as err:  # includes timeouts connecting to the scheduler
            self.close()
            raise UnavailableError(f"cannot reach the Dask scheduler at {address}: "
                                   f"{err}") from None
        self.address = address

    def run(self, fn: Callable, tasks: Sequence[tuple]) -> Iterator[tuple[int, object]]:
        from dask.distributed import as_completed

        futures = {self.client.submit(fn, *args, pure=False, retries=TASK_RETRIES): i
                   for i, args in enumerate(tasks)}
        try:
            for future in as_completed(futures):
                yield futures[future], future.result()
        finally:
            for future in futures:  # a stopped run (Ctrl-C, an error) stops its tasks
                future.cancel()

    def close(self) -> None:
        client = getattr(self, "client", None)
        if client is not None:
            client.close()
        if self._cluster is not None:
            self._cluster.close()

    def describe(self) -> str:
        n = len(self.client.scheduler_info().get("workers", {}))
        where = f"the Dask scheduler at {self.address}" if self.address else "a local cluster"
        return f"{where} ({n} worker(s))"
