"""Runs an experiment into a run folder, resumably (what ``slipmj run`` does).

The files of a run folder are :mod:`slipmj.experiments.store`'s business.

Before anything is computed, the run folder is checked for writing, the whole run is
estimated (:func:`estimate_run`: time, memory, disk) and refused past a limit unless
``force``, and the folder's writer lock is taken (a second writer refuses, or waits).

Work is split into chunks: one per (variation, controller) and at most ``chunk_size``
gain pairs each. A chunk is written atomically once it is finished, so an interrupted
run started again skips every finished chunk and recomputes only the rest. Changing
any input of a chunk (plant, gains, duration, backend, method, dt) changes its hash.
A stored chunk is reused only if it verifies (:func:`verify_part`: its stored hash,
its gains, its shapes, no NaN outside diverged runs); one that does not is computed
again, and the count is reported (``RunOutcome.rejected``, run.json).

The config, tables, figures and run.json are written when all chunks are done, and the
manifest last (:mod:`slipmj.experiments.store`): an interrupted run never leaves a
config beside tables it did not make.
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import io
import json
import re
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from slipmj import simulation
from slipmj.core import budget
from slipmj.core.budget import FLOAT, Estimate
from slipmj.core.choices import Backend
from slipmj.core.controllers import Controller
from slipmj.core.pareto import pareto_front
from slipmj.core.results import RECORD_DT, RunResult
from slipmj.errors import UnavailableError
from slipmj.experiments.pool import SerialPool
from slipmj.experiments.schema import Case, Experiment, ExperimentKind
from slipmj.experiments.store import (
    CONFIG,
    PARETO,
    RESULTS,
    RUN_INFO,
    TIMESERIES,
    RunFolder,
    sha256,
)

#: Bumped when the content of a part file changes meaning (2: it stores its own key; 3:
#: MuJoCo's TSD is the trapezoid of its velocity samples and runs end when done; 4: it is
#: RunResult.to_arrays, every extra and the controller included).
PART_FORMAT = 4
#: Memory per simulation of a run beyond its chunks' own: the gain grid, the metrics
#: of every group, the CSV text and the figures' points (bytes, generous).
_MEMORY_PER_SIMULATION = 800
#: Disk per simulation: its results.csv row, at most one pareto.csv row, its part.
_DISK_PER_SIMULATION = 300
#: Rejected chunks listed by name in run.json (the count is always there).
_REJECTED_LISTED = 20
_METRICS, _SERIES = RunResult.METRICS, RunResult.SERIES


# -- chunks ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Chunk:
    """Gain pairs ``[start, stop)`` of one case and controller; ``key`` names its part file."""

    case: Case
    controller: Controller
    start: int
    stop: int
    key: str

    @property
    def n(self) -> int:
        return self.stop - self.start


def plan(exp: Experiment) -> list[Chunk]:
    """The chunks of ``exp`` in the order they are computed."""
    kp, ki = exp.gains()
    record = exp.kind is ExperimentKind.TIME_RESPONSE
    chunks = []
    # A user's controller is identified by its name, params and source (an edit recomputes).
    identity = {c: c.name if c.builtin else c.fingerprint() for c in exp.controllers}
    # A MuJoCo result belongs to its model files and its step (the scene's when dt is None).
    model = None
    if exp.backend is Backend.MUJOCO:
        model = {"files": simulation.mujoco_model_digest(),
                 "timestep": exp.dt or simulation.mujoco_timestep()}
    for case in exp.cases():
        for controller in exp.controllers:
            for start in range(0, kp.size, exp.chunk_size):
                stop = min(start + exp.chunk_size, kp.size)
                ident = {
                    "format": PART_FORMAT,
                    "backend": exp.backend.value,
                    "controller": identity[controller],
                    "plant": dataclasses.asdict(case.plant),
                    "duration": exp.duration,
                    "method": exp.method.value if exp.backend is Backend.ONE_D else None,
                    "dt": exp.dt,
                    "model": model,
                    "record": record,
                    "kp": kp[start:stop].tolist(),
                    "ki": ki[start:stop].tolist(),
                }
                key = hashlib.sha256(json.dumps(ident, sort_keys=True).encode()).hexdigest()[:20]
                chunks.append(Chunk(case, controller, start, stop, key))
    return chunks


def estimate_run(exp: Experiment) -> Estimate:
    """Time, peak memory and disk of running ``exp`` from nothing (no grid is made).

    Chunks run one after the other, so the peak is that of the largest chunk plus what
    the run holds for the tables (:data:`_MEMORY_PER_SIMULATION`).
    """
    pairs, record = exp.n_pairs, exp.kind is ExperimentKind.TIME_RESPONSE
    sizes = [(pairs // exp.chunk_size, exp.chunk_size), (1, pairs % exp.chunk_size)]
    ki = np.asarray(exp.ki.values)
    cases = exp.cases()
    total = pairs * len(cases) * len(exp.controllers)
    est = Estimate("")
    for case in cases:
        for controller in exp.controllers:  # a user's class runs on another solver
            for count, n in sizes:
                if count and n:
                    one = simulation.estimate(exp.backend, n, case.plant, exp.duration,
                                              record=record, method=exp.method, dt=exp.dt, ki=ki,
                                              controller=controller)
                    first = est.what or one.what
                    est = est.then(Estimate(first, count * one.seconds, one.memory_bytes,
                                            count * one.disk_bytes), first)
    disk = _DISK_PER_SIMULATION * total
    if record:  # the series, in the parts and in timeseries.npz
        disk += 2 * 3 * FLOAT * total * (int(exp.duration / RECORD_DT) + 1)
    grid = f"{len(exp.kp.values)} x {len(exp.ki.values)} gain pairs"
    if len(cases) > 1:
        grid += f" x {len(cases)} variations"
    if len(exp.controllers) > 1:
        grid += f" x {len(exp.controllers)} controllers"
    what = f"{exp.source}: {grid} = {total:,} simulations, in chunks of {est.what},"
    return Estimate(what, est.seconds, est.memory_bytes + _MEMORY_PER_SIMULATION * total,
                    est.disk_bytes + disk)


def verify_part(exp: Experiment, chunk: Chunk, part: dict, kp, ki) -> str | None:
    """Why the stored ``part`` cannot be ``chunk``'s result, or None if it can.

    ``kp``, ``ki``: the whole gain grid of ``exp``. Its stored key was checked on load.
    """
    n = chunk.n
    try:
        stored = RunResult.from_arrays(part)
    except (KeyError, ValueError, TypeError) as err:
        return f"incomplete or damaged ({type(err).__name__}: {err})"
    if stored.controller != chunk.controller or stored.duration != exp.duration:
        return "holds another controller's or duration's results"
    for k in _METRICS:
        a = part[k]
        if a.shape != (n,) or a.dtype.kind not in "fiub":
            return f"holds {a.shape} {a.dtype} values of {k}, expected {n} numbers"
    if not (np.array_equal(part["kp"], kp[chunk.start:chunk.stop])
            and np.array_equal(part["ki"], ki[chunk.start:chunk.stop])):
        return "its gains are not the chunk's"
    diverged = part["diverged"].astype(bool)
    for k in ("mnf", "tsd"):
        if np.any(~np.isfinite(part[k]) & ~diverged):
            return f"holds NaN or infinite {k} for runs that did not diverge"
    if exp.kind is ExperimentKind.TIME_RESPONSE:
        if "t" not in part or part["t"].ndim != 1:
            return "incomplete (no recorded times)"
        for k in _SERIES[1:]:
            if k not in part or part[k].shape != (n, part["t"].size):
                return f"incomplete (no recorded {k} of shape ({n}, {part['t'].size}))"
    return None


def _compute(exp: Experiment, chunk: Chunk, progress=None, nthread: int | None = None) -> dict:
    """The arrays of one chunk (what its part file holds: :meth:`RunResult.to_arrays`);
    runs on a pool's worker too."""
    kp, ki = exp.gains()
    result = simulation.simulate(
        exp.backend, chunk.controller, kp[chunk.start:chunk.stop], ki[chunk.start:chunk.stop],
        chunk.case.plant, exp.duration,
        record=exp.kind is ExperimentKind.TIME_RESPONSE, method=exp.method, dt=exp.dt,
        progress=progress, force=True,  # the whole run was checked by estimate_run
        nthread=nthread,
    )
    return result.to_arrays()


