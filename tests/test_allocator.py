"""slipmj.allocator: glibc keeps freed memory, so reallocated temporaries fault no pages.

The reference is the same loop in a process left at glibc's defaults: five 4 MB arrays
alive at once, freed, 20 times (the solvers' pattern). There glibc trims the 20 MB heap
top after each round (it is past twice the grown mmap threshold) and the next round
faults its ~5,000 pages again (measured: 78,000 faults in 20 rounds); with the thresholds
set, none (measured: 0).
"""

import os
import subprocess
import sys

import pytest

from slipmj import allocator

LOOP = """
import resource, sys
import numpy as np
if sys.argv[1] == "keep":
    from slipmj import allocator
    assert allocator.keep_freed_memory()
def solver_like_round():
    blocks = [np.ones(500_000) for _ in range(5)]  # 5 temporaries of 4 MB alive at once
    return sum(b.sum() for b in blocks)
solver_like_round()  # the first round faults its pages in any case
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(20):
    solver_like_round()
print(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
"""

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's mallopt")


def _faults(mode: str) -> int:
    env = {k: v for k, v in os.environ.items() if k not in allocator.ENVIRON}
    out = subprocess.run(
        [sys.executable, "-c", LOOP, mode], env=env, capture_output=True, text=True, check=True
    )
    return int(out.stdout)


def test_kept_memory_faults_no_pages_again():
    default, kept = _faults("default"), _faults("keep")
    assert default > 20 * 2_000  # at least 8 MB of 4 KiB pages faulted again each round
    assert kept < 0.05 * default


def test_the_users_thresholds_win(monkeypatch):
    for key in allocator.ENVIRON:  # (a Dask cluster started in this process sets them)
        monkeypatch.delenv(key, raising=False)
    monkeypatch.setenv("MALLOC_TRIM_THRESHOLD_", "1048576")
    assert allocator.keep_freed_memory() is False
    assert allocator.worker_environ() == {"MALLOC_MMAP_THRESHOLD_": str(allocator.KEEP_BYTES)}
