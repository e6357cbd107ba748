"""One entry point for both models: the exact 1-D Coulomb model and the MuJoCo gripper.

"Backend" in slipmj means only this choice of model: ``"1d"`` or ``"mujoco"``. How the
1-D model is solved is its :class:`~slipmj.core.choices.Method`; how MuJoCo is stepped is the gripper's
business (:mod:`slipmj.gripper.stepping`).
"""

from __future__ import annotations

import numpy as np

from slipmj.core.choices import Backend, Method
from slipmj.core.controllers import ControllerKind
from slipmj.core.plant import NOMINAL_DURATION, Plant
from slipmj.core.results import RECORD_DT, RunResult
from slipmj.errors import UnavailableError
from slipmj.onedim import closed_form, integrator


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
      record: also return time series sampled every :data:`~slipmj.core.results.RECORD_DT`.
      method: for the 1-D model only, see :class:`~slipmj.core.choices.Method`.
      dt: integration step (1-D integrator) or MuJoCo timestep, s; None = default.
      progress: optional callable ``progress(fraction_done)``.
    """
    backend, kind, method = Backend(backend), ControllerKind(kind), Method(method)
    if backend is Backend.MUJOCO:
        try:  # lazily: the 1-D model needs no MuJoCo
            from slipmj.gripper import simulate as gripper
        except ImportError as err:
            if err.name != "mujoco":
                raise
            raise UnavailableError("the mujoco backend needs the mujoco package "
                                   "(pip install 'mujoco>=4.0')") from None
        return gripper.simulate(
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
