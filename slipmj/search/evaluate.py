"""The search's ``evaluate``: one batch of gain pairs through :func:`slipmj.simulate`."""

from __future__ import annotations

import numpy as np

from slipmj import simulation

#: Per-pair metrics a search keeps of every simulation (those of results.csv).
METRICS = ("mnf", "tsd", "stop_time", "finite_slip", "diverged")


def simulator(backend, controller, plant, duration: float, **options):
    """``evaluate(kp, ki)`` running ``controller`` on ``backend`` ("1d" or "mujoco";
    a built-in law or a user's class) for each gain pair, one batched call per batch.

    ``options`` go to :func:`slipmj.simulate` (method, dt, gripper, nthread...). The
    whole search is checked against the limits by its caller, so each batch is run with
    ``force``. Returns :data:`METRICS` and the model's per-pair extras (``extra_*``).
    """

    def evaluate(kp, ki) -> dict:
        result = simulation.simulate(
            backend,
            controller,
            np.asarray(kp, float),
            np.asarray(ki, float),
            plant,
            duration,
            force=True,
            **options,
        )
        out = {k: np.asarray(getattr(result, k)) for k in METRICS}
        out["finite_slip"] = out["finite_slip"].astype(bool)
        out["diverged"] = out["diverged"].astype(bool)
        for k, v in result.per_simulation_extras().items():
            if v.dtype.kind in "fib":
                out[f"extra_{k}"] = v
        return out

    return evaluate
