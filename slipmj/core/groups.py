"""The results of an experiment, grouped as its figures and tables show them.

An experiment runs every controller on every case (one value of its ``vary``, or the
plant itself): a :class:`Group` is the results of one (case, controller) over the whole
gain grid, with the indices of its Pareto-optimal gain pairs. Tables
(:mod:`slipmj.experiments.tables`) and figures (:mod:`slipmj.figures.experiment`) read
groups; they live here, below both.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from slipmj.core.controllers import Controller
from slipmj.core.pareto import pareto_front
from slipmj.core.plant import Plant
from slipmj.core.results import RunResult


@dataclass(frozen=True)
class Case:
    """One (variation value, plant) of an experiment; ``label`` is "" without ``vary``.
    ``settings``: the MuJoCo gripper's own settings where the variation chooses them (a
    rung of the realism ladder, ``vary: {rung: [...]}``), else None (the experiment's)."""

    index: int
    label: str
    value: float | str | None
    plant: Plant
    settings: Any = None  # a slipmj.gripper.settings.GripperSettings


@dataclass(frozen=True)
class Group:
    """All results of one (case, controller): ``result`` over the whole gain grid and
    ``front``, the indices of its Pareto-optimal pairs ordered by MNF."""

    case: Case
    controller: Controller
    result: RunResult
    front: np.ndarray

    @classmethod
    def of(cls, case: Case, controller: Controller, result: RunResult) -> Group:
        """The group of ``result``, its Pareto front (MNF and TSD minimised) computed over
        the runs that held the object: a MuJoCo run whose object left the grasp
        (``extras["dropped"]``) is an outcome of its own, never on a front."""
        points = np.column_stack([result.mnf, result.tsd]).astype(float)
        points[dropped(result)] = np.nan  # rows with a NaN are never on the front
        return cls(case, controller, result, pareto_front(points))

    @property
    def label(self) -> str:
        return self.case.label


def dropped(result: RunResult) -> np.ndarray:
    """True where the object left the grasp (a MuJoCo run's ``extras["dropped"]``), else
    False, ``(n,)``."""
    value = result.extras.get("dropped")
    n = np.asarray(result.mnf).shape[0]
    if value is None or np.ndim(value) != 1 or np.shape(value)[0] != n:
        return np.zeros(n, bool)
    return np.asarray(value, dtype=bool)


def cases_in(groups: Sequence[Group]) -> list[Case]:
    """The cases of ``groups``, each once, in their order (a run's groups hold every case
    with every controller, in the order of slipmj.experiments.plan)."""
    return list({g.case.index: g.case for g in groups}.values())


def controllers_in(groups: Sequence[Group]) -> list[Controller]:
    """The controllers of ``groups``, each once, in their order."""
    return list(dict.fromkeys(g.controller for g in groups))
