"""A sweep with ``sweep.method: search``: the grid's box searched, not every grid pair run.

For each (case, controller) the search (:mod:`slipmj.search`, TPE with gap filling) spends
``sweep.budget`` simulations in batches through :func:`slipmj.simulate`, and, with
``sweep.baseline: random``, a uniform random sample of the same budget is run beside
it in the same box (the baseline a search must beat). Each one's state is stored in
the run folder's ``search/`` after every batch, so an interrupted run resumes where it
stopped and ends with the same result (:mod:`slipmj.search.engine` verifies it).

Files: results.csv holds every pair the search evaluated (grid columns plus ``batch``);
pareto.csv the front found; baseline.csv the random sample's pairs; run.json the quality
figures (:mod:`slipmj.core.front_quality`) of both against the reference front (and
``reference_epsilon``: the reference's points against the found front, epsilon the other
way)
(``sweep.reference``: ``auto`` is the experiment's own grid where the 1-D model solves
it exactly, so it costs seconds; a folder is a finished grid run of the same
experiment, e.g. a MuJoCo grid run once; ``none``: quality against the union of what
this run evaluated), and each one's hypervolume and epsilon after every batch; the
figure ``search.png`` draws them. A ladder run (``vary: {rung: [...]}``) also writes
claims.csv and claims.md from each rung's search (:mod:`slipmj.ladder.run_tables`).
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import numpy as np

from slipmj import simulation
from slipmj.core import front_quality
from slipmj.core.budget import Estimate
from slipmj.core.choices import Backend, Method
from slipmj.core.groups import Group
from slipmj.core.pareto import pareto_front
from slipmj.core.results import RunResult
from slipmj.errors import ConfigError
from slipmj.experiments import products, tables
from slipmj.experiments.chunks import model_key
from slipmj.experiments.plan import RunPlan
from slipmj.experiments.pool import SerialPool
from slipmj.experiments.schema import Experiment
from slipmj.experiments.schema.models import Baseline, SweepMethod
from slipmj.experiments.store import CONFIG, PARETO, RESULTS, RUN_INFO, RunFolder
from slipmj.search import SearchSettings, search, state_file
from slipmj.search.engine import DEFAULT_BATCH_SIZE
from slipmj.search.evaluate import simulator
from slipmj.search.samplers import KEPT, Bounds

#: The random sample's pairs (results.csv's columns): the baseline beside the search.
BASELINE = "baseline.csv"
#: The folder of the searches' stored states, in the run folder.
STATE_DIR = "search"
#: Disk per simulation: its results.csv row and its share of the state file (bytes).
_DISK_PER_SIMULATION = 600


def bounds_of(exp: Experiment) -> Bounds:
    """The search's box: the sweep's smallest and largest K_P and K_I."""
    kp, ki = exp.kp.values, exp.ki.values
    return Bounds(min(kp), max(kp), min(ki), max(ki))


def samplers_of(exp: Experiment) -> list[str]:
    return [KEPT] + (["random"] if exp.sweep.baseline is Baseline.RANDOM else [])


def estimate(work: RunPlan, *, calibrate: bool | None = None) -> Estimate:
    """Time, memory and disk of the search: its batches of simulations (each estimated
    as the batch it is, on a spread of gains over the box for MuJoCo's early ends), the
    sampler's own work (TPE's grows with the trials it holds:
    :data:`_SAMPLER_SECONDS_PER_TRIAL`) and memory (:data:`_SAMPLER_BYTES` a trial),
    and the exact 1-D grid of the reference where ``auto`` computes it. Counts are
    Python integers; a refusal names ``sweep.budget``."""
    exp = work.exp
    budget, size = exp.sweep.budget, DEFAULT_BATCH_SIZE
    samplers = samplers_of(exp)
    batches = -(-budget // size)  # per sampler
    kp, ki = _spread(exp, min(size, budget))
    est = Estimate("")
    for case in work.cases:
        for ctrl in work.controllers:
            mujoco = exp.backend is Backend.MUJOCO
            one = simulation.estimate(
                exp.backend,
                kp.size,
                case.plant,
                exp.duration,
                method=exp.method,
                dt=exp.dt,
                controller=ctrl,
                ki=ki,
                kp=kp if mujoco else None,
                gripper=work.gripper_for(case) if mujoco else None,
                calibrate=calibrate,
            )
            sampler_seconds = sum(_sampler_seconds(name, budget) for name in samplers)
            one = Estimate(
                one.what,
                len(samplers) * batches * one.seconds + sampler_seconds,
                one.memory_bytes + _SAMPLER_BYTES * budget,
            )
            if _exact_grid(exp, case, ctrl):
                one = one.then(
                    simulation.estimate(
                        exp.backend,
                        exp.n_pairs,
                        case.plant,
                        exp.duration,
                        method=exp.method,
                        controller=ctrl,
                    ),
                    one.what,
                )
            est = est.then(one, est.what or one.what)
    n_cases, n_controllers = len(work.cases), len(work.controllers)
    total = budget * len(samplers) * n_cases * n_controllers
    what = (
        f"{exp.source}: a search of {budget:,} simulations (sweep.budget) x "
        f"{len(samplers)} sampler(s) x {n_cases} case(s) x "
        f"{n_controllers} controller(s) = {total:,} simulations, in batches of {est.what},"
    )
    return Estimate(
        what, est.seconds, est.memory_bytes, est.disk_bytes + _DISK_PER_SIMULATION * total
    )


#: The sampler's time per trial, s: TPE with the constant liar asks each batch from every
#: trial so far, so its time per trial grows with the trials (measured: 27 ms a trial over
#: 600, 42 ms over 1,800 at load 15, about 8 times the idle figures below).
_SAMPLER_SECONDS = 0.0025
_SAMPLER_SECONDS_PER_TRIAL = 1.5e-6
#: Memory the sampler holds per trial (Optuna's trials; measured about 5 kB), bytes.
_SAMPLER_BYTES = 8192


def _sampler_seconds(name: str, n: int) -> float:
    if name == "random":
        return 1e-5 * n
    return n * (_SAMPLER_SECONDS + _SAMPLER_SECONDS_PER_TRIAL * n)


def _spread(exp: Experiment, n: int) -> tuple[np.ndarray, np.ndarray]:
    """``n`` gain pairs spread evenly over the search's box (a stand-in for the pairs
    the search will ask, for the estimate of one batch)."""
    b = bounds_of(exp)
    side = max(1, int(np.ceil(np.sqrt(n))))
    kk, ii = np.meshgrid(
        np.linspace(b.kp_min, b.kp_max, side), np.linspace(b.ki_min, b.ki_max, side), indexing="ij"
    )
    return kk.ravel()[:n], ii.ravel()[:n]


def _exact_grid(exp: Experiment, case, ctrl) -> bool:
    """True if ``reference: auto`` means the grid: the 1-D model solves it exactly."""
    if exp.sweep.reference != "auto" or exp.backend is not Backend.ONE_D:
        return False
    if not ctrl.builtin:
        return False
    ki = np.asarray(exp.ki.values)
    return simulation.resolve_method(exp.method, case.plant, ki, ctrl) in (
        Method.CLOSED_FORM,
        Method.PIECEWISE_EXACT,
    )


def _identity(work: RunPlan, case, ctrl) -> dict:
    """What a search's results depend on besides its settings (as a grid chunk's key)."""
    exp = work.exp
    model = model_key(exp, work.gripper_for(case))  # as a grid chunk's
    return {
        "backend": exp.backend.value,
        "controller": ctrl.name if ctrl.builtin else ctrl.fingerprint(),
        "plant": dataclasses.asdict(case.plant),
        "duration": exp.duration,
        "method": exp.method.value if exp.backend is Backend.ONE_D else None,
        "dt": exp.dt if exp.backend is Backend.ONE_D else None,  # MuJoCo: in the model
        "model": model,
    }


def _evaluate(work: RunPlan, case, ctrl, nthread: int | None = None):
    exp = work.exp
    options = (
        {"method": exp.method, "dt": exp.dt}
        if exp.backend is Backend.ONE_D
        else {"dt": exp.dt, "nthread": nthread, "gripper": work.gripper_for(case)}
    )
    return simulator(exp.backend, ctrl, case.plant, exp.duration, **options)


def evaluate_part(work: RunPlan, case, ctrl, kp, ki, nthread: int | None) -> dict:
    """One part of a batch, on a pool's worker: :func:`_evaluate` of these pairs."""
    return _evaluate(work, case, ctrl, nthread)(kp, ki)


