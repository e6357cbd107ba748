"""A small progress bar on stderr, for long sweeps (no dependency).

Quiet unless the stream is a terminal, so logs and tests stay clean.
"""

from __future__ import annotations

import sys
import time


class ProgressBar:
    """``[#####.....]  45%  20100/44681 pairs  12 s``, redrawn in place.

    Args:
      total: number of units of work (gain pairs) the bar counts to; :meth:`update` may
        set it instead (a run counts its own work, from its plan).
      label: text before the bar.
      stream: where to draw (stderr).
      enabled: None = only when ``stream`` is a TTY.
      width: characters of the bar itself.
    """

    def __init__(
        self,
        total: int = 1,
        label: str = "",
        *,
        stream=None,
        enabled: bool | None = None,
        width: int = 30,
        min_interval: float = 0.1,
    ):
        self.total = max(int(total), 1)
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        if enabled is None:
            enabled = bool(getattr(self.stream, "isatty", lambda: False)())
        self.enabled = enabled
        self.width = width
        self.min_interval = min_interval
        self.done = 0.0
        self._start = time.monotonic()
        self._last_draw = -1.0

    def update(self, done: float, total: int | None = None) -> None:
        """Sets the amount of work done so far (units of ``total``, which ``total`` sets
        where given)."""
        if total is not None:
            self.total = max(int(total), 1)
        self.done = min(max(float(done), 0.0), self.total)
        now = time.monotonic()
        if self.enabled and (now - self._last_draw >= self.min_interval or self.done >= self.total):
            self._last_draw = now
            self._draw(now)

    def _draw(self, now: float) -> None:
        frac = self.done / self.total
        filled = int(round(frac * self.width))
        bar = "#" * filled + "." * (self.width - filled)
        text = (
            f"\r{self.label} [{bar}] {100 * frac:3.0f}%  {int(self.done)}/{self.total} pairs"
            f"  {now - self._start:.0f} s"
        )
        self.stream.write(text)
        self.stream.flush()

    def close(self) -> None:
        """Ends the line (only if something was drawn)."""
        if self.enabled and self._last_draw >= 0:
            self.stream.write("\n")
            self.stream.flush()

    def __enter__(self) -> ProgressBar:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