# -- results --------------------------------------------------------------------------


@dataclass(frozen=True)
class Group:
    """All results of one (case, controller): ``result`` over the whole gain grid and
    ``front``, the indices of its Pareto-optimal pairs ordered by MNF."""

    case: Case
    controller: Controller
    result: RunResult
    front: np.ndarray

    @property
    def label(self) -> str:
        return self.case.label


@dataclass(frozen=True)
class RunOutcome:
    out_dir: Path
    groups: list
    computed: int  # chunks computed by this invocation (rejected ones included)
    reused: int  # chunks found finished in parts/
    seconds: float
    figures: list
    rejected: int = 0  # stored chunks that did not verify, so were computed again


def _group(exp: Experiment, case: Case, controller, parts: list[dict]) -> Group:
    result = RunResult.concat([RunResult.from_arrays(p) for p in parts])
    front = pareto_front(np.column_stack([result.mnf, result.tsd]))
    return Group(case, controller, result, front)


def _number(x) -> str:
    if isinstance(x, str):  # a varied choice field (plant.friction: stribeck)
        return x
    if isinstance(x, (bool, np.bool_, np.integer)):  # flags and indices (stops_all, ...)
        return str(int(x))
    x = float(x)
    return repr(x) if np.isfinite(x) else ("nan" if np.isnan(x) else repr(x))


