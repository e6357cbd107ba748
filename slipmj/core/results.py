"""What one sweep of simulations returns: metrics per gain pair and optional time series."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from slipmj.core.controllers import Controller

#: Spacing of recorded time series, s, in both models: fine enough to draw a 10 s run.
RECORD_DT = 1e-3  # (s)


@dataclass(frozen=True)
class RunResult:
    """Results of ``n`` simulations that differ only in their gains.

    Metrics, each of shape ``(n,)``:
      kp, ki: the gains, N s/m and N/m.
      mnf: maximum normal force over the run, N (the applied force, see ``force_kind``).
      tsd: total slip distance, the slip distance at the end of the run, m.
      stop_time: time at which the velocity reached 0 and stayed there, s; NaN if the
        body was still slipping at the end (JSON: null).
      finite_slip: True if the slip distance converges (the body stopped, or it decays
        towards a finite asymptote).
      diverged: True if the simulation blew up (non-finite or runaway state).

    Time series (None unless recorded), ``t`` of shape ``(nt,)`` and the others
    ``(n, nt)``: slip velocity (m/s), slip distance (m), applied normal force (N).
    """

    controller: Controller
    kp: np.ndarray
    ki: np.ndarray
    mnf: np.ndarray
    tsd: np.ndarray
    stop_time: np.ndarray
    finite_slip: np.ndarray
    diverged: np.ndarray
    method: str
    duration: float
    t: np.ndarray | None = None
    velocity: np.ndarray | None = None
    slip: np.ndarray | None = None
    normal_force: np.ndarray | None = None
    extras: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        return self.kp.shape[0]

    @property
    def stopped(self) -> np.ndarray:
        """True where the body stopped within the run, ``(n,)``."""
        return np.isfinite(self.stop_time)

    def summary(self, i: int = 0) -> dict:
        """Metrics of simulation ``i`` as a JSON-ready dict (NaN becomes None)."""

        def number(x):
            x = float(x)
            return x if np.isfinite(x) else None

        out = {
            "controller": self.controller.name,
            "kp": number(self.kp[i]),
            "ki": number(self.ki[i]),
            "mnf": number(self.mnf[i]),
            "tsd": number(self.tsd[i]),
            "stop_time": number(self.stop_time[i]),
            "stopped": bool(self.stopped[i]),
            "finite_slip": bool(self.finite_slip[i]),
            "diverged": bool(self.diverged[i]),
            "method": self.method,
            "duration": self.duration,
        }
        for key, values in self.extras.items():
            values = np.asarray(values)
            if values.shape == (self.n,):  # per-simulation scalars only, not series
                out[key] = number(values[i]) if values.dtype.kind == "f" else values[i].item()
        return out
