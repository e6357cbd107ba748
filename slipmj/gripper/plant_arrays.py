"""Per-simulation plant parameters of a MuJoCo batch."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from slipmj.core.plant import Plant
from slipmj.errors import InputError


@dataclass(frozen=True)
class PlantArrays:
    """Per-simulation plant parameters, each of shape ``(n,)``, plus shared ones.

    mass (kg), mu, mu_static (-), v0 (m/s), tau (s) and disturbance (N) may differ
    between simulations of one batch, and so may the lag's initial state (``lag_zero``);
    gravity and the noise (psd, dt, seed) are shared, because the noise realisation is
    common to the sweep.
    """

    mass: np.ndarray
    mu: np.ndarray
    mu_static: np.ndarray
    v0: np.ndarray
    tau: np.ndarray
    disturbance: np.ndarray
    gravity: float
    noise_psd: float
    noise_dt: float
    seed: int
    v_stribeck: np.ndarray | None = None
    viscous: np.ndarray | None = None
    lag_zero: np.ndarray | None = None  # (n,) bool: lag_start "zero" (else "command")
    stribeck: np.ndarray | None = None  # (n,) bool: friction "stribeck" (else "coulomb")

    PER_SIM = ("mass", "mu", "mu_static", "v0", "tau", "disturbance", "v_stribeck", "viscous")
    #: Per-simulation flags made from a plant's choice fields.
    FLAGS = ("lag_zero", "stribeck")
    SHARED = ("gravity", "noise_psd", "noise_dt", "seed")

    @classmethod
    def of(cls, plants: Plant | Sequence[Plant], n: int) -> PlantArrays:
        """From one Plant (every simulation) or ``n`` Plants (one each)."""
        plants = [plants] if isinstance(plants, Plant) else list(plants)
        if len(plants) not in (1, n):
            raise InputError(f"plants: expected 1 or {n} Plant objects, got {len(plants)}")
        first = plants[0]
        for p in plants:
            for key in cls.SHARED:
                if getattr(p, key) != getattr(first, key):
                    raise InputError(
                        f"plants: {key} must be the same for every simulation of a batch "
                        f"({getattr(first, key)!r} != {getattr(p, key)!r})"
                    )
        # Any: keyword arguments unpacked from a dict; mypy cannot tie each key to its field.
        arrays: dict[str, Any] = {
            key: np.broadcast_to(np.array([getattr(p, key) for p in plants], float), (n,)).copy()
            for key in cls.PER_SIM
        }

        def flag(test):
            return np.broadcast_to(np.array([test(p) for p in plants]), (n,)).copy()

        return cls(
            **arrays,
            **{key: getattr(first, key) for key in cls.SHARED},
            lag_zero=flag(lambda p: p.lag_start == "zero"),
            stribeck=flag(lambda p: p.friction == "stribeck"),
        )

    def subset(self, idx) -> PlantArrays:
        """The plants of simulations ``idx`` (the shared fields unchanged)."""
        per_sim = {k: getattr(self, k)[idx] for k in (*self.PER_SIM, *self.FLAGS)}
        return dataclasses.replace(self, **per_sim)
