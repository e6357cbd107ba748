"""The chunks of an experiment: what is computed, stored and reused as one piece.

Work is split into chunks: one per (variation, controller) and at most ``chunk_size``
gain pairs each (:func:`plan`). A chunk's key hashes every input that determines it
(plant, gains, duration, backend, method, dt, the controller and, for a user's class, its
source; for MuJoCo the model files and the step), so a changed input is a new chunk. Its
part file holds :meth:`~slipmj.core.results.RunResult.to_arrays` of its result
(:func:`compute`); a stored part is reused only if it verifies (:func:`verify_part`).
:func:`estimate_run` says what the whole run costs, chunk by chunk, before anything runs.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass

import numpy as np

from slipmj import simulation
from slipmj.core.budget import FLOAT, Estimate
from slipmj.core.choices import Backend, Method
from slipmj.core.controllers import Controller
from slipmj.core.groups import Case, Group
from slipmj.core.results import RECORD_DT, RunResult
from slipmj.core.versions import software
from slipmj.errors import SlipmjError, one_line
from slipmj.experiments import sense
from slipmj.experiments.plan import RunPlan
from slipmj.experiments.schema import Experiment, ExperimentKind
from slipmj.onedim import piecewise_exact

#: Bumped when the content of a part file changes meaning (2: it stores its own key; 3:
#: MuJoCo's TSD is the trapezoid of its velocity samples and runs end when done; 4: it is
#: RunResult.to_arrays, every extra and the controller included; 5: a MuJoCo chunk's key
#: hashes every file its model is compiled from, and the part a digest of its content; 6:
#: MuJoCo's PI runs that never stop are continued exactly, not ended by a 1e-3 bound).
PART_FORMAT = 6
#: Memory per simulation of a run beyond its chunks' own: the gain grid, the metrics
#: of every group, the CSV text and the figures' points (bytes, generous).
_MEMORY_PER_SIMULATION = 800
#: Disk per simulation: its results.csv row, at most one pareto.csv row, its part.
_DISK_PER_SIMULATION = 300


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


def _records(exp: Experiment) -> bool:
    return exp.kind is ExperimentKind.TIME_RESPONSE


def plan(work: RunPlan) -> list[Chunk]:
    """The chunks of a run's plan in the order they are computed."""
    exp, (kp, ki) = work.exp, work.gains
    chunks = []
    # A user's controller is identified by its name, params and source (an edit recomputes).
    identity = {c: c.name if c.builtin else c.fingerprint() for c in work.controllers}
    # A MuJoCo result belongs to its model's files, its step and its gripper settings.
    model = model_key(exp, work.gripper)  # the rungs' own: below
    for case in work.cases:
        for controller in work.controllers:
            for start in range(0, kp.size, exp.chunk_size):
                stop = min(start + exp.chunk_size, kp.size)
                ident = {
                    "format": PART_FORMAT,
                    "backend": exp.backend.value,
                    "controller": identity[controller],
                    "plant": dataclasses.asdict(case.plant),
                    "duration": exp.duration,
                    "method": exp.method.value if exp.backend is Backend.ONE_D else None,
                    "dt": exp.dt if exp.backend is Backend.ONE_D else None,  # MuJoCo: model
                    "model": model if case.settings is None else model_key(exp, case.settings),
                    "record": _records(exp),
                    "kp": kp[start:stop].tolist(),
                    "ki": ki[start:stop].tolist(),
                }
                numerics = _numerics(exp, case.plant, ki[start:stop], controller)
                if numerics is not None:  # (absent from the other chunks' keys: unchanged)
                    ident["numerics"] = numerics
                key = hashlib.sha256(json.dumps(ident, sort_keys=True).encode()).hexdigest()[:20]
                chunks.append(Chunk(case, controller, start, stop, key))
    return chunks


def _numerics(exp: Experiment, plant, ki, controller) -> int | None:
    """The piecewise-exact solver's numerics version where it solves the chunk (a
    change of its round-off recomputes those chunks only), else None."""
    if exp.backend is not Backend.ONE_D:
        return None
    try:
        method = simulation.resolve_method(exp.method, plant, ki, controller)
    except SlipmjError:  # the method does not apply: the chunk says so when computed
        return None
    return piecewise_exact.NUMERICS if method is Method.PIECEWISE_EXACT else None


