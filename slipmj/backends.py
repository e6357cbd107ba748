"""One entry point for both models: the exact 1-D Coulomb model and MuJoCo."""

from __future__ import annotations

from enum import Enum

import numpy as np

from slipmj import closed_form, integrator
from slipmj.controllers import ControllerKind
from slipmj.plant import NOMINAL_DURATION, Plant
from slipmj.results import RunResult

#: Spacing of recorded time series, s: fine enough to draw a 10 s run.
RECORD_DT = 1e-3


class Backend(str, Enum):
    ONE_D = "1d"
    MUJOCO = "mujoco"


class Method(str, Enum):
    """How the 1-D model is solved."""

    AUTO = "auto"  # closed form where it is exact, else the integrator
    CLOSED_FORM = "closed-form"
    INTEGRATOR = "integrator"


def simulate(
    backend: Backend | str,
    kind: ControllerKind | str,
    kp,
    ki,
    plant: Plant = Plant(),
    duration: float = NOMINAL_DURATION,
    *,
    record: bool = False,
    method: Method | str = Method.AUTO,
    dt: float | None = None,
    progress=None,
) -> RunResult:
    """Runs PI or MPI for every gain pair ``(kp[i], ki[i])`` on one model.

    Args:
      backend: "1d" or "mujoco".
      kind: "pi" or "mpi".
      kp, ki: gains, N s/m and N/m, scalars or ``(n,)``.
      plant: the physical setup.
      duration: run length, s.
      record: also return time series sampled every :data:`RECORD_DT`.
      method: for the 1-D model only, see :class:`Method`.
      dt: integration step (1-D integrator) or MuJoCo timestep, s; None = default.
      progress: optional callable ``progress(fraction_done)``.
    """
    backend, kind, method = Backend(backend), ControllerKind(kind), Method(method)
    if backend is Backend.MUJOCO:
        from slipmj import mujoco_sim  # imported lazily: the 1-D model needs no MuJoCo

        return mujoco_sim.simulate(
            kind, kp, ki, plant, duration, record=record, timestep=dt, progress=progress
        )
    if method is Method.AUTO:
        method = Method.CLOSED_FORM if closed_form.applies(plant, ki) else Method.INTEGRATOR
    if method is Method.CLOSED_FORM:
        t_eval = None
        if record:
            t_eval = np.linspace(0.0, duration, int(round(duration / RECORD_DT)) + 1)
        result = closed_form.solve(kind, kp, ki, plant, duration, t_eval=t_eval)
        if progress is not None:
            progress(1.0)
        return result
    return integrator.simulate(
        kind,
        kp,
        ki,
        plant,
        duration,
        dt=dt or integrator.DEFAULT_DT,
        record=record,
        record_dt=RECORD_DT if record else None,
        progress=progress,
    )
