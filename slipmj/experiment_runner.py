"""``slipmj run``: runs an experiment file into a run folder, resumably.

A run folder (default ``runs/<name>_<backend>``) holds::

    config.yaml     the resolved experiment (re-runnable: ``slipmj run config.yaml``)
    results.csv     one row per (variation, controller, gain pair): kp, ki, mnf, tsd, ...
    pareto.csv      the rows of results.csv on their group's Pareto front, by MNF
    timeseries.npz  recorded v, slip, f_n (time_response experiments only)
    figures/*.png   the figures (slipmj.experiment_plots)
    run.json        what this invocation computed and reused, and how long it took
    parts/*.npz     finished chunks, named by a hash of everything that determines them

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
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from slipmj import backends
from slipmj.atomic import atomic_write
from slipmj.controllers import ControllerKind
from slipmj.experiment_config import Case, ConfigError, Experiment, ExperimentKind
from slipmj.pareto import pareto_front
from slipmj.results import RunResult

#: Bumped when the content of a part file changes meaning.
PART_FORMAT = 1
_METRICS = ("kp", "ki", "mnf", "tsd", "stop_time", "finite_slip", "diverged")
_SERIES = ("t", "velocity", "slip", "normal_force")


# -- atomic files ---------------------------------------------------------------------


def _save_npz(path, arrays: dict) -> None:
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    atomic_write(path, buf.getvalue())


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
                    "method": exp.method.value if exp.backend is backends.Backend.ONE_D else None,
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
    try:
        result = backends.simulate(
            exp.backend, chunk.controller, kp[chunk.start:chunk.stop], ki[chunk.start:chunk.stop],
            chunk.case.plant, exp.duration,
            record=exp.kind is ExperimentKind.TIME_RESPONSE, method=exp.method, dt=exp.dt,
            progress=progress,
        )
    except ImportError as err:  # "from slipmj import mujoco_sim" before that module exists
        missing = getattr(err, "name", None) or ""
        if missing.startswith("slipmj") and ("mujoco_sim" in str(err) or missing != "slipmj"):
            raise ConfigError(exp.source, "backend",
                              f"the {exp.backend.value} backend is not available here "
                              f"({err})") from None
        raise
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


def _load_part(path: Path) -> dict | None:
    try:
        with np.load(path, allow_pickle=False) as data:
            return {k: data[k] for k in data.files}
    except (OSError, ValueError, EOFError):
        return None  # missing or damaged: compute it again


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


def read_table(path) -> list[dict]:
    """Rows of a results.csv or pareto.csv, numbers as floats (case and rank as ints)."""
    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    text = {"label", "vary_key", "controller"}
    out = []
    for row in rows:
        parsed = {}
        for k, v in row.items():
            if k in text:
                parsed[k] = v
            elif k in ("case", "rank", "stopped", "finite_slip", "diverged", "pareto"):
                parsed[k] = int(v)
            else:
                parsed[k] = float(v) if v != "" else None
        out.append(parsed)
    return out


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
    out = Path(out_dir) if out_dir is not None else default_out_dir(exp)
    parts_dir = out / "parts"
    parts_dir.mkdir(parents=True, exist_ok=True)
    atomic_write(out / "config.yaml", exp.to_yaml())
    chunks = plan(exp)
    total = sum(c.n for c in chunks)
    done = 0
    computed = reused = 0
    loaded: dict[tuple, list] = {}
    for chunk in chunks:
        path = parts_dir / f"{chunk.key}.npz"
        part = _load_part(path) if path.exists() else None
        fresh = part is None
        if fresh:
            def within(fraction, _base=done, _n=chunk.n):
                if progress is not None:
                    progress(_base + fraction * _n, total)

            part = _compute(exp, chunk, within)
            _save_npz(path, part)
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
    atomic_write(out / "results.csv", results_table(exp, groups))
    atomic_write(out / "pareto.csv", pareto_table(exp, groups))
    if exp.kind is ExperimentKind.TIME_RESPONSE:
        arrays = {}
        for g in groups:
            tag = f"{g.case.index}_{g.controller.value}"
            for k in _SERIES:
                arrays[f"{k}_{tag}"] = getattr(g.result, k)
            arrays[f"kp_{tag}"], arrays[f"ki_{tag}"] = g.result.kp, g.result.ki
        _save_npz(out / "timeseries.npz", arrays)
    drawn = []
    if figures:
        from slipmj import experiment_plots

        drawn = experiment_plots.draw(exp, groups, out / "figures")
    snapshots = _snapshots(exp, out) if exp.snapshots is not None else []
    seconds = time.perf_counter() - t0
    info = {"name": exp.name, "backend": exp.backend.value, "pairs": total,
            "chunks": len(chunks), "computed_chunks": computed, "reused_chunks": reused,
            "seconds": round(seconds, 3), "figures": [str(p.relative_to(out)) for p in drawn],
            "snapshots": [str(p.relative_to(out)) for p in snapshots],
            "finished": time.strftime("%Y-%m-%dT%H:%M:%S")}
    atomic_write(out / "run.json", json.dumps(info, indent=2) + "\n")
    return RunOutcome(out, groups, computed, reused, seconds, drawn)


def _snapshots(exp: Experiment, out: Path) -> list[Path]:
    """Renders the MuJoCo grasp of every (case, controller, gain pair) into snapshots/.

    Pictures are always of the MuJoCo model, whatever the experiment's backend. A gain
    pair whose pictures are all there already is not rendered again.
    """
    from slipmj.gl import GLUnavailable, select_backend

    try:
        select_backend()
    except GLUnavailable as err:
        print(f"slipmj run: warning: no snapshots: {err}", file=sys.stderr)
        return []
    from slipmj import render

    folder = out / "snapshots"
    written = []
    kp_all, ki_all = exp.gains()
    for case in exp.cases():
        for ctrl in exp.controllers:
            for kp, ki in zip(kp_all, ki_all):
                tag = f"{case.label + '_' if case.label else ''}{ctrl.value}_kp{kp:g}_ki{ki:g}_"
                tag = re.sub(r"[^A-Za-z0-9_.+-]+", "-", tag)  # a safe file name
                done = sorted(folder.glob(f"{tag}*.png"))
                if done:
                    written.extend(done)
                    continue
                result = render.render_run(
                    ctrl, kp, ki, case.plant, exp.duration, folder, prefix=tag,
                    cameras=exp.snapshots.cameras or None, width=exp.snapshots.width,
                    height=exp.snapshots.height)
                written.extend(result.snapshots)
    return written


# -- command line ---------------------------------------------------------------------


def register(subparsers) -> None:
    """Adds ``slipmj run`` to the CLI."""
    p = subparsers.add_parser("run", help="run an experiment file (experiments/*.yaml)")
    p.add_argument("file", metavar="FILE.yaml", help="experiment file")
    p.add_argument("--out", metavar="DIR", help="run folder (runs/<name>_<backend>)")
    p.add_argument("--set", dest="overrides", metavar="KEY=VALUE", action="append", default=[],
                   help="override a key by its dotted path, e.g. sweep.kp.num=5 or "
                        "backend=mujoco (repeatable)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--no-figures", action="store_true", help="tables only")
    p.set_defaults(func=_cmd_run)


def _cmd_run(args) -> int:
    from slipmj import experiment_config
    from slipmj.cli import UsageError
    from slipmj.progress import ProgressBar

    try:
        exp = experiment_config.load(args.file, args.overrides)
    except ConfigError as err:
        raise UsageError(f"{args.prog}: error: {err}") from None
    bar = ProgressBar(exp.n_pairs * len(exp.controllers) * len(exp.cases()), exp.name,
                      enabled=False if args.quiet else None)
    try:
        outcome = run_experiment(exp, args.out, progress=lambda d, _t: bar.update(d),
                                 figures=not args.no_figures)
    except ConfigError as err:
        bar.close()
        raise UsageError(f"{args.prog}: error: {err}") from None
    finally:
        bar.close()
    print(f"{exp.name}: {outcome.computed} chunk(s) computed, {outcome.reused} reused, "
          f"{outcome.seconds:.1f} s -> {outcome.out_dir}", file=sys.stdout)
    return 0
