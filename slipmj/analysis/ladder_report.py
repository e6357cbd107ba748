"""Prints the claims table of a finished ladder run, recomputed from its results.csv:
``python3 -m slipmj.analysis.ladder_report RUN_FOLDER [--csv]`` (the run itself writes claims.md and
claims.csv, :mod:`slipmj.ladder.run_tables`). Bad input: one line, exit 2."""

from __future__ import annotations

import argparse
import sys

from slipmj.errors import SlipmjError


def claims_of_folder(path) -> list:
    """The claims rows of the run folder ``path`` (a ladder experiment's)."""
    from slipmj.experiments.plan import cases_of
    from slipmj.experiments.schema import from_mapping
    from slipmj.experiments.store import RESULTS, RunFolder
    from slipmj.ladder import claims
    from slipmj.ladder.rungs import REFERENCE

    folder = RunFolder(path)
    exp = from_mapping(folder.config(), str(folder.file("config.yaml")))
    if exp.vary is None or exp.vary.key != "rung":
        raise SlipmjError(f"{path}: config.yaml: vary: expected rung (a ladder run)")
    from slipmj import simulation

    steps = {
        case.label: simulation.mujoco_timestep(exp.dt, case.settings) for case in cases_of(exp)
    }
    runs = claims.runs_of_rows(folder.read_table(RESULTS), steps, exp.plant.v0, exp.duration)
    reference = REFERENCE if REFERENCE in runs else next(iter(runs))
    return claims.ladder_rows(runs, reference)


def main(argv=None) -> int:
    from slipmj.ladder import claims

    parser = argparse.ArgumentParser(
        prog="python3 -m slipmj.analysis.ladder_report", description=__doc__
    )
    parser.add_argument("run", help="a finished ladder run's folder")
    parser.add_argument("--csv", action="store_true", help="CSV instead of Markdown")
    args = parser.parse_args(argv)
    try:
        rows = claims_of_folder(args.run)
    except (SlipmjError, OSError) as err:
        print(f"python3 -m slipmj.analysis.ladder_report: error: {err}", file=sys.stderr)
        return 2
    print(claims.to_csv(rows) if args.csv else claims.to_markdown(rows), end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