def _pooled(work: RunPlan, case, ctrl, pool):
    """The search's ``evaluate`` on ``pool``: each batch split into one part per worker,
    the parts computed at once and joined in order. Every simulation's result depends on
    its own gain pair only (tests/experiments/test_search_run.py checks it for the
    1-D methods, ..._mujoco for MuJoCo), so the split changes no bit, and the search,
    which asks each batch from all before it, stays the same whatever the pool."""
    if isinstance(pool, SerialPool):
        return _evaluate(work, case, ctrl)

    def evaluate(kp, ki) -> dict:
        parts = np.array_split(np.arange(kp.size), max(1, min(pool.workers(), kp.size)))
        tasks = [(work, case, ctrl, kp[i], ki[i], pool.nthread) for i in parts]
        out: list = [None] * len(tasks)
        for j, part in pool.run(evaluate_part, tasks):
            out[j] = part
        return {k: np.concatenate([o[k] for o in out]) for k in out[0]}

    return evaluate


# -- the reference front ------------------------------------------------------------


def _reference_folder(work: RunPlan, path: Path) -> dict:
    """(case index, controller value) -> (n, 2) MNF, TSD of a finished grid run at
    ``path``, checked to be this experiment's grid (same backend, plants, duration, and on
    MuJoCo the same step and gripper: scene and settings, e.g. a ladder rung's)."""
    from slipmj.experiments import schema

    exp = work.exp
    folder = RunFolder(path)
    key = "sweep.reference"
    try:
        ref = schema.from_mapping(folder.config(), str(folder.file(CONFIG)))
        rows = folder.read_table(RESULTS)
    except Exception as err:  # noqa: BLE001 (any unreadable folder: one line, exit 2)
        raise ConfigError(
            exp.source, key, f"{path}: expected a finished grid run ({err})"
        ) from None
    if ref.sweep.method is not SweepMethod.GRID:
        raise ConfigError(exp.source, key, f"{path}: is a search run, expected a grid run")

    def model(plan: RunPlan) -> tuple:
        # what decides a run's results besides the gains: a grid of another gripper
        # (the bar against a ladder rung's free box) is not this search's reference
        # on MuJoCo: the digest of every model file, the step and the gripper settings
        e = plan.exp
        return (
            e.backend,
            e.duration,
            e.dt if e.backend is Backend.ONE_D else None,
            [(c.index, c.plant, model_key(e, plan.gripper_for(c))) for c in plan.cases],
        )

    if model(RunPlan.of(ref)) != model(work):
        raise ConfigError(
            exp.source,
            key,
            f"{path}: its backend, duration, step, gripper or plants differ from this experiment's",
        )
    out: dict = {}
    for row in rows:
        out.setdefault((int(row["case"]), str(row["controller"])), []).append(
            (row["mnf"], row["tsd"])
        )
    return {k: np.asarray(v, dtype=float) for k, v in out.items()}