def model_key(exp: Experiment, gripper) -> dict | None:
    """What of the MuJoCo model a stored result (a chunk, a search's batches) depends on:
    the digest of every file its scene is compiled from (the description, the MJCF, its
    includes and assets: :meth:`slipmj.gripper.scene.Scene.digest`), the timestep it is
    stepped at (:func:`slipmj.simulation.mujoco_timestep`), every gripper setting and
    MuJoCo's version; None for the 1-D backend. ``gripper``: the run's GripperSettings,
    or None (the bar scene's defaults)."""
    if exp.backend is not Backend.MUJOCO:
        return None
    from slipmj.gripper.settings import GripperSettings  # MuJoCo: only when needed

    settings = gripper if gripper is not None else GripperSettings()
    fields = dataclasses.asdict(settings)
    del fields["scene"], fields["timestep"]  # in the digest and the step
    return {
        # a MuJoCo result is MuJoCo's version's: another version recomputes it
        "mujoco": software()["mujoco"],
        "files": simulation.mujoco_model_digest(settings),
        "timestep": simulation.mujoco_timestep(exp.dt, settings),
        "gripper": fields,
    }


#: Grids of at most this many pairs are estimated chunk by chunk with their gains (a
#: MuJoCo chunk then knows when its runs end); larger ones by chunk size alone.
_MAX_PAIRS_BY_CHUNK = 1_000_000


def axis_size(axis) -> int:
    """Gains on a sweep axis, counted without making them (``num``, or the list)."""
    num = getattr(axis, "num", None)
    return int(num) if num is not None else len(axis.values)


def estimate_run(work: RunPlan, *, calibrate: bool | None = None) -> Estimate:
    """Time, peak memory and disk of running a plan's experiment from nothing, every count a Python
    integer (nothing wraps) and made before any value is.

    Chunks run one after the other, so the peak is that of the largest chunk plus what
    the run holds for the tables (:data:`_MEMORY_PER_SIMULATION`). Each chunk is
    estimated by the solver that will run it (a user's class: the integrator), on its
    case's gripper (a ladder rung's step and settings); a MuJoCo chunk of a grid up to
    :data:`_MAX_PAIRS_BY_CHUNK` pairs with its own gains, so that its runs' early ends
    count. ``calibrate``: MuJoCo's step costs measured on this machine (True), the
    shipped ones (False), or measured for a chunk the shipped ones put past
    :data:`slipmj.simulation.CALIBRATE_ABOVE` (None; the runner's estimate decides for
    the whole run, :func:`slipmj.experiments.runner.estimate`). A robust run adds its
    members (:func:`_members_estimate`).
    """
    exp = work.exp
    n_kp, n_ki = axis_size(exp.kp), axis_size(exp.ki)
    pairs, record = n_kp * n_ki, _records(exp)
    cases, controllers = work.cases, work.controllers
    total = pairs * len(cases) * len(controllers)
    by_chunk = exp.backend is Backend.MUJOCO and pairs <= _MAX_PAIRS_BY_CHUNK
    est = Estimate("")
    made = work.gains if by_chunk else None  # (a larger grid is never made)
    if by_chunk:
        pieces = [
            (1, start, min(start + exp.chunk_size, pairs))
            for start in range(0, pairs, exp.chunk_size)
        ]
    else:
        full, rest = divmod(pairs, exp.chunk_size)
        pieces = [(count, 0, n) for count, n in ((full, exp.chunk_size), (1, rest)) if count and n]
    for case in cases:
        for controller in controllers:
            for count, start, stop in pieces:
                kp = None if made is None else made[0][start:stop]
                ki = np.asarray(exp.ki.values) if made is None else made[1][start:stop]
                one = simulation.estimate(
                    exp.backend,
                    stop - start,
                    case.plant,
                    exp.duration,
                    record=record,
                    method=exp.method,
                    dt=exp.dt,
                    kp=kp,
                    ki=ki,
                    controller=controller,
                    gripper=work.gripper_for(case),
                    calibrate=calibrate,
                )
                first = est.what or one.what
                est = est.then(
                    Estimate(first, count * one.seconds, one.memory_bytes, count * one.disk_bytes),
                    first,
                )
    disk = _DISK_PER_SIMULATION * total
    if record:  # the series, in the parts and in timeseries.npz
        disk += 2 * 3 * FLOAT * total * (int(exp.duration / RECORD_DT) + 1)
    grid, settings = f"{n_kp} x {n_ki} gain pairs", ["sweep.kp", "sweep.ki"]
    if len(cases) > 1:
        grid += f" x {len(cases)} variations"
        settings.append("vary")
    if len(controllers) > 1:
        grid += f" x {len(controllers)} controllers"
        settings.append("controller")
    what = (
        f"{exp.source}: {grid} = {total:,} simulations ({' x '.join(settings)}), "
        f"in chunks of {est.what},"
    )
    out = Estimate(
        what, est.seconds, est.memory_bytes + _MEMORY_PER_SIMULATION * total, est.disk_bytes + disk
    )
    if exp.uncertainty is not None:
        members = _members_estimate(exp, pairs, controllers)
        out = out.then(members, f"{what} and {members.what},")
    return out


