"""The main job (``slipmj quickstart``): the paper's Fig. 8 in both models, in seconds.

1. The exact 1-D model on the paper's whole grid, MPI and PI (:data:`FIG08`, the same
   experiment as ``experiments/fig08_mpi_pareto.yaml``): closed form, seconds.
2. The MuJoCo gripper, MPI, on the same grid or a sample of it: every ``kp_step``-th
   K_P and ``ki_step``-th K_I (default 1 and 1: the whole grid, 44,681 gain pairs, about
   16 s; ``--kp-step 5 --ki-step 98`` gives 19 x 6 = 114 pairs in about a second).
3. One figure: the exact front of the whole grid, with the exact and the MuJoCo fronts of
   the sample drawn over it, and MuJoCo against the exact model pair by pair.
4. A close-up of the MuJoCo grasp for one Pareto-optimal pair of the sample, beside its
   time series, with MuJoCo's contact points and forces.
5. ``report.html`` holding them, then both run folders (figures, fronts, config).

Everything lands in one folder (default ``runs/quickstart``): ``fig08_1d/`` and
``fig08_mujoco/`` are ordinary run folders (resumable: a second call reuses them),
``two_models.png`` the figure of step 3. The comparison is also written as the MuJoCo
run's ``crossval.json``, so ``slipmj report`` shows it.
"""

from __future__ import annotations

import copy
import json
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from slipmj.analysis.report import Lead, build_html
from slipmj.atomic import atomic_write
from slipmj.core.controllers import MPI
from slipmj.core.grids import PAPER_KI, PAPER_KP
from slipmj.core.pareto import pareto_front
from slipmj.core.results import RunResult
from slipmj.errors import InputError, UnavailableError
from slipmj.experiments import products, schema
from slipmj.experiments.runner import run_experiment
from slipmj.experiments.store import RunFolder

#: The paper's Fig. 8 (MPI, with PI beside it) on its whole grid: what
#: ``experiments/fig08_mpi_pareto.yaml`` holds, built in so an installed slipmj needs no
#: files (a test checks that the two agree).
FIG08 = {
    "name": "fig08_mpi_pareto",
    "description": "MPI beside PI, Pareto front of MNF vs TSD, v0 = 1 m/s (paper Fig. 8 vs Fig. 5)",
    "kind": "sweep",
    "backend": "1d",
    "controller": ["mpi", "pi"],
    "plant": {"mass": 1.0, "mu": 0.7, "mu_static": 1.0, "v0": 1.0, "tau": 0.0, "noise_psd": 0.0},
    "duration": 10.0,
    "sweep": {
        "kp": {"start": 10, "stop": 100, "num": 91},
        "ki": {"start": 10, "stop": 500, "num": 491},
    },
    "figures": ["pareto"],
}
#: Sample of the grid run in MuJoCo: every K_P and every K_I, the whole grid (a few
#: seconds per controller since each MuJoCo run ends when it is done).
KP_STEP, KI_STEP = 1, 1
#: The comparison file in the MuJoCo run folder (``slipmj report`` shows it).
CROSSVAL = "crossval.json"
#: Camera and picture size of the grasp snapshot.
SNAPSHOT_CAMERA, SNAPSHOT_SIZE = "closeup", (480, 360)


def sample(kp_step: int = KP_STEP, ki_step: int = KI_STEP) -> tuple[list, list]:
    """The sampled K_P and K_I values: every ``step``-th value of the paper's grid."""
    for name, step in (("kp_step", kp_step), ("ki_step", ki_step)):
        if not (isinstance(step, int) and step >= 1):
            raise InputError(f"{name}: expected an integer >= 1, got {step!r}")
    return PAPER_KP[::kp_step].tolist(), PAPER_KI[::ki_step].tolist()


def experiments(kp_step: int = KP_STEP, ki_step: int = KI_STEP):
    """(the 1-D experiment on the whole grid, the MuJoCo experiment on the sample)."""
    exact = schema.from_mapping(copy.deepcopy(FIG08), "slipmj quickstart (built in)")
    kp, ki = sample(kp_step, ki_step)
    raw = copy.deepcopy(FIG08)
    raw.update(
        backend="mujoco",
        controller="mpi",
        sweep={"kp": {"values": kp}, "ki": {"values": ki}},
        description=f"MPI, Pareto front of MNF vs TSD on {len(kp)} x {len(ki)} gains of "
        "the paper's grid, v0 = 1 m/s (paper Fig. 8)",
    )
    return exact, schema.from_mapping(raw, "slipmj quickstart (built in)")


@dataclass
class Outcome:
    """What :func:`run` wrote and how long each part took (s)."""

    out_dir: Path
    report: Path
    figure: Path
    snapshots: list = field(default_factory=list)
    snapshot_pair: tuple | None = None
    pairs_mujoco: int = 0
    seconds: dict = field(default_factory=dict)
    agreement: list = field(default_factory=list)


