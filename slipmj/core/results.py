"""What one sweep of simulations returns: metrics per gain pair and optional time series.

A :class:`RunResult` has its own algebra, so no caller lists its fields again:
:meth:`RunResult.take` picks rows, :meth:`RunResult.concat` joins results of one
controller, and :meth:`RunResult.to_arrays` / :meth:`RunResult.from_arrays` turn it into a
flat dict of NumPy arrays and back (what a run folder's chunk files hold).
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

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

    ``extras``: what a model reports beyond these. An array whose first axis has length
    ``n`` is per simulation (:meth:`take` picks its rows); anything else (a scalar, a
    string) describes the whole run.
    """

    #: The per-simulation metrics, each ``(n,)``, and the recorded series.
    METRICS = ("kp", "ki", "mnf", "tsd", "stop_time", "finite_slip", "diverged")
    SERIES = ("t", "velocity", "slip", "normal_force")
    #: Prefix of the extras' keys in :meth:`to_arrays`.
    EXTRA = "extra_"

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

    def _per_simulation(self, value) -> bool:
        return np.ndim(value) >= 1 and np.shape(value)[0] == self.n

    def per_simulation_extras(self) -> dict[str, np.ndarray]:
        """The extras that hold one scalar per simulation, each ``(n,)`` (table columns)."""
        return {k: np.asarray(v) for k, v in self.extras.items() if np.shape(v) == (self.n,)}

    def take(self, indices) -> RunResult:
        """The simulations ``indices`` (an index array, a boolean mask or a slice), in that
        order, with their series and per-simulation extras; the rest is kept as is."""
        idx = indices if isinstance(indices, slice) else np.asarray(indices)
        rows: dict[str, Any] = {k: np.asarray(getattr(self, k))[idx] for k in self.METRICS}
        series: dict[str, Any] = {}
        if self.t is not None:
            series = {"t": self.t, **{k: getattr(self, k)[idx] for k in self.SERIES[1:]}}
        extras = {
            k: (np.asarray(v)[idx] if self._per_simulation(v) else v)
            for k, v in self.extras.items()
        }
        return dataclasses.replace(self, **rows, **series, extras=extras)

    @classmethod
    def concat(cls, results: Sequence[RunResult]) -> RunResult:
        """One result holding the simulations of ``results`` one after the other.

        They must share the controller, the duration and (if recorded) the sample
        times; ``method`` joins their distinct methods with ``+``. An extra is kept if
        every result has it: per-simulation ones concatenated, the others from the first.
        """
        if not results:
            raise ValueError("concat: expected at least one RunResult")
        first = results[0]
        for r in results[1:]:
            if r.controller != first.controller or r.duration != first.duration:
                raise ValueError(
                    f"concat: expected one controller and duration, got "
                    f"{first.controller.name} {first.duration:g} s and "
                    f"{r.controller.name} {r.duration:g} s"
                )
            if (r.t is None) != (first.t is None) or (
                r.t is not None and not np.array_equal(r.t, np.asarray(first.t))
            ):
                raise ValueError("concat: expected the same recorded times in every result")
        if len(results) == 1:
            return first
        rows: dict[str, Any] = {
            k: np.concatenate([getattr(r, k) for r in results]) for k in cls.METRICS
        }
        series: dict[str, Any] = {}
        if first.t is not None:
            series = {
                "t": first.t,
                **{k: np.concatenate([getattr(r, k) for r in results]) for k in cls.SERIES[1:]},
            }
        extras = {}
        for k, v in first.extras.items():
            if not all(k in r.extras for r in results):
                continue
            if all(r._per_simulation(r.extras[k]) for r in results):
                extras[k] = np.concatenate([np.asarray(r.extras[k]) for r in results])
            else:
                extras[k] = v
        methods = "+".join(sorted({m for r in results for m in r.method.split("+")}))
        return dataclasses.replace(first, **rows, **series, method=methods, extras=extras)

    def to_arrays(self) -> dict[str, np.ndarray]:
        """The result as a flat dict of NumPy arrays (no objects: ``np.savez`` and
        ``np.load(allow_pickle=False)`` keep it): the metrics and series under their
        names, ``method``, ``duration``, ``controller`` (its name) and
        ``controller_params`` (JSON) as 0-d arrays, each extra as ``extra_<key>``.
        :meth:`from_arrays` reads it back equal."""
        out = {k: np.asarray(getattr(self, k)) for k in self.METRICS}
        for k in self.SERIES:
            if getattr(self, k) is not None:
                out[k] = np.asarray(getattr(self, k))
        out["method"] = np.array(self.method)
        out["duration"] = np.array(float(self.duration))
        out["controller"] = np.array(self.controller.name)
        out["controller_params"] = np.array(
            json.dumps(self.controller.params.thaw(), sort_keys=True)
        )
        for k, v in self.extras.items():
            out[self.EXTRA + k] = np.asarray(v)
        return out

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, np.ndarray]) -> RunResult:
        """The RunResult of :meth:`to_arrays`' dict (KeyError names a missing array)."""

        def text(key):
            return str(np.asarray(arrays[key]).item())

        extras = {}
        for k, v in arrays.items():
            if k.startswith(cls.EXTRA):  # a 0-d array was a plain scalar (a step, a name)
                v = np.asarray(v)
                extras[k[len(cls.EXTRA) :]] = v.item() if v.ndim == 0 else v
        controller = Controller(text("controller"), json.loads(text("controller_params")))
        return cls(
            controller=controller,
            method=text("method"),
            duration=float(np.asarray(arrays["duration"])),
            **{k: np.asarray(arrays[k]) for k in cls.METRICS},
            **{k: np.asarray(arrays[k]) for k in cls.SERIES if k in arrays},
            extras=extras,
        )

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
