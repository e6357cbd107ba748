"""The price of robustness, worked out for one controller and one uncertainty set.

:func:`study` runs the nominal plant and the set over a gain grid (1-D model), finds the
robust front, picks one gain pair on it (the knee, or the one given), takes every member's
run at that pair (the cloud), and optionally places a controller that needs no mu (e.g.
``examples/adaptive_mpi.py:AdaptiveMPI``) on the same plane: its worst case over the set
at a few gain pairs. Nothing here draws; :mod:`slipmj.figures.robust` does.

Command line (writes the figure and a JSON summary)::

    slipmj robust study experiments/robust_mpi.yaml \
        --adaptive examples/adaptive_mpi.py:AdaptiveMPI --out runs/robust_mpi.png
"""

from __future__ import annotations

import numpy as np

from slipmj import simulation
from slipmj.errors import InputError
from slipmj.experiments import robust
from slipmj.experiments.plan import RunPlan
from slipmj.experiments.robust import Adaptive, RobustStudy, chosen_pair
from slipmj.experiments.robust_run import load_robust
from slipmj.experiments.uncertainty import UncertaintySet

#: Slip bounds of the price curve, m: log-spaced over the paper grid's TSD range.
DEFAULT_SLIPS = np.geomspace(0.01, 1.0, 41)
#: Run length and control period of the adaptive controller's runs (integrator), s: most
#: MPI runs stop within 1 s on the sets shipped (a pair with a member still slipping at
#: the end is left out of the comparison), and 1 ms is the MuJoCo scene's control period.
ADAPTIVE_DURATION = 3.0
ADAPTIVE_DT = 1e-3
#: Gain pairs of the robust front the adaptive controller is run at (distinct points).
ADAPTIVE_PAIRS = 12


def _spread(front: np.ndarray, worst: robust.WorstCase, k: int) -> np.ndarray:
    """``k`` front pairs spread evenly along the front's distinct (MNF, TSD) points."""
    pts = np.column_stack([worst.mnf_worst[front], worst.tsd_worst[front]])
    _, first = np.unique(np.round(pts, 9), axis=0, return_index=True)
    distinct = front[np.sort(first)]
    take = np.unique(np.linspace(0, distinct.size - 1, min(k, distinct.size)).round().astype(int))
    return distinct[take]


def study(
    controller,
    kp,
    ki,
    uset: UncertaintySet,
    duration: float,
    *,
    chosen=None,
    bounds=None,
    slips=DEFAULT_SLIPS,
    adaptive: str | None = None,
    adaptive_members=None,
    adaptive_pairs: int = ADAPTIVE_PAIRS,
    progress=None,
) -> RobustStudy:
    """Nominal and robust fronts of ``controller`` over the gains, the price per slip bound,
    the cloud at ``chosen`` (a ``(kp, ki)`` pair of the grid; default :func:`chosen_pair`
    for ``bounds``), and
    the ``adaptive`` controller's worst case over ``adaptive_members`` (default: every
    member) at ``adaptive_pairs`` pairs spread along the robust front."""
    kp, ki = np.asarray(kp, float), np.asarray(ki, float)
    hits = np.flatnonzero((kp == chosen[0]) & (ki == chosen[1])) if chosen is not None else None
    if hits is not None and not hits.size:  # before the work
        raise InputError(f"--chosen: ({chosen[0]:g}, {chosen[1]:g}) is not a gain pair of the grid")
    nominal = simulation.simulate("1d", controller, kp, ki, uset.nominal, duration, force=True)
    worst = robust.worst_case(controller, kp, ki, uset, duration, progress=progress)
    i = chosen_pair(worst, bounds) if hits is None else int(hits[0])
    cloud = robust.member_table(controller, kp[i : i + 1], ki[i : i + 1], uset, duration)
    price = robust.price_of_robustness(nominal.mnf, nominal.tsd, worst, slips)
    adapt = None
    if adaptive is not None:
        members = tuple(adaptive_members if adaptive_members is not None else uset.members)
        at = _spread(worst.front, worst, adaptive_pairs)
        at = np.unique(np.append(at, i))

        def run(c, kp_, ki_, member, d, **kw):
            return simulation.simulate(
                "1d", c, kp_, ki_, member.plant, ADAPTIVE_DURATION, dt=ADAPTIVE_DT, force=True
            )

        a_worst = robust.worst_case(adaptive, kp[at], ki[at], members, ADAPTIVE_DURATION, run=run)
        a_cloud = robust.member_table(
            adaptive, kp[i : i + 1], ki[i : i + 1], members, ADAPTIVE_DURATION, run=run
        )
        fixed = robust.worst_case(controller, kp, ki, members, duration)
        adapt = Adaptive(adaptive.rpartition(":")[2], a_worst, a_cloud, len(members), fixed)
    return RobustStudy(
        str(getattr(controller, "value", controller)), nominal, worst, price, i, cloud, adapt
    )


def study_file(
    path,
    overrides=(),
    *,
    adaptive: str | None = None,
    adaptive_corners=True,
    chosen=None,
    force: bool = False,
) -> tuple[str, list[RobustStudy]]:
    """(the figure's title, a :func:`study` per controller) of an experiment file with an
    ``uncertainty:`` set (:func:`slipmj.experiments.robust_run.load_robust`), over its
    gains, for its bounds; ``adaptive`` runs beside MPI only, on the set's corners
    (``adaptive_corners``) or every member.

    Raises:
      LimitError: the study (the file's run: its grid times the set's members, and the
        nominal plant) is past the limits :func:`slipmj.core.budget.check` keeps, unless
        ``force``; before anything is computed.
    """
    from slipmj.core import budget
    from slipmj.experiments import runner

    exp = load_robust(path, overrides)
    work = RunPlan.of(exp)
    budget.check(runner.estimate(exp), force=force)
    uset = exp.uncertainty
    kp, ki = work.gains
    bounds = (exp.bounds.max_force, exp.bounds.max_slip) if exp.bounds else None
    studies = []
    for c in work.controllers:
        name = str(getattr(c, "value", c))
        studies.append(
            study(
                c,
                kp,
                ki,
                uset,
                exp.duration,
                chosen=chosen,
                bounds=bounds,
                adaptive=adaptive if adaptive and name == "mpi" else None,
                adaptive_members=uset.corners() if adaptive_corners else None,
            )
        )
    return f"{exp.name}: {exp.description}", studies