def _seal(folder: RunFolder, names) -> None:
    """Adds the files ``names`` (written into ``folder`` after its run) to its manifest,
    so readers take them as part of that run (:mod:`slipmj.experiments.store`)."""
    with folder.lock():
        products.seal(folder, names)


def _rows_of(result: RunResult, kp, ki) -> RunResult:
    """The rows of ``result`` with the gain pairs ``(kp[i], ki[i])``, in that order."""
    index = {(a, b): i for i, (a, b) in enumerate(zip(result.kp.tolist(), result.ki.tolist()))}
    rows = np.array(
        [index[(a, b)] for a, b in zip(np.asarray(kp).tolist(), np.asarray(ki).tolist())]
    )
    return result.take(rows)


def balanced_pair(result: RunResult) -> int:
    """The Pareto-optimal row nearest the ideal point: log MNF and log TSD each scaled to
    [0, 1] over the front, the row nearest (0, 0) (the front's knee, whatever the units)."""
    front = pareto_front(np.column_stack([result.mnf, result.tsd]))
    scaled = []
    for values in (result.mnf[front], result.tsd[front]):
        v = np.log(values)
        span = np.nanmax(v) - np.nanmin(v)
        scaled.append((v - np.nanmin(v)) / span if span > 0 else np.zeros_like(v))
    return int(front[int(np.nanargmin(np.hypot(*scaled)))])


def agreement_rows(exact: RunResult, mujoco: RunResult) -> list[dict]:
    """MuJoCo against the 1-D model on the same pairs: median and worst |rel| per metric."""
    rows = []
    for m in ("mnf", "tsd"):
        rel = getattr(mujoco, m) / getattr(exact, m) - 1.0
        ok = np.isfinite(rel)
        worst = int(np.flatnonzero(ok)[np.argmax(np.abs(rel[ok]))])
        rows.append(
            {
                "controller": mujoco.controller.name,
                "metric": m.upper(),
                "pairs": int(ok.sum()),
                "median_rel_pct": round(100 * float(np.median(np.abs(rel[ok]))), 4),
                "worst_rel_pct": round(100 * float(abs(rel[worst])), 4),
                "worst_at_kp": float(exact.kp[worst]),
                "worst_at_ki": float(exact.ki[worst]),
            }
        )
    stops = np.isfinite(exact.stop_time) == np.isfinite(mujoco.stop_time)
    rows.append(
        {
            "controller": mujoco.controller.name,
            "metric": "same stop / no stop",
            "pairs": int(stops.size),
            "median_rel_pct": None,
            "worst_rel_pct": None,
            "agree": int(stops.sum()),
        }
    )
    return rows


