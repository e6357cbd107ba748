"""Experiment files: YAML in, a validated, typed :class:`Experiment` out.

Shape of a file (``experiments/fig08_mpi_pareto.yaml``)::

    name: fig08_mpi_pareto
    description: MPI, Pareto front of MNF vs TSD, v0 = 1 m/s (paper Fig. 8)
    kind: sweep                 # sweep | time_response
    backend: 1d                 # 1d | mujoco
    controller: [mpi, pi]       # pi | mpi | path/to/file.py:ClassName, or a list of them
    params: {}                  # keyword arguments of a user's controller class
    plant: {mass: 1.0, mu: 0.7, mu_static: 1.0, v0: 1.0, tau: 0.0, noise_psd: 0.0}
    duration: 10.0              # (s)
    sweep:
      kp: {start: 10, stop: 100, num: 91}   # (N s/m); or {values: [10, 20]}, or [10, 20]
      ki: {start: 10, stop: 500, num: 491}  # (N/m)
      method: grid                          # or search: budget, seed, baseline, reference
                                            # (docs/search.md)
    vary: {plant.v0: [1, 2, 3]}             # optional: one front per value
    bounds: {max_force: 40, max_slip: 0.05} # optional: the feasible rectangle (N, m)
    uncertainty: {plant.mu: {min: 0.5, max: 0.9, num: 5}}  # optional: robust gains
    figures: [pareto]                       # optional: which figures to draw

``plant`` takes the fields of :class:`slipmj.core.plant.Plant`, each checked against
its own description (unit, range; ``lag_start`` is ``zero`` or ``command``). ``vary``
takes one key: a plant field (``plant.v0``, ``plant.tau``, ``plant.noise_dt``,
``plant.seed``, ``plant.friction`` with names, ...) or ``plant.friction_scale``,
which multiplies both ``mu`` and ``mu_static``. Its value is a list, or
``{values: [...], labels: [...]}`` to name the curves.

Every problem raises :class:`~slipmj.errors.ConfigError`, one line:
``FILE: KEY.PATH: what was expected``.

The parts: :mod:`.models` (the pydantic models), :mod:`.messages` (their errors in
slipmj's words), :mod:`.overrides` (YAML, ``--set KEY=VALUE`` and loading).
"""

from slipmj.errors import ConfigError
from slipmj.experiments.schema.models import Experiment, ExperimentKind
from slipmj.experiments.schema.overrides import apply_overrides, from_mapping, load

__all__ = ["ConfigError", "Experiment", "ExperimentKind", "apply_overrides", "from_mapping", "load"]
