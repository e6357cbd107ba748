"""Size and time estimates of a piece of work, checked before the work starts.

Each model says what one call would cost (:func:`slipmj.simulation.estimate`, built on
the solvers' own ``estimate`` functions): compute time, peak memory (state, recorded
series, noise samples) and disk. :func:`check` refuses, in one line that gives the
estimate, work past a limit:

* memory: more than :data:`MEMORY_FRACTION` of this machine's physical memory;
* time: more than :data:`MAX_SECONDS` of computing;
* disk: more than the free space where the output goes.

The estimates are rough (timings measured on the project's shared 2-core machine) and
meant to tell "minutes" from "weeks", not to schedule. ``force=True`` (``--force`` on
the command line) skips the check for a user who means it.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

from slipmj.errors import LimitError

#: Longest estimated compute that runs without ``force``: two days (MuJoCo estimates
#: count early ends and the step cost measured on this machine: slipmj.gripper.run_cost).
MAX_SECONDS = 48 * 3600.0
#: Share of this machine's physical memory an estimate may claim without ``force``.
MEMORY_FRACTION = 0.5
#: Bytes of one float64.
FLOAT = 8


@dataclass(frozen=True)
class Estimate:
    """What a piece of work costs.

    Attributes:
      what: the work in words, e.g. "1 simulation(s) x 1e+10 steps (RK4, dt 0.001 s)".
      seconds: compute time, s.
      memory_bytes: peak memory, bytes.
      disk_bytes: bytes written to disk.
    """

    what: str
    seconds: float = 0.0
    memory_bytes: float = 0.0
    disk_bytes: float = 0.0

    def then(self, other: Estimate, what: str | None = None) -> Estimate:
        """This work followed by ``other``: times and disk add, memory peaks do not."""
        return Estimate(
            what or self.what,
            self.seconds + other.seconds,
            max(self.memory_bytes, other.memory_bytes),
            self.disk_bytes + other.disk_bytes,
        )


def physical_memory() -> float | None:
    """Bytes of physical memory of this machine, None where the OS does not say."""
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return None


def memory_limit() -> float | None:
    total = physical_memory()
    return None if total is None else MEMORY_FRACTION * total


def check(est: Estimate, *, force: bool = False, disk_free: float | None = None) -> None:
    """Raises :class:`LimitError` if ``est`` is past a limit (unless ``force``).

    Args:
      est: the estimate.
      force: skip the check.
      disk_free: free bytes where the output goes (None: not checked).
    """
    if force:
        return
    limit = memory_limit()
    if limit is not None and est.memory_bytes > limit:
        raise LimitError(
            f"{est.what} would need about {format_bytes(est.memory_bytes)} of "
            f"memory, more than the limit of {format_bytes(limit)} (half of this "
            "machine's)"
        )
    if est.seconds > MAX_SECONDS:
        raise LimitError(
            f"{est.what} would take about {format_seconds(est.seconds)} to "
            f"compute, more than the limit of {format_seconds(MAX_SECONDS)}"
        )
    if disk_free is not None and est.disk_bytes > disk_free:
        raise LimitError(
            f"{est.what} would write about {format_bytes(est.disk_bytes)}, more "
            f"than the {format_bytes(disk_free)} free on its disk"
        )


def format_bytes(n: float) -> str:
    """``7.3 GiB``: binary units, 2-3 significant digits."""
    for unit, size in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n:.0f} B"


def format_seconds(s: float) -> str:
    """``40 s``, ``25 min``, ``3.4 h``, ``12 days``, ``3e+04 years``."""
    if not math.isfinite(s):
        return "for ever"
    # (unit, its length in s, the least value shown in it: "36 h" rather than "1.5 days")
    for unit, size, least in (
        ("years", 365.25 * 86400, 2),
        ("days", 86400, 2),
        ("h", 3600, 1),
        ("min", 60, 1),
    ):
        if s >= least * size:
            return f"{s / size:.3g} {unit}"
    return f"{s:.2g} s"