def _members_estimate(exp: Experiment, pairs: int, controllers) -> Estimate:
    """The robust part: every member of the uncertainty set over the whole grid, for
    every controller (slipmj.experiments.robust_run), each member estimated by the
    solver that runs it."""
    assert exp.uncertainty is not None
    members = exp.uncertainty.members
    ki = np.asarray(exp.ki.values)
    est = Estimate("")
    for controller in controllers:
        # members that one solver runs alike cost alike: estimated once per kind
        kinds: dict = {}
        for m in members:
            p = m.plant
            kind = (
                simulation.choose_solver(exp.backend, exp.method, p, ki, controller).name,
                p.tau > 0,
                p.noise_psd > 0,
                p.noise_dt,
            )
            kinds.setdefault(kind, [p, 0])[1] += 1
        for plant, count in kinds.values():
            one = simulation.estimate(
                exp.backend, pairs, plant, exp.duration, method=exp.method, dt=exp.dt,
                ki=ki, controller=controller,
            )  # fmt: skip
            est = est.then(
                Estimate(one.what, count * one.seconds, one.memory_bytes), est.what or one.what
            )
    what = (
        f"{len(members):,} members (uncertainty) x {pairs:,} gain pairs x "
        f"{len(controllers)} controller(s) = {len(members) * pairs * len(controllers):,} "
        "simulations"
    )
    return Estimate(what, est.seconds, est.memory_bytes, 0.0)


def verify_part(exp: Experiment, chunk: Chunk, part: dict, kp, ki) -> str | None:
    """Why the stored ``part`` cannot be ``chunk``'s result, or None if it can.

    ``kp``, ``ki``: the whole gain grid of ``exp``. Its stored key was checked on load.
    """
    n = chunk.n
    try:
        stored = RunResult.from_arrays(part)
    except (KeyError, ValueError, TypeError, RecursionError) as err:
        return f"incomplete or damaged ({type(err).__name__}: {one_line(err)})"
    if stored.controller != chunk.controller or stored.duration != exp.duration:
        return "holds another controller's or duration's results"
    for k in RunResult.METRICS:
        a = part[k]
        if a.shape != (n,) or a.dtype.kind not in "fiub":
            return f"holds {a.shape} {a.dtype} values of {k}, expected {n} numbers"
    if not (
        np.array_equal(part["kp"], kp[chunk.start : chunk.stop])
        and np.array_equal(part["ki"], ki[chunk.start : chunk.stop])
    ):
        return "its gains are not the chunk's"
    diverged = part["diverged"].astype(bool)
    for k in ("mnf", "tsd"):
        if np.any(~np.isfinite(part[k]) & ~diverged):
            return f"holds NaN or infinite {k} for runs that did not diverge"
    if _records(exp):
        if "t" not in part or part["t"].ndim != 1:
            return "incomplete (no recorded times)"
        for k in RunResult.SERIES[1:]:
            if k not in part or part[k].shape != (n, part["t"].size):
                return f"incomplete (no recorded {k} of shape ({n}, {part['t'].size}))"
    return sense.check_part(exp, chunk, stored)  # a kept hash proves no physics


def compute(work: RunPlan, chunk: Chunk, progress=None, nthread: int | None = None) -> dict:
    """The arrays of one chunk (what its part file holds: :meth:`RunResult.to_arrays`);
    runs on a pool's worker too."""
    exp, (kp, ki) = work.exp, work.gains
    result = simulation.simulate(
        exp.backend,
        chunk.controller,
        kp[chunk.start : chunk.stop],
        ki[chunk.start : chunk.stop],
        chunk.case.plant,
        exp.duration,
        record=_records(exp),
        method=exp.method,
        dt=exp.dt,
        progress=progress,
        force=True,  # the whole run was checked by estimate_run
        nthread=nthread,
        gripper=work.gripper_for(chunk.case),
    )
    return result.to_arrays()


def groups(work: RunPlan, chunks: list[Chunk], parts: list[dict]) -> list[Group]:
    """The results of every (case, controller), from the parts of ``chunks`` (plan order,
    whatever order they were computed in), each with its Pareto front."""
    by: dict[tuple, list] = {}
    for chunk, part in zip(chunks, parts):
        by.setdefault((chunk.case.index, chunk.controller), []).append(part)
    return [
        Group.of(
            case, ctrl, RunResult.concat([RunResult.from_arrays(p) for p in by[(case.index, ctrl)]])
        )
        for case in work.cases
        for ctrl in work.controllers
    ]
