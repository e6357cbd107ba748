"""slipmj: slip-suppression grip control (PI / monotonic PI) in an exact 1-D Coulomb model
and in MuJoCo.

The public API, each re-exported here from the layer that owns it::

    from slipmj import Plant, simulate, pareto_front
    r = simulate("1d", "mpi", kp=[10, 20], ki=[30, 30], plant=Plant(mass=1.2))
    r.mnf, r.tsd, r.stop_time          # N, m, s (NaN: never stopped)

Importing slipmj imports neither MuJoCo nor matplotlib; ``simulate("mujoco", ...)`` and
the figures load them when first used.
"""

from slipmj.core.choices import Backend, Method
from slipmj.core.controllers import MPI, PI, Controller, PIController
from slipmj.core.feasible import Feasibility
from slipmj.core.feasible import analyse as feasible_gains
from slipmj.core.grids import gain_grid, paper_grid
from slipmj.core.pareto import pareto_front, pareto_mask
from slipmj.core.plant import Plant
from slipmj.core.results import RunResult
from slipmj.errors import (
    ConfigError,
    DamagedFileError,
    InputError,
    LimitError,
    ModelError,
    OutputError,
    PlantError,
    RunFolderError,
    SimulationError,
    SlipmjError,
    UnavailableError,
)
from slipmj.experiments.runner import run_experiment
from slipmj.experiments.schema import Experiment
from slipmj.experiments.schema import load as load_experiment
from slipmj.experiments.store import RunFolder
from slipmj.gripper.settings import GripperSettings
from slipmj.simulation import simulate

__all__ = [
    "MPI",
    "PI",
    "Backend",
    "ConfigError",
    "Controller",
    "DamagedFileError",
    "Experiment",
    "Feasibility",
    "GripperSettings",
    "InputError",
    "LimitError",
    "Method",
    "ModelError",
    "OutputError",
    "PIController",
    "Plant",
    "PlantError",
    "RunFolder",
    "RunFolderError",
    "RunResult",
    "SimulationError",
    "SlipmjError",
    "UnavailableError",
    "feasible_gains",
    "gain_grid",
    "load_experiment",
    "paper_grid",
    "pareto_front",
    "pareto_mask",
    "run_experiment",
    "simulate",
]
__version__ = "0.2.0"