def column_texts(values) -> list[str]:
    """Every value of a column as :func:`_number` writes it, the column at once (the
    per-cell calls dominated a robust run's time)."""
    a = np.asarray(values)
    if a.dtype.kind in "biu":
        return [str(v) for v in a.astype(np.int64).tolist()]
    if a.dtype.kind == "f":  # repr of a Python float: 'nan', 'inf', '-inf' as _number
        return [repr(v) for v in a.tolist()]
    return [_number(v) for v in a.tolist()]


def results_table(exp: Experiment, groups) -> str:
    """results.csv: one row per (variation, controller, gain pair), with a column for
    each numeric per-simulation extra."""
    columns = [{k: v for k, v in g.result.per_simulation_extras().items()
                if v.dtype.kind in "fiub"} for g in groups]
    extras = sorted({k for c in columns for k in c})
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(["case", "label", "vary_key", "vary_value", "controller", "kp", "ki", "mnf", "tsd",
                "stop_time", "stopped", "finite_slip", "diverged", "pareto", *extras])
    vary_key = exp.vary.key if exp.vary else ""
    for g, extra in zip(groups, columns):
        r, n = g.result, g.result.n
        on_front = np.zeros(n, bool)
        on_front[g.front] = True
        value = "" if g.case.value is None else _number(g.case.value)
        fixed = [[str(g.case.index)] * n, [g.label] * n, [vary_key] * n, [value] * n,
                 [g.controller.name] * n]
        cols = [column_texts(a) for a in (r.kp, r.ki, r.mnf, r.tsd, r.stop_time, r.stopped,
                                    r.finite_slip, r.diverged, on_front)]
        more = [column_texts(extra[k]) if k in extra else [""] * n for k in extras]
        w.writerows(zip(*fixed, *cols, *more))
    return out.getvalue()


def pareto_table(exp: Experiment, groups) -> str:
    """pareto.csv: the Pareto-optimal rows of each group, by increasing MNF."""
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(["case", "label", "vary_key", "vary_value", "controller", "rank", "kp", "ki",
                "mnf", "tsd", "stop_time"])
    vary_key = exp.vary.key if exp.vary else ""
    for g in groups:
        r, f = g.result, g.front
        value = "" if g.case.value is None else _number(g.case.value)
        n = f.size
        fixed = [[str(g.case.index)] * n, [g.label] * n, [vary_key] * n, [value] * n,
                 [g.controller.name] * n, [str(k) for k in range(n)]]
        cols = [column_texts(np.asarray(a)[f]) for a in (r.kp, r.ki, r.mnf, r.tsd, r.stop_time)]
        w.writerows(zip(*fixed, *cols))
    return out.getvalue()


def default_out_dir(exp: Experiment) -> Path:
    return Path("runs") / f"{exp.name}_{exp.backend.value}"


