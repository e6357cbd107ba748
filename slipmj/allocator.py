"""glibc's allocator told to keep freed memory in slipmj's own processes.

The 1-D solvers allocate and free arrays of thousands of small systems on every segment
(``(n, 5, 5)`` matrices, ``(n, 26, 5)`` Taylor coefficients: 1-10 MB each). glibc serves
such blocks with ``mmap`` (its threshold starts at 128 KiB and grows only up to 32 MiB)
and hands the top of its heap back to the kernel once it exceeds the trim threshold, so
every new temporary comes back as fresh pages, each one a page fault. On a member chunk
of the 81-member lag set (5 members, both controllers; ``experiments/robust_lag.yaml``)
that was 248,000 page faults and 0.7 s of system time in 6.7 CPU-seconds; with both
thresholds at :data:`KEEP_BYTES` it is 8,000 and 0.03 s (measured with
``resource.getrusage`` around ``robust_run.compute_member_chunks``).

:func:`keep_freed_memory` sets the two thresholds in this process (``mallopt``), and
:data:`ENVIRON` is the same setting for processes started later (glibc reads
``MALLOC_MMAP_THRESHOLD_`` and ``MALLOC_TRIM_THRESHOLD_`` at start-up), which the local
Dask cluster gives its workers (:class:`slipmj.experiments.pool.DaskPool`). Only
slipmj's command line and the workers it starts do this, never ``import slipmj``: a
process keeps up to that much freed memory instead of returning it. Values the user put
in the environment win; other C libraries are left alone.
"""

from __future__ import annotations

import ctypes
import os
import sys

#: Freed memory a process keeps for its next allocations, and the block size from which
#: glibc maps memory directly (bytes): above the solvers' temporaries, far under the
#: memory of any machine that runs a sweep.
KEEP_BYTES = 256 * 2**20
#: The environment that gives a new process the same setting.
ENVIRON = {"MALLOC_MMAP_THRESHOLD_": str(KEEP_BYTES), "MALLOC_TRIM_THRESHOLD_": str(KEEP_BYTES)}
# glibc's mallopt parameters (malloc.h)
_M_TRIM_THRESHOLD = -1
_M_MMAP_THRESHOLD = -3


def keep_freed_memory() -> bool:
    """Sets this process's mmap and trim thresholds to :data:`KEEP_BYTES` (glibc's
    ``mallopt``); True if set, False where the C library has no ``mallopt`` (not Linux,
    not glibc) or the user set either threshold in the environment."""
    if not sys.platform.startswith("linux") or any(k in os.environ for k in ENVIRON):
        return False
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):  # pragma: no cover - a C library without mallopt
        return False
    mallopt.argtypes = (ctypes.c_int, ctypes.c_int)
    return bool(mallopt(_M_MMAP_THRESHOLD, KEEP_BYTES)) and bool(
        mallopt(_M_TRIM_THRESHOLD, KEEP_BYTES)
    )


def worker_environ() -> dict[str, str]:
    """:data:`ENVIRON` less the thresholds the user set in this environment (which a
    started process inherits as they are)."""
    return {k: v for k, v in ENVIRON.items() if k not in os.environ}