def run(
    out_dir="runs/quickstart",
    *,
    kp_step: int = KP_STEP,
    ki_step: int = KI_STEP,
    snapshot: bool = True,
    progress=None,
    say=print,
) -> Outcome:
    """Runs the main job into ``out_dir`` (see the module doc).

    Args:
      kp_step, ki_step: the MuJoCo sample: every ``kp_step``-th K_P and ``ki_step``-th
        K_I of the paper's grid.
      snapshot: render the grasp (needs a headless GL library; without one, a warning).
      progress: optional ``progress(stage, done, total)`` for the two sweeps.
      say: where the one-line stage messages go.
    """
    out = Path(out_dir)
    exact_exp, mujoco_exp = experiments(kp_step, ki_step)
    gl_error = None
    if snapshot:  # MuJoCo reads MUJOCO_GL once, when imported by the sweep below
        from slipmj.gripper.gl import select_gl_library

        try:
            select_gl_library()
        except UnavailableError as err:
            gl_error = err
    seconds = {}

    def stage(name, exp, folder):
        t0 = time.perf_counter()
        cb = None if progress is None else (lambda d, n: progress(name, d, n))
        outcome = run_experiment(exp, folder, progress=cb)
        seconds[name] = round(time.perf_counter() - t0, 1)
        say(
            f"{name}: {outcome.groups[0].result.n:,} gain pairs x {len(outcome.groups)} "
            f"run(s) in {seconds[name]:.1f} s ({outcome.reused} of "
            f"{outcome.reused + outcome.computed} chunks reused) -> {outcome.out_dir}"
        )
        return outcome

    one_d = stage("1-D model, paper grid", exact_exp, out / "fig08_1d")
    mj_name = "MuJoCo gripper, " + ("paper grid" if (kp_step, ki_step) == (1, 1) else "sample")
    mj = stage(mj_name, mujoco_exp, out / "fig08_mujoco")
    exact = next(g.result for g in one_d.groups if g.controller == MPI)
    mujoco = mj.groups[0].result
    exact_sample = _rows_of(exact, mujoco.kp, mujoco.ki)
    agreement = agreement_rows(exact_sample, mujoco)
    mj_folder = RunFolder(mj.out_dir)
    atomic_write(
        mj_folder.file(CROSSVAL),
        json.dumps(
            {"compared_with": "1-D model (closed form), same gain pairs", "rows": agreement},
            indent=2,
        )
        + "\n",
    )
    _seal(mj_folder, [CROSSVAL])

    from slipmj.figures.canvas import save_figure
    from slipmj.figures.models import build_models_front, is_whole_grid
    from slipmj.gripper.model import DEFAULT_TIMESTEP

    whole = is_whole_grid(exact, exact_sample)
    step = f"dt = {mujoco_exp.dt or DEFAULT_TIMESTEP:g} s. "
    figure = save_figure(
        build_models_front(
            exact,
            exact_sample,
            mujoco,
            title="Paper Fig. 8 (MPI): the exact model and MuJoCo, both on the paper's whole "
            f"grid ({mujoco.n:,} gain pairs)"
            if whole
            else f"Paper Fig. 8 (MPI): the exact model on the paper grid, MuJoCo on a sample "
            f"of {mujoco.n:,} of its gain pairs (every {kp_step}-th K_P, {ki_step}-th K_I)",
            note="The 1-D model is solved exactly (closed form); MuJoCo simulates the gripper "
            "at "
            + step
            + (
                ""
                if whole
                else "A front on a sample can only lie on or above the front of the whole grid. "
            )
            + "a) Each front is a line; at a few gain pairs on both fronts the 1-D model's "
            "open circle holds MuJoCo's cross for the same pair (a cross off its circle's "
            "centre is a difference you can see). extra: MuJoCo's MNF and TSD against the "
            "1-D model's for every gain pair"
            + ("" if whole else " of the sample")
            + ", one cell per pair: white where the two agree, red where MuJoCo's is higher, "
            "blue where lower.",
        ),
        out / "two_models.png",
    )

    snaps, pair = [], None
    if snapshot and gl_error is None:
        t0 = time.perf_counter()
        from slipmj.figures.grasp import frame_beside_series
        from slipmj.gripper.render import render_run

        i = balanced_pair(mujoco)
        pair = (float(mujoco.kp[i]), float(mujoco.ki[i]))
        tag = f"mpi_kp{pair[0]:g}_ki{pair[1]:g}_"
        for old in mj_folder.snapshots():  # of another sample's pair: not this report's
            if old.name.startswith("mpi_kp") and not old.name.startswith(tag):
                old.unlink()
        snaps = render_run(
            "mpi",
            pair[0],
            pair[1],
            mujoco_exp.plant,
            mujoco_exp.duration,
            mj_folder.snapshots_dir,
            cameras=[SNAPSHOT_CAMERA],
            width=SNAPSHOT_SIZE[0],
            height=SNAPSHOT_SIZE[1],
            prefix=tag,
            beside=frame_beside_series,
        ).snapshots
        _seal(mj_folder, [p.relative_to(mj_folder.path).as_posix() for p in snaps])
        seconds["snapshot"] = round(time.perf_counter() - t0, 1)
        say(
            f"snapshot of the grasp, MPI K_P = {pair[0]:g}, K_I = {pair[1]:g}: "
            f"{len(snaps)} pictures in {seconds['snapshot']:.1f} s"
        )
    elif snapshot:
        warnings.warn(f"no snapshot of the grasp: {gl_error}", stacklevel=2)

    images = [(figure, "Paper Fig. 8 in both models")]
    series = [p for p in snaps if p.name.endswith("stop_closeup_series.png")] or [
        p for p in snaps if p.name.endswith("_series.png")
    ][:1]
    if series:  # pictures made only by the snapshot branch above, which set the pair
        assert pair is not None
        images += [
            (
                p,
                f"the MuJoCo grasp, MPI K_P = {pair[0]:g} N s/m, K_I = {pair[1]:g} N/m "
                f"(a Pareto-optimal pair of the {'grid' if whole else 'sample'})",
            )
            for p in series
        ]
    med = {r["metric"]: r for r in agreement}
    lead = [
        Lead(
            "Paper Fig. 8 in the exact model and in MuJoCo",
            f"MPI on the paper's grid ({exact.n:,} gain pairs) in the exact 1-D model, "
            + (
                "and the same pairs in the MuJoCo gripper. "
                if whole
                else f"and {mujoco.n:,} of those pairs in the MuJoCo gripper. "
            )
            + "MuJoCo against the "
            f"exact model on the same pairs: MNF median {med['MNF']['median_rel_pct']:.2f} "
            f"%, worst {med['MNF']['worst_rel_pct']:.2f} %; TSD median "
            f"{med['TSD']['median_rel_pct']:.2f} %, worst "
            f"{med['TSD']['worst_rel_pct']:.2f} %.",
            tuple(images),
        )
    ]
    report = out / "report.html"
    atomic_write(report, build_html([one_d.out_dir, mj.out_dir], lead=lead))
    return Outcome(out, report, figure, snaps, pair, mujoco.n, seconds, agreement)
