"""The plan of a run: what a validated :class:`~slipmj.experiments.schema.Experiment` asks
to compute.

The schema describes and validates the file; this module reads it as work, once: a
:class:`RunPlan` holds every controller on every case (one per value of ``vary``) over
the gain grid, on the MuJoCo gripper the file names. A run makes it where it starts and
hands it down; :func:`slipmj.experiments.chunks.plan` cuts that work into chunks.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from slipmj.core.controllers import BUILTIN_NAMES, Controller
from slipmj.core.grids import gain_grid
from slipmj.core.groups import Case
from slipmj.errors import ConfigError
from slipmj.experiments.schema import Experiment
from slipmj.gripper.settings import GripperSettings
from slipmj.ladder import rungs


@dataclass(frozen=True, eq=False)
class RunPlan:
    """What a validated experiment asks to compute, worked out once and handed down.

    Made by :meth:`of` where a run (or an estimate, a figure study) starts; everything
    below it reads these fields instead of working them out of ``exp`` again.

    Attributes:
      exp: the validated experiment.
      cases: one per value of ``vary`` (its plant, and a rung's gripper settings), or the
        plant alone.
      controllers: PI, MPI, or a user's class with ``params`` (equal on every call, so
        they key dicts and compare with ``==``).

    The gain grid (:attr:`gains`) and the file's gripper (:attr:`gripper`) are worked out
    when first read: a grid too large to make is counted and refused first, and a
    progress count needs no MuJoCo.
    """

    exp: Experiment
    cases: tuple[Case, ...]
    controllers: tuple[Controller, ...]

    @classmethod
    def of(cls, exp: Experiment) -> RunPlan:
        """The plan of ``exp``."""
        controllers = tuple(
            Controller(c, {} if c in BUILTIN_NAMES else exp.params or {}) for c in exp.controller
        )
        return cls(exp, _cases(exp), controllers)

    @functools.cached_property
    def gains(self) -> tuple[np.ndarray, np.ndarray]:
        """All (kp, ki) pairs, K_P-major, each ``(n,)``; made on first use, so that an
        estimate counts a grid too large to make before it refuses it."""
        return gain_grid(self.exp.kp.values, self.exp.ki.values)

    @functools.cached_property
    def gripper(self) -> GripperSettings | None:
        """The MuJoCo gripper's settings the file names (``scene`` and ``gripper``), or
        None where it names neither; a scene path is read relative to the file."""
        exp = self.exp
        if exp.scene is None and exp.gripper is None:
            return None
        from slipmj.gripper import scene as sc  # MuJoCo itself: only when needed

        settings = exp.gripper or GripperSettings()
        if exp.scene is not None:
            name = exp.scene
            if name not in sc.shipped() and not Path(name).is_absolute():
                beside = Path(exp.source).parent / name
                name = str(beside.resolve()) if beside.exists() else name
            try:
                sc.resolve(name)
            except sc.SceneError as err:
                raise ConfigError(exp.source, "scene", str(err)) from None
            settings = settings.replace(scene=name)
        return settings

    def gripper_for(self, case: Case) -> GripperSettings | None:
        """The MuJoCo gripper settings of one case: its rung's, else the file's
        (:attr:`gripper`; None where the file names none)."""
        return case.settings if case.settings is not None else self.gripper


def _cases(exp: Experiment) -> tuple[Case, ...]:
    """One case per value of ``vary``, or the plant alone. A ladder with
    ``ladder.solver_check`` has each rung twice: as it is, then (after every rung) under
    the tighter solver (:func:`tight_label`)."""
    if exp.vary is None:
        return (Case(0, "", None, exp.plant),)
    cases = [
        Case(
            i,
            label,
            v,
            exp.vary.apply(exp.plant, v),
            rungs.BY_NAME[str(v)].settings if exp.is_ladder else None,
        )
        for i, (label, v) in enumerate(zip(exp.vary.labels, exp.vary.values))
    ]
    if exp.is_ladder and exp.ladder is not None and exp.ladder.solver_check:
        n = len(cases)
        cases += [
            Case(n + c.index, tight_label(c.label), c.value, c.plant, _tightened(c.settings))
            for c in cases
        ]
    return tuple(cases)


def tight_label(label: str) -> str:
    """The label of a rung's case under the solver-sensitivity check."""
    return f"{label} (tight solver)"


def _tightened(settings):
    """A rung's settings under the tighter solver, at half its step (the scene's step is
    read from its model where the rung gives none)."""
    from slipmj import simulation

    return settings.tightened(simulation.mujoco_timestep(None, settings))


def with_absolute_paths(exp: Experiment) -> Experiment:
    """``exp`` with every file it names as an absolute path: a user's ``scene:`` (read
    relative to the experiment file, else to the current folder), a user's controller
    file (relative to the current folder) and a reference run folder. A run uses and
    stores this form (its config.yaml), so that the stored config reruns, to the same
    chunks, from any folder."""
    changes: dict = {}
    if exp.scene is not None and not _shipped_scene(exp.scene):
        beside = Path(exp.source).parent / exp.scene
        path = beside if not Path(exp.scene).is_absolute() and beside.exists() else Path(exp.scene)
        changes["scene"] = str(path.resolve())
    controllers = tuple(_absolute_controller(c) for c in exp.controller)
    if controllers != exp.controller:
        changes["controller"] = controllers
    ref = exp.sweep.reference
    if ref not in ("auto", "none") and not Path(ref).is_absolute():
        changes["sweep"] = exp.sweep.model_copy(update={"reference": str(Path(ref).resolve())})
    return exp.replace(**changes) if changes else exp


def _shipped_scene(name: str) -> bool:
    from slipmj.gripper import scene as sc  # MuJoCo: only for a MuJoCo run's scene

    return name in sc.shipped()


def _absolute_controller(name: str) -> str:
    where, sep, cls = name.rpartition(":")
    if name in BUILTIN_NAMES or not sep or not where.endswith(".py") or Path(where).is_absolute():
        return name
    return f"{Path(where).resolve()}:{cls}"
