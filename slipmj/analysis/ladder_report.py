"""The claims table of a finished ladder run, recomputed from its results.csv
(``slipmj ladder report RUN [--csv]``; the run itself writes claims.md and claims.csv,
:mod:`slipmj.ladder.run_tables`)."""

from __future__ import annotations

from slipmj.errors import SlipmjError


def claims_of_folder(path) -> list:
    """The claims rows of the run folder ``path`` (a ladder experiment's)."""
    from slipmj.experiments.plan import RunPlan
    from slipmj.experiments.schema import from_mapping
    from slipmj.experiments.store import RESULTS, RunFolder
    from slipmj.ladder import claims
    from slipmj.ladder.rungs import REFERENCE

    folder = RunFolder(path)
    exp = from_mapping(folder.config(), str(folder.file("config.yaml")))
    if not exp.is_ladder:
        raise SlipmjError(f"{path}: config.yaml: vary: expected rung (a ladder run)")
    from slipmj import simulation

    cases = RunPlan.of(exp).cases
    steps = {case.label: simulation.mujoco_timestep(exp.dt, case.settings) for case in cases}
    runs = claims.runs_of_rows(folder.read_table(RESULTS), steps, exp.plant.v0, exp.duration)
    reference = REFERENCE if REFERENCE in runs else next(iter(runs))
    return claims.ladder_rows(runs, reference)