def run_experiment(exp: Experiment, out_dir=None, *, progress=None, on_chunk=None,
                   figures: bool = True, force: bool = False, wait: bool = False,
                   pool=None) -> RunOutcome:
    """Computes every missing chunk of ``exp``, then writes the tables and figures.

    Args:
      exp: the validated experiment.
      out_dir: the run folder (default :func:`default_out_dir`).
      progress: optional ``progress(pairs_done, pairs_total)``, called as work advances.
      on_chunk: optional ``on_chunk(chunk, computed)`` after each chunk is stored
        (``computed`` False when it was already there). An exception from it stops
        the run; what is stored stays stored.
      figures: draw the figures (experiment_plots) after the tables.
      force: run even past the limits of :func:`estimate_run`.
      wait: wait for another writer of the folder to finish instead of refusing.
      pool: where chunks are computed (:mod:`slipmj.experiments.pool`): None for this
        process, or a DaskPool. The files written do not depend on it.

    Raises:
      OutputError: the folder cannot be written (before anything is computed).
      LimitError: the run is estimated past a limit (:mod:`slipmj.core.budget`).
      RunFolderError: another run is writing the folder (and ``wait`` is False).
    """
    t0 = time.perf_counter()
    gl_error = _choose_gl(exp)  # before a MuJoCo sweep imports mujoco (see _choose_gl)
    out = Path(out_dir) if out_dir is not None else default_out_dir(exp)
    folder = RunFolder(out)
    folder.check_writable()
    budget.check(estimate_run(exp), force=force, disk_free=folder.free_bytes())
    with folder.lock(wait=wait):
        return _run_locked(exp, folder, t0, progress, on_chunk, figures, gl_error,
                           pool or SerialPool())


def _run_locked(exp: Experiment, folder: RunFolder, t0: float, progress, on_chunk,
                figures: bool, gl_error: UnavailableError | None, pool) -> RunOutcome:
    out = folder.path
    config_text = exp.to_yaml()
    same_config = folder.recorded_sha256(CONFIG) == sha256(config_text.encode("utf-8"))
    chunks = plan(exp)
    kp, ki = exp.gains()
    total = sum(c.n for c in chunks)
    done = 0
    computed = reused = 0
    rejected: list[str] = []
    parts: list = [None] * len(chunks)
    for i, chunk in enumerate(chunks):  # what is stored and verifies is reused
        part, why = folder.load_part(chunk.key)
        if part is not None:
            why = verify_part(exp, chunk, part, kp, ki)
        if why is not None:
            name = folder.part_path(chunk.key).relative_to(out)
            rejected.append(f"{name}: {why}")
            warnings.warn(f"{out / name}: {why}; computing it again", stacklevel=2)
        if part is not None and why is None:
            parts[i] = part
            reused += 1
            done += chunk.n
            if progress is not None:
                progress(done, total)
            if on_chunk is not None:
                on_chunk(chunk, False)
    todo = [i for i, part in enumerate(parts) if part is None]
    tasks = [(exp, chunks[i], _progress_within(pool, progress, done, chunks, todo, k, total),
              pool.nthread) for k, i in enumerate(todo)]
    for j, part in pool.run(_compute, tasks):
        chunk = chunks[todo[j]]
        folder.save_part(chunk.key, part)  # stored at once: an interrupted run resumes
        parts[todo[j]] = part
        computed += 1
        done += chunk.n
        if progress is not None:
            progress(done, total)
        if on_chunk is not None:
            on_chunk(chunk, True)
    loaded: dict[tuple, list] = {}
    for chunk, part in zip(chunks, parts):  # plan order, whatever order they finished in
        loaded.setdefault((chunk.case.index, chunk.controller), []).append(part)
    groups = [_group(exp, case, ctrl, loaded[(case.index, ctrl)])
              for case in exp.cases() for ctrl in exp.controllers]
    # Everything below is written only now, and the manifest last: until it is, readers
    # see the previous finished run (or files that do not match it, and say so).
    folder.write_config(config_text)
    robust_tables, robust_figures = [], []
    if exp.uncertainty is not None:  # the worst case over the set (slipmj.core.robust)
        from slipmj.experiments import robust_run

        groups, robust_tables, robust_figures = robust_run.write(exp, folder, groups,
                                                                 figures=figures)
    folder.write_table(RESULTS, results_table(exp, groups))
    folder.write_table(PARETO, pareto_table(exp, groups))
    written = [CONFIG, RESULTS, PARETO, *robust_tables]
    if exp.kind is ExperimentKind.TIME_RESPONSE:
        arrays = {}
        for g in groups:
            tag = f"{g.case.index}_{g.controller.name}"
            stored = g.result.to_arrays()
            arrays.update({f"{k}_{tag}": stored[k] for k in ("kp", "ki", *_SERIES)})
        folder.write_timeseries(arrays)
        written.append(TIMESERIES)
    drawn = []
    if figures:
        from slipmj.figures import experiment as figures_of

        drawn = figures_of.draw(exp, groups, folder.figures_dir) + robust_figures
    snapshots = (_snapshots(exp, folder, reuse=same_config, gl_error=gl_error)
                 if exp.snapshots is not None else [])
    seconds = time.perf_counter() - t0
    pictures = [str(p.relative_to(out).as_posix()) for p in (*drawn, *snapshots)]
    info = {"name": exp.name, "backend": exp.backend.value, "pairs": total,
            "chunks": len(chunks), "computed_chunks": computed, "reused_chunks": reused,
            "rejected_chunks": len(rejected), "rejected": rejected[:_REJECTED_LISTED],
            "seconds": round(seconds, 3), "figures": pictures[:len(drawn)],
            "snapshots": pictures[len(drawn):],
            "finished": time.strftime("%Y-%m-%dT%H:%M:%S")}
    folder.write_run_info(info)
    folder.write_manifest([*written, *pictures, RUN_INFO])
    return RunOutcome(out, groups, computed, reused, seconds, drawn, len(rejected))


