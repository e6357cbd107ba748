"""Speed figures of both models, each measured side by side in one run (``slipmj bench``).

Timed here, not in tests: the machine is shared and timings are noisy.
"""

from __future__ import annotations

import itertools
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from slipmj.core.grids import paper_grid
from slipmj.core.plant import Plant
from slipmj.onedim import closed_form, integrator, piecewise_exact


def _best_of(repeats: int, fn):
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def bench_1d(quick: bool = False) -> dict:
    """Closed form and integrator over the paper grid, with the integrator's accuracy."""
    kp, ki = paper_grid()
    figures: dict[str, float] = {"grid_pairs": int(kp.size)}
    total = 0.0
    for kind in ("pi", "mpi"):
        seconds, exact = _best_of(3, lambda k=kind: closed_form.solve(k, kp, ki))
        figures[f"closed_form_{kind}_grid_s"] = round(seconds, 4)
        total += seconds
        sub = slice(None) if not quick else slice(None, None, 17)
        t0 = time.perf_counter()
        numeric = integrator.simulate(kind, kp[sub], ki[sub])
        figures[f"integrator_{kind}_grid_s"] = round(time.perf_counter() - t0, 2)
        figures[f"integrator_{kind}_pairs"] = int(numeric.n)
        figures[f"integrator_{kind}_max_rel_err_mnf"] = float(
            np.max(np.abs(numeric.mnf / exact.mnf[sub] - 1))
        )
        figures[f"integrator_{kind}_max_rel_err_tsd"] = float(
            np.max(np.abs(numeric.tsd / exact.tsd[sub] - 1))
        )
    figures["closed_form_grid_s"] = round(total, 4)
    figures["integrator_dt_s"] = integrator.DEFAULT_DT
    return figures


#: The cases of Figs. 11 (lag, from zero force) and 14 (noise held 0.1 s), and the shorter
#: noise holds of the noise_dt study (experiments/noise_dt_*.yaml).
EXACT_CASES = {
    "lag_tau0.05": Plant(tau=0.05),
    "lag_tau0.1": Plant(tau=0.1),
    "noise_psd1e-5": Plant(noise_psd=1e-5),
    "noise_psd1e-4": Plant(noise_psd=1e-4),
    "noise_psd1e-4_dt10ms": Plant(noise_psd=1e-4, noise_dt=0.01),
    "noise_psd1e-4_dt1ms": Plant(noise_psd=1e-4, noise_dt=0.001),
}


def bench_exact(quick: bool = False) -> dict:
    """The piecewise-exact solver on the full paper grid (MPI, the figures' controller) for
    each case of :data:`EXACT_CASES`, and its largest difference from the integrator at its
    default step on a sample of the grid (every 1117th pair, 40 pairs)."""
    kp, ki = paper_grid()
    sample = slice(None, None, 1117)
    figures = {}
    for name, plant in EXACT_CASES.items():
        if quick and name.endswith("dt1ms"):
            continue
        t0 = time.perf_counter()
        exact = piecewise_exact.solve("mpi", kp, ki, plant)
        figures[f"exact_mpi_{name}_grid_s"] = round(time.perf_counter() - t0, 3)
        t0 = time.perf_counter()
        numeric = integrator.simulate("mpi", kp[sample], ki[sample], plant)
        figures[f"integrator_mpi_{name}_sample_s"] = round(time.perf_counter() - t0, 2)
        for m in ("mnf", "tsd"):
            figures[f"exact_vs_integrator_{name}_max_rel_{m}"] = float(
                np.max(np.abs(getattr(numeric, m) / getattr(exact, m)[sample] - 1))
            )
        stop_e, stop_n = exact.stop_time[sample], numeric.stop_time
        both = np.isfinite(stop_e) & np.isfinite(stop_n)
        figures[f"exact_vs_integrator_{name}_max_stop_s"] = float(
            np.max(np.abs(stop_e - stop_n)[both], initial=0.0)
        )
        figures[f"exact_vs_integrator_{name}_stop_mismatch"] = int(
            np.sum(np.isnan(stop_e) != np.isnan(stop_n))
        )
    figures["exact_sample_pairs"] = int(kp[sample].size)
    return figures


