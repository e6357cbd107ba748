"""Runs an experiment into a run folder, resumably (what ``slipmj run`` does).

The runner orchestrates; each step has its module:

1. Before anything is computed, the run folder is checked for writing, the whole run is
   estimated (:func:`~slipmj.experiments.chunks.estimate_run`: time, memory, disk) and
   refused past a limit unless ``force``, and the folder's writer lock is taken (a
   second writer refuses, or waits).
2. Chunks (:mod:`slipmj.experiments.chunks`): every stored chunk that verifies is
   reused, the rest computed (here or on a pool) and stored as each finishes, so an
   interrupted run started again recomputes only what is missing. Rejected chunks are
   counted (``RunOutcome.rejected``, run.json).
3. Tables (:mod:`slipmj.experiments.tables`): the config, results.csv, pareto.csv,
   timeseries.npz and run.json are written once every chunk is done, and the manifest
   after them (:mod:`slipmj.experiments.store`): an interrupted run never leaves a
   config beside tables it did not make.
4. Products (:mod:`slipmj.experiments.products`): figures and snapshots, drawn from the
   finished results and then sealed into the manifest.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass
from pathlib import Path

from slipmj import simulation
from slipmj.core import budget
from slipmj.core.budget import Estimate
from slipmj.core.choices import Backend
from slipmj.core.groups import Group
from slipmj.errors import RunFolderError, UnavailableError
from slipmj.experiments import chunks as chunking
from slipmj.experiments import products, tables
from slipmj.experiments.chunks import Chunk, estimate_run, plan
from slipmj.experiments.folder_names import default_out_dir, other_settings
from slipmj.experiments.plan import RunPlan, with_absolute_paths
from slipmj.experiments.pool import SerialPool
from slipmj.experiments.schema import Experiment, ExperimentKind
from slipmj.experiments.schema.models import SweepMethod
from slipmj.experiments.store import (
    CONFIG,
    PARETO,
    RESULTS,
    RUN_INFO,
    TIMESERIES,
    RunFolder,
    sha256,
)

__all__ = ["RunOutcome", "default_out_dir", "estimate", "run_experiment"]

#: Rejected chunks listed by name in run.json (the count is always there).
_REJECTED_LISTED = 20


@dataclass(frozen=True)
class RunOutcome:
    out_dir: Path
    groups: list[Group]
    computed: int  # chunks computed by this invocation (rejected ones included)
    reused: int  # chunks found finished in parts/
    seconds: float
    figures: list[Path]
    rejected: int = 0  # stored chunks that did not verify, so were computed again


def estimate(exp: Experiment, *, calibrate: bool | None = None) -> Estimate:
    """What running ``exp`` from nothing costs: its grid's chunks
    (:func:`~slipmj.experiments.chunks.estimate_run`) or its search's batches.

    MuJoCo's step costs: measured on this machine (``calibrate`` True: about a second a
    model), the shipped figures (False), or (None) measured only where the shipped
    figures put the whole run past :data:`slipmj.simulation.CALIBRATE_ABOVE`."""
    return _estimate(RunPlan.of(exp), calibrate)


def _estimate(work: RunPlan, calibrate: bool | None) -> Estimate:
    exp = work.exp
    if exp.sweep.method is SweepMethod.SEARCH:
        from slipmj.experiments import search_run

        of = search_run.estimate
    else:
        of = estimate_run
    if calibrate is None and exp.backend is Backend.MUJOCO:
        rough = of(work, calibrate=False)
        if rough.seconds <= simulation.CALIBRATE_ABOVE:
            return rough
        calibrate = True
    return of(work, calibrate=calibrate)


def run_experiment(
    exp: Experiment,
    out_dir=None,
    *,
    progress=None,
    on_chunk=None,
    figures: bool = True,
    force: bool = False,
    wait: bool = False,
    pool=None,
    variant: str = "",
) -> RunOutcome:
    """Computes every missing chunk of ``exp``, then writes the tables and figures.

    Args:
      exp: the validated experiment.
      out_dir: the run folder. Default: :func:`default_out_dir` of ``exp`` and
        ``variant``, which refuses to replace a finished run of other settings
        (:mod:`slipmj.experiments.folder_names`); a folder named here is written
        whatever ran there.
      progress: optional ``progress(pairs_done, pairs_total)``, called as work advances.
      on_chunk: optional ``on_chunk(chunk, computed)`` after each chunk is stored
        (``computed`` False when it was already there). An exception from it stops
        the run; what is stored stays stored.
      figures: draw the figures (:mod:`slipmj.figures.experiment`) after the tables.
      force: run even past the limits of :func:`estimate_run`.
      wait: wait for another writer of the folder to finish instead of refusing.
      pool: where chunks are computed (:mod:`slipmj.experiments.pool`): None for this
        process, or a DaskPool. The files written do not depend on it.
      variant: what tells this run's default folder from the file's own
        (:func:`slipmj.experiments.folder_names.variant` of the ``--set`` overrides).

    Raises:
      OutputError: the folder cannot be written (before anything is computed).
      LimitError: the run is estimated past a limit (:mod:`slipmj.core.budget`).
      RunFolderError: another run is writing the folder (and ``wait`` is False), or
        the default folder holds a finished run of other settings.
    """
    t0 = time.perf_counter()
    exp = with_absolute_paths(exp)  # what config.yaml stores: it reruns from anywhere
    gl_error = products.choose_gl(exp)  # before a MuJoCo sweep imports mujoco
    out = Path(out_dir) if out_dir is not None else default_out_dir(exp, variant)
    folder = RunFolder(out)
    folder.check_writable()
    _refuse_other_settings(exp, folder, named=out_dir is not None)
    work = RunPlan.of(exp)  # the cases, controllers, gains and gripper: worked out once
    planned = _estimate(work, None)
    budget.check(planned, force=force, disk_free=folder.free_bytes())
    with folder.lock(wait=wait):
        _refuse_other_settings(exp, folder, named=out_dir is not None)  # as it is now
        if exp.sweep.method is SweepMethod.SEARCH:  # no grid: batches, parts on the pool
            from slipmj.experiments import search_run

            return RunOutcome(
                folder.path, *search_run.run_locked(work, folder, t0, progress, figures, pool)
            )
        return _run_locked(
            work, folder, t0, progress, on_chunk, figures, gl_error, pool or SerialPool(), planned
        )


def _refuse_other_settings(exp: Experiment, folder: RunFolder, *, named: bool) -> None:
    """A default folder never takes a run of other settings: the one there would be
    replaced without the user having asked (a folder they name is theirs)."""
    why = None if named else other_settings(folder, exp.to_yaml())
    if why is not None:
        raise RunFolderError(
            f"{folder.path}: holds a finished run of other settings ({why}); "
            f"pass --out {folder.path} to replace it, or another --out to keep both"
        )


def _run_locked(
    work: RunPlan,
    folder: RunFolder,
    t0: float,
    progress,
    on_chunk,
    figures: bool,
    gl_error: UnavailableError | None,
    pool,
    planned: Estimate,
) -> RunOutcome:
    exp = work.exp
    config_text = exp.to_yaml()
    same_config = folder.recorded_sha256(CONFIG) == sha256(config_text.encode("utf-8"))
    todo = plan(work)
    parts, counts = _parts(work, folder, todo, progress, on_chunk, pool)
    groups = chunking.groups(work, todo, parts)
    if exp.uncertainty is not None:  # the worst case over the set (slipmj.experiments.robust)
        from slipmj.experiments import robust_run

        groups = robust_run.add_worst_case(work, groups, folder, pool)
    # Everything below is written only now, and the manifest after the numbers: until
    # it is, readers see the previous finished run (or files that do not match it).
    vary_key = exp.vary.key if exp.vary else ""
    folder.unseal()  # a run that stops while writing leaves no manifest, never a mix
    folder.write_config(config_text)
    folder.write_table(RESULTS, tables.results_table(groups, vary_key))
    folder.write_table(PARETO, tables.pareto_table(groups, vary_key))
    written = [CONFIG, RESULTS, PARETO]
    if exp.uncertainty is not None:
        written += robust_run.write_tables(exp, folder, groups, pool)
    shown = groups
    if exp.is_ladder:  # the realism ladder's claims
        from slipmj.ladder import run_tables

        written += run_tables.write_tables(exp, folder, groups)
        # a solver check adds each rung under the tighter solver: in the tables only
        shown = run_tables.shipped(groups)
    if exp.kind is ExperimentKind.TIME_RESPONSE:
        folder.write_timeseries(tables.timeseries(groups))
        written.append(TIMESERIES)
    info = {
        "name": exp.name,
        "backend": exp.backend.value,
        "pairs": sum(c.n for c in todo),
        "chunks": len(todo),
        "computed_chunks": counts["computed"],
        "reused_chunks": counts["reused"],
        "rejected_chunks": len(counts["rejected"]),
        "rejected": counts["rejected"][:_REJECTED_LISTED],
        # what the estimate said the whole run would take from nothing (beside the
        # seconds it took: a stored chunk reused takes none)
        "estimated_seconds": float(f"{planned.seconds:.4g}"),
    }

    def finish(drawn: list[Path], snaps: list[Path]) -> float:
        seconds = time.perf_counter() - t0
        names = [p.relative_to(folder.path).as_posix() for p in (*drawn, *snaps)]
        folder.write_run_info(
            {
                **info,
                "seconds": round(seconds, 3),
                "figures": names[: len(drawn)],
                "snapshots": names[len(drawn) :],
                "finished": time.strftime("%Y-%m-%dT%H:%M:%S"),
            }
        )
        folder.write_manifest([*written, *names, RUN_INFO])
        return seconds

    finish([], [])  # the numbers are one finished run now, whatever the drawing does
    drawn = products.figures(exp, shown, folder) if figures else []
    snaps = products.snapshots(work, folder, reuse=same_config, gl_error=gl_error)
    seconds = finish(drawn, snaps) if drawn or snaps else time.perf_counter() - t0
    return RunOutcome(
        folder.path,
        groups,
        counts["computed"],
        counts["reused"],
        seconds,
        drawn,
        len(counts["rejected"]),
    )


def _parts(
    work: RunPlan, folder: RunFolder, todo: list[Chunk], progress, on_chunk, pool
) -> tuple[list[dict], dict]:
    """The part of every chunk: stored ones that verify, the others computed on ``pool``
    and stored as each finishes (an interrupted run resumes from them)."""
    kp, ki = work.gains
    total = sum(c.n for c in todo)
    done = 0
    counts: dict = {"computed": 0, "reused": 0, "rejected": []}
    parts: list = [None] * len(todo)

    def advanced(chunk: Chunk, computed: bool) -> None:
        nonlocal done
        done += chunk.n
        counts["computed" if computed else "reused"] += 1
        if progress is not None:
            progress(done, total)
        if on_chunk is not None:
            on_chunk(chunk, computed)

    for i, chunk in enumerate(todo):  # what is stored and verifies is reused
        part, why = folder.load_part(chunk.key)
        if part is not None:
            why = chunking.verify_part(work.exp, chunk, part, kp, ki)
        if why is not None:
            name = folder.part_path(chunk.key).relative_to(folder.path)
            counts["rejected"].append(f"{name}: {why}")
            warnings.warn(f"{folder.path / name}: {why}; computing it again", stacklevel=3)
        elif part is not None:
            parts[i] = part
            advanced(chunk, False)
    missing = [i for i, part in enumerate(parts) if part is None]
    tasks = [
        (
            work,
            todo[i],
            _progress_within(pool, progress, done, todo, missing, k, total),
            pool.nthread,
        )
        for k, i in enumerate(missing)
    ]
    for j, part in pool.run(chunking.compute, tasks):
        chunk = todo[missing[j]]
        folder.save_part(chunk.key, part)  # stored at once: an interrupted run resumes
        parts[missing[j]] = part
        advanced(chunk, True)
    return parts, counts


def _progress_within(pool, progress, done: int, todo, missing, k: int, total: int):
    """A chunk's own progress callback, in this process only (a cluster's tasks report
    when they finish): the ``k``-th chunk to compute starts after ``done`` pairs and the
    chunks computed before it."""
    if progress is None or not isinstance(pool, SerialPool):
        return None
    start = done + sum(todo[i].n for i in missing[:k])
    n = todo[missing[k]].n
    return lambda fraction: progress(start + fraction * n, total)
