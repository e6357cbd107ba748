"""The figures a run can draw: one table, read by the schema and by the run.

Each :class:`Figure` says its name (as ``figures:`` names it, and its file
``figures/<name>.png``), the experiment kind that draws it, what the file must hold for
it, and how it is built from the run's results. The schema reads the table for the names
a file may ask for, the rules they bring and the defaults (:func:`defaults`);
:func:`slipmj.experiments.products.figures` draws what a run names. Nothing here imports
matplotlib: a figure's builder is imported when it is drawn.

A new figure: a builder ``build(view, groups) -> matplotlib Figure`` (a module of
:mod:`slipmj.figures`, reading a :class:`~slipmj.figures.view.RunView`) and one row here.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # slipmj.figures is imported when a figure is drawn, not with the schema
    from slipmj.figures.view import RunView

SWEEP, TIME_RESPONSE = "sweep", "time_response"


@dataclass(frozen=True)
class Figure:
    """One figure of a run.

    Attributes:
      name: as experiment files name it, and its file name (``<name>.png``).
      kind: the experiment kind that draws it (``sweep`` or ``time_response``).
      needs: ``(key, holds(exp), reason)``: what the file must hold for it, refused as
        ``key: reason`` where it does not; None: nothing.
      builder: ``"module:function"``, ``function(view, groups)`` for a figure of the
        figures package, ``function(exp, groups)`` with ``takes_experiment`` (a figure
        that computes from the run first: the robust one).
    """

    name: str
    kind: str
    builder: str
    needs: tuple[str, Callable, str] | None = None
    takes_experiment: bool = False

    def build(self, exp, groups):
        """The matplotlib figure of ``groups``, the results of ``exp``."""
        module, _, function = self.builder.partition(":")
        build = getattr(importlib.import_module(module), function)
        return build(exp, groups) if self.takes_experiment else build(view_of(exp), groups)


_PAPER = "slipmj.figures.experiment"
#: Every figure, in the order a file's kind lists them.
FIGURES: tuple[Figure, ...] = (
    Figure("time_response", TIME_RESPONSE, f"{_PAPER}:build_time_response"),
    Figure("pareto", SWEEP, f"{_PAPER}:build_pareto"),
    Figure("gains_vs_objectives", SWEEP, f"{_PAPER}:build_gains_vs_objectives"),
    Figure("fronts", SWEEP, f"{_PAPER}:build_fronts"),
    Figure(
        "feasible",
        SWEEP,
        f"{_PAPER}:build_feasible",
        needs=(
            "bounds",
            lambda e: e.bounds is not None,
            "missing (the feasible figure needs max_force and max_slip)",
        ),
    ),
    Figure(
        "robust",
        SWEEP,
        "slipmj.experiments.robust_run:build",
        needs=(
            "uncertainty",
            lambda e: e.uncertainty is not None,
            "missing (the robust figure needs a set)",
        ),
        takes_experiment=True,
    ),
    Figure(
        "ladder",
        SWEEP,
        f"{_PAPER}:build_ladder",  # slipmj.figures.ladder's, with the paper's caption
        needs=(
            "figures",
            lambda e: e.is_ladder,
            "expected ladder only with vary.rung (one front per rung)",
        ),
    ),
)
BY_NAME = {f.name: f for f in FIGURES}


def names(kind: str) -> tuple[str, ...]:
    """The figures an experiment of ``kind`` may ask for."""
    return tuple(f.name for f in FIGURES if f.kind == kind)


def defaults(exp) -> tuple[str, ...]:
    """What a run of ``exp`` draws when its file names no figures: a time response's
    time series; a sweep's front and gains (with ``vary``: the fronts; a ladder: the
    ladder figure first), then the feasible and robust figures where the file holds
    their bounds and set."""
    if exp.kind.value == TIME_RESPONSE:
        return ("time_response",)
    if exp.vary is None:
        figs: tuple[str, ...] = ("pareto", "gains_vs_objectives")
    else:
        figs = ("ladder", "fronts") if exp.is_ladder else ("fronts",)
    return (
        figs
        + ("feasible",) * (exp.bounds is not None)
        + ("robust",) * (exp.uncertainty is not None)
    )


def unmet(exp):
    """``(key, reason)`` of each figure ``exp`` names whose needs its file does not hold."""
    for name in dict.fromkeys(exp.figures):
        figure = BY_NAME.get(name)
        if figure is not None and figure.needs is not None and not figure.needs[1](exp):
            yield figure.needs[0], figure.needs[2]


def view_of(exp) -> RunView:
    """What the figures of ``exp`` know of it (:class:`~slipmj.figures.view.RunView`)."""
    from slipmj.figures.view import RunView

    search = exp.sweep.method.value == "search"
    return RunView(
        name=exp.name,
        description=exp.description,
        backend=exp.backend.value,
        plant=exp.plant,
        duration=exp.duration,
        kp=exp.kp.values,
        ki=exp.ki.values,
        method=exp.method.value,
        dt=exp.dt,
        searched=search,
        budget=exp.sweep.budget if search else 0,
        seed=exp.sweep.seed if search else 0,
        bounds=None if exp.bounds is None else (exp.bounds.max_force, exp.bounds.max_slip),
        members=0 if exp.uncertainty is None else len(exp.uncertainty.members),
        scene=exp.scene,
        gripper=exp.gripper,
    )