#: The uncertainty set of the robust speed goal: 3 x 3 x 3 x 3 = 81 plants with actuator lag
#: (mu x mass x v0 x T_act), each solved by the piecewise-exact solver.
ROBUST_MU = (0.5, 0.7, 0.9)  # (-)
ROBUST_MASS = (0.8, 1.0, 1.2)  # (kg)
ROBUST_V0 = (0.5, 1.0, 1.5)  # (m/s)
ROBUST_TAU = (0.02, 0.05, 0.1)  # (s)
#: Gain pairs of the paper grid used for the set: every 9th (4,965 pairs, over every K_P
#: row), every 41st with --quick; the full grid's time is projected from it.
ROBUST_STRIDE = 9
ROBUST_QUICK_STRIDE = 41


def robust_set() -> list[Plant]:
    """The 81 plants of the set, mu-major."""
    return [
        Plant(mu=mu, mass=m, v0=v0, tau=tau)
        for mu, m, v0, tau in itertools.product(ROBUST_MU, ROBUST_MASS, ROBUST_V0, ROBUST_TAU)
    ]


def _solve_member(args) -> float:
    """CPU seconds of PI and MPI for one member (run in a worker process)."""
    plant, stride = args
    kp, ki = (g[::stride] for g in paper_grid())
    t0 = time.process_time()
    for kind in ("pi", "mpi"):
        piecewise_exact.solve(kind, kp, ki, plant)
    return time.process_time() - t0


def bench_robust_exact(quick: bool = False, workers: int = 2) -> dict:
    """The piecewise-exact solver on the 81-member lag set with T_act, PI and MPI.

    One member (the nominal plant with T_act = 0.05 s) on the full paper grid, each
    controller (wall and CPU seconds); then the 81 members on a uniform sample of the
    grid, on ``workers`` processes: wall time, the CPU time per run, and the full grid's
    wall time projected from the sample (the goal: <= 60 s for both controllers
    on 2 cores).
    """
    kp, ki = paper_grid()
    nominal = Plant(tau=0.05)
    figures = {}
    piecewise_exact.solve("pi", kp[:10], ki[:10], nominal)  # loads the compiled walker
    for kind in ("pi", "mpi"):
        t0, c0 = time.perf_counter(), time.process_time()
        piecewise_exact.solve(kind, kp, ki, nominal)
        seconds = time.perf_counter() - t0
        figures[f"exact_set_one_member_{kind}_grid_s"] = round(seconds, 2)
        figures[f"exact_set_one_member_{kind}_us_per_pair"] = round(seconds / kp.size * 1e6, 1)
        # CPU seconds too: on a loaded machine the wall time says little
        figures[f"exact_set_one_member_{kind}_cpu_s"] = round(time.process_time() - c0, 2)
    stride = ROBUST_QUICK_STRIDE if quick else ROBUST_STRIDE
    members = robust_set()
    pairs = kp[::stride].size
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=workers) as pool:
        cpu = sum(pool.map(_solve_member, [(p, stride) for p in members]))
    wall = time.perf_counter() - t0
    runs = 2 * len(members) * pairs
    figures["exact_set_members"] = len(members)
    figures["exact_set_sample_pairs"] = pairs
    figures["exact_set_workers"] = workers
    figures["exact_set_sample_wall_s"] = round(wall, 1)
    figures["exact_set_us_per_run_cpu"] = round(cpu / runs * 1e6, 1)
    figures["exact_set_full_grid_projected_s"] = round(wall * kp.size / pairs, 0)
    return figures


#: The search's quality figures: its budget per controller (the goal: epsilon
#: <= 1.01 with at most 900 of the grid's 44,681 simulations) and the seeds measured.
SEARCH_BUDGET = 900
SEARCH_SEEDS = (0,)


