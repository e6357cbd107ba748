"""The ladder's tables in a run folder: claims.csv and claims.md, written by ``slipmj run``
beside results.csv for an experiment with ``vary: {rung: [...]}`` (and printed by
``slipmj ladder report RUN``)."""

from __future__ import annotations

from slipmj.ladder import claims
from slipmj.ladder.rungs import REFERENCE

CLAIMS_CSV = "claims.csv"
CLAIMS_MD = "claims.md"


def rows_of(exp, groups) -> list[claims.Row]:
    """The claims rows of every rung of a run, each against the reference rung L0 (or, if
    the run has no L0, against its first rung, as the rows then say)."""
    runs = claims.runs_of_groups(groups)
    reference = REFERENCE if REFERENCE in runs else next(iter(runs))
    return claims.ladder_rows(runs, reference)


def write_tables(exp, folder, groups) -> list[str]:
    """Writes claims.csv and claims.md of ``groups``; returns their names. A run without
    both PI and MPI has no claims to check (nothing is written)."""
    names = {g.controller.name for g in groups}
    if not {"pi", "mpi"} <= names:
        return []
    rows = rows_of(exp, groups)
    folder.write_table(CLAIMS_CSV, claims.to_csv(rows))
    folder.write_table(CLAIMS_MD, claims.to_markdown(rows))
    return [CLAIMS_CSV, CLAIMS_MD]