def _references(work: RunPlan) -> tuple[dict, str]:
    """The reference points of every (case, controller) and what they are."""
    exp = work.exp
    ref = exp.sweep.reference
    if ref == "none":
        return {}, "none"
    if ref != "auto":
        path = Path(ref)
        return _reference_folder(work, path), f"grid run {path.as_posix()}"
    out = {}
    kp, ki = work.gains
    for case in work.cases:
        for ctrl in work.controllers:
            if _exact_grid(exp, case, ctrl):
                r = _evaluate(work, case, ctrl)(kp, ki)
                out[(case.index, ctrl.name)] = np.column_stack([r["mnf"], r["tsd"]])
    return out, "grid (exact 1-D)" if out else "none"


# -- quality ---------------------------------------------------------------------------


def _curve(points: np.ndarray, batch: np.ndarray, reference: np.ndarray) -> list:
    """``[simulations, hypervolume ratio, epsilon]`` after each batch."""
    out = []
    for b in np.unique(batch):
        upto = points[batch <= b]
        if not np.any(np.all(np.isfinite(upto), axis=1)):
            continue
        q = front_quality.quality(upto, reference)
        out.append([int(upto.shape[0]), round(q["hypervolume_ratio"], 6), round(q["epsilon"], 6)])
    return out


def _group_info(case, ctrl, found: dict, reference, source: str) -> dict:
    """run.json's record of one (case, controller): each sampler's quality and curve."""
    if reference is None:  # no grid: against everything this run evaluated
        reference = np.vstack([r.objectives for r in found.values()])
        source = "evaluated"
    info: dict = {
        "case": case.index,
        "label": case.label,
        "controller": ctrl.name,
        "reference": source,
    }
    for name, r in found.items():
        points = r.objectives
        ok = np.all(np.isfinite(points), axis=1)
        entry = {
            "evaluated": r.n,
            "reused_batches": r.reused,
            "computed_batches": r.evaluated,
            "diverged": int(np.sum(~ok)),
            "front_points": int(pareto_front(points).size),
        }
        if r.rejected:
            entry["rejected"] = r.rejected
        if np.any(ok):
            entry.update(
                {k: round(v, 6) for k, v in front_quality.quality(points, reference).items()}
            )
            # the other way: the reference against the found front (> 1 where the search
            # found a point the reference's front does not reach)
            entry["reference_epsilon"] = round(front_quality.epsilon(reference, points), 6)
            entry["curve"] = _curve(points, r.batch, reference)
        info[name] = entry
    return info


# -- the run ---------------------------------------------------------------------------


