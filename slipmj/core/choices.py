"""The names a user picks a model and a solver by (experiment files, the command line).

They live here, apart from the code they select, so that reading an experiment file
imports no solver.
"""

from __future__ import annotations

from enum import Enum


class Backend(str, Enum):
    """Which model simulates: the exact 1-D Coulomb model or the MuJoCo gripper."""

    ONE_D = "1d"
    MUJOCO = "mujoco"


class Method(str, Enum):
    """How the 1-D model is solved."""

    AUTO = "auto"  # the closed form where it applies, else the piecewise-exact solver
    CLOSED_FORM = "closed-form"  # no lag, no noise: the piecewise closed form
    PIECEWISE_EXACT = "piecewise-exact"  # lag, noise, any disturbance: exact, event-driven
    INTEGRATOR = "integrator"  # fixed-step RK4 with exact events: the independent check


#: The Pareto search's kept sampler (``slipmj.search.samplers``; a search's default): named
#: here, below the search layer, so that figures can key a run's tables by it.
KEPT_SAMPLER = "tpe-fill"
