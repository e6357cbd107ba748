"""The ladder's tables in a run folder: claims.csv and claims.md, written by ``slipmj run``
beside results.csv for an experiment with ``vary: {rung: [...]}`` (and printed by
``slipmj ladder report RUN``).

The reference rung is the experiment's ``ladder.reference`` (L0 by default), Fig. 15's
rectangle its ``bounds:``. With ``ladder.solver_check`` the run holds every rung twice,
as it is and under the tighter solver (the cases whose settings have ``solver="tight"``);
the claims are computed on each and joined (:func:`slipmj.ladder.claims.solver_check`).
A search's run (``sweep.method: search``) writes them from each rung's search's samples
(:mod:`slipmj.ladder.claims`, "From a search").
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from slipmj.core.versions import software
from slipmj.gripper.settings import TIGHT
from slipmj.ladder import claims

CLAIMS_CSV = "claims.csv"
CLAIMS_MD = "claims.md"
#: The reference rung when the experiment names none.
DEFAULT_REFERENCE = "L0"


def is_tight(case) -> bool:
    """True for a rung's case under the solver check's tighter solver."""
    return case.settings is not None and case.settings.solver == "tight"


def shipped(groups):
    """The groups of the rungs as they are (what the figures draw)."""
    return [g for g in groups if not is_tight(g.case)]


def reference_of(exp) -> str:
    return exp.ladder.reference if exp.ladder is not None else DEFAULT_REFERENCE


def searched(exp) -> bool:
    """True if the gains of ``exp`` are found by a search, one per rung and controller."""
    return exp.sweep.method.value == "search"


def search_sentence(exp) -> str:
    """What searched the gains, in one sentence (claims.md); empty for a grid."""
    if not searched(exp):
        return ""
    kp, ki = exp.kp.values, exp.ki.values
    return (
        f"Gains: each rung's own search ({exp.sweep.budget:,} simulations per controller, "
        f"seed {exp.sweep.seed}, K_P {min(kp):g}-{max(kp):g} N s/m, K_I {min(ki):g}-"
        f"{max(ki):g} N/m): fronts, dominance, Fig. 15 and the measures from its samples; "
        "the claims on named gains and the clustering are not testable on a search."
    )


def bounds_of(exp) -> claims.Bounds | None:
    b = exp.bounds
    return None if b is None else claims.Bounds(b.max_force, b.max_slip)


def check_sentence() -> str:
    """What the solver check did, in one sentence (claims.md)."""
    return (
        f"Solver check: every rung rerun with {TIGHT.iterations}x the main solver's "
        f"iterations, tolerance {TIGHT.tolerance:g} on it and on noslip, "
        f"{TIGHT.noslip_iterations}x the noslip passes and {TIGHT.step:g} times the step, "
        "against the reference rung rerun the same way. A claim holds where both give the "
        "same verdict on the same gains; a measure where its two values agree within "
        f"{100 * claims.SHIFT_RTOL:g} % of the larger (or both lie below its floor: "
        f"{100 * claims.CHANGE_FLOOR:g} % for an MNF or TSD change, {claims.SHARE_FLOOR:g} for "
        "a share)."
    )


def checked_rows(
    runs: Mapping[str, Mapping[str, claims.Runs]],
    tight: Mapping[str, Mapping[str, claims.Runs]] | None,
    reference: str,
    bounds: claims.Bounds | None,
    searched: bool = False,
) -> list[claims.Checked]:
    """The rows of the rungs as they are, each beside its tight-solver row; ``searched``:
    each rung's runs are its search's samples."""
    rows = claims.ladder_rows(runs, reference, bounds, searched)
    tight_rows = None if not tight else claims.ladder_rows(tight, reference, bounds, searched)
    return claims.solver_check(rows, tight_rows)


def rows_of(exp, groups) -> list[claims.Checked]:
    """The claims rows of every rung of a run, each against the experiment's reference
    rung, with the solver check where the run has one."""
    runs = claims.runs_of_groups(shipped(groups))
    tight = claims.runs_of_groups([g for g in groups if is_tight(g.case)])
    return checked_rows(runs, tight or None, reference_of(exp), bounds_of(exp), searched(exp))


def render(exp, rows: Sequence[claims.Checked], versions=None) -> tuple[str, str]:
    """(claims.csv, claims.md) of ``rows``."""
    versions = software() if versions is None else versions
    reference = reference_of(exp)
    return (
        claims.to_csv(rows, versions, reference),
        claims.to_markdown(
            rows, versions, reference, bounds_of(exp), check_sentence(), search_sentence(exp)
        ),
    )


def write_tables(exp, folder, groups) -> list[str]:
    """Writes claims.csv and claims.md of ``groups``; returns their names. A run without
    both PI and MPI has no claims to check (nothing is written)."""
    names = {g.controller.name for g in groups}
    if not {"pi", "mpi"} <= names:
        return []
    csv_text, md_text = render(exp, rows_of(exp, groups))
    folder.write_table(CLAIMS_CSV, csv_text)
    folder.write_table(CLAIMS_MD, md_text)
    return [CLAIMS_CSV, CLAIMS_MD]