def _as_group(work: RunPlan, case, ctrl, r) -> Group:
    exp = work.exp
    a = r.arrays
    extras: dict = {k[len("extra_") :]: v for k, v in a.items() if k.startswith("extra_")}
    extras["batch"] = r.batch.astype(np.int64)  # a whole number in results.csv
    if exp.backend is Backend.MUJOCO:  # the physics step, as a grid's results carry it
        extras["timestep"] = simulation.mujoco_timestep(exp.dt, work.gripper_for(case))
    method = (
        exp.backend.value
        if exp.backend is Backend.MUJOCO
        else simulation.resolve_method(exp.method, case.plant, r.ki, ctrl).value
    )
    result = RunResult(
        controller=ctrl,
        kp=r.kp,
        ki=r.ki,
        mnf=a["mnf"],
        tsd=a["tsd"],
        stop_time=a["stop_time"],
        finite_slip=a["finite_slip"],
        diverged=a["diverged"],
        method=f"search:{r.settings.sampler}:{method}",
        duration=exp.duration,
        extras=extras,
    )
    return Group.of(case, ctrl, result)


def run_locked(
    work: RunPlan, folder: RunFolder, t0: float, progress, figures: bool, pool=None
) -> tuple[list[Group], int, int, float, list[Path]]:
    """Runs (or resumes) every search of ``exp`` in ``folder`` (locked by the caller) and
    writes its tables, figures, run.json and manifest. ``pool``
    (:mod:`slipmj.experiments.pool`, None: this process) computes each batch's parts;
    the files do not depend on it. Returns the search's groups, the batches computed
    and reused, the seconds since ``t0`` and the figures drawn (the runner's
    RunOutcome)."""
    exp = work.exp
    pool = pool or SerialPool()

    references, ref_source = _references(work)
    bounds = bounds_of(exp)
    samplers = samplers_of(exp)
    per = exp.sweep.budget
    total = per * len(samplers) * len(work.cases) * len(work.controllers)
    state_dir = folder.path / STATE_DIR
    groups, baseline, infos = [], [], []
    done = reused = computed = 0
    for case in work.cases:
        for ctrl in work.controllers:
            identity = _identity(work, case, ctrl)
            found = {}
            for name in samplers:
                settings = SearchSettings(bounds, per, seed=exp.sweep.seed, sampler=name)
                start = done

                def step(n, _budget, start=start):
                    if progress is not None:
                        progress(start + n, total)

                r = search(
                    _pooled(work, case, ctrl, pool),
                    settings,
                    identity=identity,
                    state_path=state_file(state_dir, settings, identity),
                    on_batch=step,
                )
                found[name] = r
                done += r.n
                reused += r.reused
                computed += r.evaluated
            groups.append(_as_group(work, case, ctrl, found[KEPT]))
            if "random" in found:
                baseline.append(_as_group(work, case, ctrl, found["random"]))
            infos.append(
                _group_info(case, ctrl, found, references.get((case.index, ctrl.name)), ref_source)
            )
    vary_key = exp.vary.key if exp.vary else ""
    folder.write_config(exp.to_yaml())
    folder.write_table(RESULTS, tables.results_table(groups, vary_key))
    folder.write_table(PARETO, tables.pareto_table(groups, vary_key))
    written = [CONFIG, RESULTS, PARETO]
    if baseline:
        folder.write_table(BASELINE, tables.results_table(baseline, vary_key))
        written.append(BASELINE)
    if exp.is_ladder:  # the realism ladder's claims, from each rung's search's samples
        from slipmj.ladder import run_tables

        written += run_tables.write_tables(exp, folder, groups)
    info = {
        "name": exp.name,
        "backend": exp.backend.value,
        "method": "search",
        "pairs": total,
        "budget": per,
        "seed": exp.sweep.seed,
        "samplers": samplers,
        "bounds": bounds.to_dict(),
        "reference": ref_source,
        "computed_batches": computed,
        "reused_batches": reused,
        "search": infos,
    }

    def finish(drawn: list[Path]) -> float:
        seconds = time.perf_counter() - t0
        names = [p.relative_to(folder.path).as_posix() for p in drawn]
        folder.write_run_info(
            {
                **info,
                "seconds": round(seconds, 3),
                "figures": names,
                "snapshots": [],
                "finished": time.strftime("%Y-%m-%dT%H:%M:%S"),
            }
        )
        folder.write_manifest([*written, *names, RUN_INFO])
        return seconds

    finish([])  # the numbers are one finished run now, whatever the drawing does
    drawn: list[Path] = []
    if figures:
        from slipmj.experiments.catalog import view_of
        from slipmj.figures import search as search_figure

        drawn = products.figures(exp, groups, folder)
        drawn.append(  # a search's own figure, beside those its file names
            search_figure.draw(
                view_of(exp), groups, baseline, infos, references, folder.figures_dir / "search.png"
            )
        )
    seconds = finish(drawn) if drawn else time.perf_counter() - t0
    return groups, computed, reused, seconds, drawn