def _progress_within(pool, progress, done: int, chunks, todo, k: int, total: int):
    """A chunk's own progress callback, in this process only (a cluster's tasks report
    when they finish): the ``k``-th chunk to compute starts after ``done`` pairs and the
    chunks computed before it."""
    if progress is None or not isinstance(pool, SerialPool):
        return None
    start = done + sum(chunks[i].n for i in todo[:k])
    n = chunks[todo[k]].n
    return lambda fraction: progress(start + fraction * n, total)


def _choose_gl(exp: Experiment) -> UnavailableError | None:
    """Chooses MuJoCo's GL library if ``exp`` asks for snapshots; the error if none works.

    MuJoCo reads ``MUJOCO_GL`` once, when it is imported, and a MuJoCo sweep imports it:
    choosing after the sweep would be too late (the user would have to set MUJOCO_GL).
    """
    if exp.snapshots is None:
        return None
    from slipmj.gripper.gl import select_gl_library

    try:
        select_gl_library()
    except UnavailableError as err:
        return err
    return None


def _snapshots(exp: Experiment, folder: RunFolder, *, reuse: bool,
               gl_error: UnavailableError | None = None) -> list[Path]:
    """Renders the MuJoCo grasp of every (case, controller, gain pair) into snapshots/.

    Pictures are always of the MuJoCo model, whatever the experiment's backend. With
    ``reuse`` (the folder's last finished run had this very config), a gain pair whose
    pictures are there already is not rendered again; otherwise they show another run.
    ``gl_error``: why no GL library works (:func:`_choose_gl`), then there are none.
    """
    if gl_error is not None:
        warnings.warn(f"no snapshots: {gl_error}", stacklevel=2)
        return []
    from slipmj.gripper import render

    beside = None
    if exp.snapshots.series:
        from slipmj.figures.grasp import frame_beside_series as beside

    snap_dir = folder.snapshots_dir
    written = []
    kp_all, ki_all = exp.gains()
    for case in exp.cases():
        for ctrl in exp.controllers:
            for kp, ki in zip(kp_all, ki_all):
                tag = f"{case.label + '_' if case.label else ''}{ctrl.name}_kp{kp:g}_ki{ki:g}_"
                tag = re.sub(r"[^A-Za-z0-9_.+-]+", "-", tag)  # a safe file name
                done = sorted(snap_dir.glob(f"{tag}*.png")) if reuse else []
                if done:
                    written.extend(done)
                    continue
                result = render.render_run(
                    ctrl, kp, ki, case.plant, exp.duration, snap_dir, prefix=tag,
                    cameras=exp.snapshots.cameras or None, width=exp.snapshots.width,
                    height=exp.snapshots.height, beside=beside)
                written.extend(result.snapshots)
    return written