def bench_search(*, budget: int = SEARCH_BUDGET, seeds=SEARCH_SEEDS, samplers=None) -> dict:
    """The search's quality against the full paper grid in the 1-D model (closed form):
    epsilon indicator, hypervolume ratio and front distance (:mod:`slipmj.core.front_quality`)
    for PI and MPI, per sampler and seed, at ``budget`` evaluations, with the sampler's own
    time (the closed form's share is negligible). ``samplers``: default the kept one
    (TPE with gap filling) and the uniform random sample of the same budget (the
    baseline); ``tpe``, ``nsga2`` and ``pymoo-nsga2`` (where pymoo is installed) are the
    comparison docs/search.md reports."""
    from slipmj.core import front_quality
    from slipmj.search import SearchSettings, search
    from slipmj.search.evaluate import simulator
    from slipmj.search.samplers import KEPT, Bounds

    if samplers is None:
        samplers = [KEPT, "random"]
    kp, ki = paper_grid()
    bounds = Bounds(float(kp.min()), float(kp.max()), float(ki.min()), float(ki.max()))
    figures: dict = {"search_budget": budget, "search_grid_pairs": int(kp.size)}
    for ctrl in ("pi", "mpi"):
        evaluate = simulator("1d", ctrl, Plant(), 10.0)
        grid = evaluate(kp, ki)
        reference = np.column_stack([grid["mnf"], grid["tsd"]])
        for sampler in samplers:
            for seed in seeds:
                t0 = time.perf_counter()
                found = search(evaluate, SearchSettings(bounds, budget, seed=seed, sampler=sampler))
                tag = f"search_{ctrl}_{sampler}_seed{seed}"
                figures[f"{tag}_s"] = round(time.perf_counter() - t0, 2)
                for k, v in front_quality.quality(found.objectives, reference).items():
                    if k != "reference_front_points":
                        figures[f"{tag}_{k}"] = round(v, 5)
    return figures


def run(
    *,
    only: str | None = None,
    quick: bool = False,
    nsim: int = 1000,
    seeds=SEARCH_SEEDS,
    samplers=None,
) -> dict:
    """Every figure: the 1-D solvers (``only="1d"``), the uncertainty sets (``"robust"``:
    the closed-form set and its tables, :mod:`slipmj.analysis.robust_bench`, and the
    81-member set with T_act: a sample, and without ``quick`` its whole run on 2 local
    Dask workers), MuJoCo (``"mujoco"``), the search's quality (``"search"``,
    not in the default set: it takes a minute), each rung of the realism ladder
    (``"ladder"``, not in the default set either), the paper's whole grid in MuJoCo
    with its step accounts (``"grid"``, not in the default set: a minute or two idle,
    every 7th pair with ``quick``), or all but those three."""
    figures = {}
    if only == "search":
        budget = 300 if quick else SEARCH_BUDGET
        return bench_search(budget=budget, seeds=seeds, samplers=samplers)
    if only == "grid":  # the paper's whole grid in MuJoCo, with its step accounts
        from slipmj.gripper import bench as mujoco_bench

        return mujoco_bench.bench_grid(quick=quick)
    if only == "ladder":  # each rung of the realism ladder (docs/ladder.md)
        from slipmj.ladder import bench as ladder_bench

        return ladder_bench.bench(duration=0.1 if quick else ladder_bench.BENCH_DURATION)
    if only in (None, "robust"):
        from slipmj.analysis import robust_bench

        figures.update(robust_bench.bench())
    if only in (None, "1d"):
        figures.update(bench_1d(quick=quick))
        figures.update(bench_exact(quick=quick))
    if only in (None, "1d", "robust"):
        figures.update(bench_robust_exact(quick=quick))
    if only in (None, "robust") and not quick:  # a minute: the goal's own figure
        from slipmj.analysis import robust_bench

        figures.update(robust_bench.bench_lag_run())
    if only in (None, "mujoco"):
        from slipmj.gripper import bench as mujoco_bench

        figures.update(mujoco_bench.bench(nsim=nsim))
        stride = mujoco_bench.QUICK_STRIDE if quick else mujoco_bench.SWEEP_STRIDE
        figures.update(mujoco_bench.bench_sweep(stride))
    return figures
