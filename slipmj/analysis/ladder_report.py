"""The claims table of a finished ladder run, a grid's or a search's, recomputed from its
results.csv (``slipmj ladder report RUN [--csv]``; the run itself writes claims.md and
claims.csv, :mod:`slipmj.ladder.run_tables`)."""

from __future__ import annotations

from slipmj.errors import SlipmjError


def _folder(path):
    from slipmj.experiments.schema import from_mapping
    from slipmj.experiments.store import RunFolder

    folder = RunFolder(path)
    exp = from_mapping(folder.config(), str(folder.file("config.yaml")))
    if not exp.is_ladder:
        raise SlipmjError(f"{path}: config.yaml: vary: expected rung (a ladder run)")
    return folder, exp


def claims_of_folder(path) -> list:
    """The claims rows of the run folder ``path`` (a ladder experiment's), with the solver
    check where the run has one (:class:`slipmj.ladder.claims.Checked`)."""
    from slipmj import simulation
    from slipmj.experiments.plan import RunPlan
    from slipmj.experiments.store import RESULTS
    from slipmj.ladder import claims, run_tables

    folder, exp = _folder(path)
    steps: dict[str, float] = {}
    rung_of: dict[str, str] = {}
    tight_of: dict[str, str] = {}
    for case in RunPlan.of(exp).cases:
        s = case.settings
        steps[case.label] = simulation.mujoco_timestep(exp.dt, s)
        (tight_of if run_tables.is_tight(case) else rung_of)[case.label] = str(case.value)
    rows = folder.read_table(RESULTS)
    v0, duration = exp.plant.v0, exp.duration
    runs = claims.runs_of_rows(rows, rung_of, steps, v0, duration)
    tight = claims.runs_of_rows(rows, tight_of, steps, v0, duration) if tight_of else None
    return run_tables.checked_rows(
        runs,
        tight,
        run_tables.reference_of(exp),
        run_tables.bounds_of(exp),
        run_tables.searched(exp),
    )


def report_of_folder(path) -> tuple[str, str]:
    """(claims.csv, claims.md) of the run folder ``path``, recomputed from its results.csv,
    with the software versions its run.json recorded."""
    from slipmj.ladder import run_tables

    folder, exp = _folder(path)
    versions = folder.run_info().get("versions") or {}
    return run_tables.render(exp, claims_of_folder(path), versions)
