"""Runs an experiment into a run folder, resumably (what ``slipmj run`` does).

The files of a run folder are :mod:`slipmj.experiments.store`'s business.

Work is split into chunks: one per (variation, controller) and at most ``chunk_size``
gain pairs each. A chunk is written atomically once it is finished, so an interrupted
run started again skips every finished chunk and recomputes only the rest. Changing
any input of a chunk (plant, gains, duration, backend, method, dt) changes its hash.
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
from slipmj.core.choices import Backend
from slipmj.core.controllers import ControllerKind
from slipmj.core.pareto import pareto_front
from slipmj.core.results import RunResult
from slipmj.errors import UnavailableError
from slipmj.experiments.schema import Case, Experiment, ExperimentKind
from slipmj.experiments.store import RunFolder

#: Bumped when the content of a part file changes meaning.
PART_FORMAT = 1
_METRICS = ("kp", "ki", "mnf", "tsd", "stop_time", "finite_slip", "diverged")
_SERIES = ("t", "velocity", "slip", "normal_force")


# -- chunks ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Chunk:
    """Gain pairs ``[start, stop)`` of one case and controller; ``key`` names its part file."""

    case: Case
    controller: ControllerKind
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
    for case in exp.cases():
        for controller in exp.controllers:
            for start in range(0, kp.size, exp.chunk_size):
                stop = min(start + exp.chunk_size, kp.size)
                ident = {
                    "format": PART_FORMAT,
                    "backend": exp.backend.value,
                    "controller": controller.value,
                    "plant": dataclasses.asdict(case.plant),
                    "duration": exp.duration,
                    "method": exp.method.value if exp.backend is Backend.ONE_D else None,
                    "dt": exp.dt,
                    "record": record,
                    "kp": kp[start:stop].tolist(),
                    "ki": ki[start:stop].tolist(),
                }
                key = hashlib.sha256(json.dumps(ident, sort_keys=True).encode()).hexdigest()[:20]
                chunks.append(Chunk(case, controller, start, stop, key))
    return chunks


def _compute(exp: Experiment, chunk: Chunk, progress=None) -> dict:
    kp, ki = exp.gains()
    result = simulation.simulate(
        exp.backend, chunk.controller, kp[chunk.start:chunk.stop], ki[chunk.start:chunk.stop],
        chunk.case.plant, exp.duration,
        record=exp.kind is ExperimentKind.TIME_RESPONSE, method=exp.method, dt=exp.dt,
        progress=progress,
    )
    arrays = {k: np.asarray(getattr(result, k)) for k in _METRICS}
    arrays["method"] = np.array(result.method)
    for k in _SERIES:
        if getattr(result, k) is not None:
            arrays[k] = np.asarray(getattr(result, k))
    for k, v in result.extras.items():
        v = np.asarray(v)
        if v.shape[:1] == (result.n,) and v.ndim == 1 and v.dtype.kind in "fib":
            arrays[f"extra_{k}"] = v
    return arrays


# -- results --------------------------------------------------------------------------


@dataclass(frozen=True)
class Group:
    """All results of one (case, controller): ``result`` over the whole gain grid and
    ``front``, the indices of its Pareto-optimal pairs ordered by MNF."""

    case: Case
    controller: ControllerKind
    result: RunResult
    front: np.ndarray

    @property
    def label(self) -> str:
        return self.case.label


@dataclass(frozen=True)
class RunOutcome:
    out_dir: Path
    groups: list
    computed: int  # chunks computed by this invocation
    reused: int  # chunks found finished in parts/
    seconds: float
    figures: list


def _group(exp: Experiment, case: Case, controller, parts: list[dict]) -> Group:
    cat = {k: np.concatenate([p[k] for p in parts]) for k in _METRICS}
    extras = {}
    for k in parts[0]:
        if k.startswith("extra_") and all(k in p for p in parts):
            extras[k[len("extra_"):]] = np.concatenate([p[k] for p in parts])
    series = {}
    if all("t" in p for p in parts):
        series["t"] = parts[0]["t"]
        for k in ("velocity", "slip", "normal_force"):
            series[k] = np.concatenate([p[k] for p in parts])
    methods = sorted({str(p["method"]) for p in parts})
    result = RunResult(
        controller=controller, kp=cat["kp"], ki=cat["ki"], mnf=cat["mnf"], tsd=cat["tsd"],
        stop_time=cat["stop_time"], finite_slip=cat["finite_slip"].astype(bool),
        diverged=cat["diverged"].astype(bool), method="+".join(methods),
        duration=exp.duration, extras=extras, **series,
    )
    front = pareto_front(np.column_stack([result.mnf, result.tsd]))
    return Group(case, controller, result, front)


def _number(x) -> str:
    x = float(x)
    return repr(x) if np.isfinite(x) else ("nan" if np.isnan(x) else repr(x))


def results_table(exp: Experiment, groups) -> str:
    """results.csv: one row per (variation, controller, gain pair)."""
    extras = sorted({k for g in groups for k in g.result.extras})
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(["case", "label", "vary_key", "vary_value", "controller", "kp", "ki", "mnf", "tsd",
                "stop_time", "stopped", "finite_slip", "diverged", "pareto", *extras])
    vary_key = exp.vary.key if exp.vary else ""
    for g in groups:
        r = g.result
        on_front = np.zeros(r.n, bool)
        on_front[g.front] = True
        value = "" if g.case.value is None else _number(g.case.value)
        for i in range(r.n):
            w.writerow([g.case.index, g.label, vary_key, value, g.controller.value,
                        _number(r.kp[i]), _number(r.ki[i]), _number(r.mnf[i]), _number(r.tsd[i]),
                        _number(r.stop_time[i]), int(r.stopped[i]), int(r.finite_slip[i]),
                        int(r.diverged[i]), int(on_front[i]),
                        *(_number(r.extras[k][i]) if k in r.extras else "" for k in extras)])
    return out.getvalue()


def pareto_table(exp: Experiment, groups) -> str:
    """pareto.csv: the Pareto-optimal rows of each group, by increasing MNF."""
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(["case", "label", "vary_key", "vary_value", "controller", "rank", "kp", "ki",
                "mnf", "tsd", "stop_time"])
    vary_key = exp.vary.key if exp.vary else ""
    for g in groups:
        r = g.result
        value = "" if g.case.value is None else _number(g.case.value)
        for rank, i in enumerate(g.front):
            w.writerow([g.case.index, g.label, vary_key, value, g.controller.value, rank,
                        _number(r.kp[i]), _number(r.ki[i]), _number(r.mnf[i]), _number(r.tsd[i]),
                        _number(r.stop_time[i])])
    return out.getvalue()


def default_out_dir(exp: Experiment) -> Path:
    return Path("runs") / f"{exp.name}_{exp.backend.value}"


def run_experiment(exp: Experiment, out_dir=None, *, progress=None, on_chunk=None,
                   figures: bool = True) -> RunOutcome:
    """Computes every missing chunk of ``exp``, then writes the tables and figures.

    Args:
      exp: the validated experiment.
      out_dir: the run folder (default :func:`default_out_dir`).
      progress: optional ``progress(pairs_done, pairs_total)``, called as work advances.
      on_chunk: optional ``on_chunk(chunk, computed)`` after each chunk is stored
        (``computed`` False when it was already there). An exception from it stops
        the run; what is stored stays stored.
      figures: draw the figures (experiment_plots) after the tables.
    """
    t0 = time.perf_counter()
    gl_error = _choose_gl(exp)  # before a MuJoCo sweep imports mujoco (see _choose_gl)
    out = Path(out_dir) if out_dir is not None else default_out_dir(exp)
    folder = RunFolder(out)
    folder.write_config(exp.to_yaml())
    chunks = plan(exp)
    total = sum(c.n for c in chunks)
    done = 0
    computed = reused = 0
    loaded: dict[tuple, list] = {}
    for chunk in chunks:
        part = folder.load_part(chunk.key)
        fresh = part is None
        if fresh:
            def within(fraction, _base=done, _n=chunk.n):
                if progress is not None:
                    progress(_base + fraction * _n, total)

            part = _compute(exp, chunk, within)
            folder.save_part(chunk.key, part)
            computed += 1
        else:
            reused += 1
        done += chunk.n
        if progress is not None:
            progress(done, total)
        loaded.setdefault((chunk.case.index, chunk.controller), []).append(part)
        if on_chunk is not None:
            on_chunk(chunk, fresh)
    groups = [_group(exp, case, ctrl, loaded[(case.index, ctrl)])
              for case in exp.cases() for ctrl in exp.controllers]
    folder.write_table("results.csv", results_table(exp, groups))
    folder.write_table("pareto.csv", pareto_table(exp, groups))
    if exp.kind is ExperimentKind.TIME_RESPONSE:
        arrays = {}
        for g in groups:
            tag = f"{g.case.index}_{g.controller.value}"
            for k in _SERIES:
                arrays[f"{k}_{tag}"] = getattr(g.result, k)
            arrays[f"kp_{tag}"], arrays[f"ki_{tag}"] = g.result.kp, g.result.ki
        folder.write_timeseries(arrays)
    drawn = []
    if figures:
        from slipmj.figures import experiment as figures_of

        drawn = figures_of.draw(exp, groups, folder.figures_dir)
    snapshots = _snapshots(exp, folder, gl_error) if exp.snapshots is not None else []
    seconds = time.perf_counter() - t0
    info = {"name": exp.name, "backend": exp.backend.value, "pairs": total,
            "chunks": len(chunks), "computed_chunks": computed, "reused_chunks": reused,
            "seconds": round(seconds, 3), "figures": [str(p.relative_to(out)) for p in drawn],
            "snapshots": [str(p.relative_to(out)) for p in snapshots],
            "finished": time.strftime("%Y-%m-%dT%H:%M:%S")}
    folder.write_run_info(info)
    return RunOutcome(out, groups, computed, reused, seconds, drawn)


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


def _snapshots(exp: Experiment, folder: RunFolder, gl_error=None) -> list[Path]:
    """Renders the MuJoCo grasp of every (case, controller, gain pair) into snapshots/.

    Pictures are always of the MuJoCo model, whatever the experiment's backend. A gain
    pair whose pictures are all there already is not rendered again.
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
                tag = f"{case.label + '_' if case.label else ''}{ctrl.value}_kp{kp:g}_ki{ki:g}_"
                tag = re.sub(r"[^A-Za-z0-9_.+-]+", "-", tag)  # a safe file name
                done = sorted(snap_dir.glob(f"{tag}*.png"))
                if done:
                    written.extend(done)
                    continue
                result = render.render_run(
                    ctrl, kp, ki, case.plant, exp.duration, snap_dir, prefix=tag,
                    cameras=exp.snapshots.cameras or None, width=exp.snapshots.width,
                    height=exp.snapshots.height, beside=beside)
                written.extend(result.snapshots)
    return written
