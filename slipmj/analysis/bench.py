"""Speed figures of both models, each measured side by side in one run (``slipmj bench``).

Timed here, not in tests: the machine is shared and timings are noisy.
"""

from __future__ import annotations

import time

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
    figures = {"grid_pairs": int(kp.size)}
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
            np.max(np.abs(numeric.mnf / exact.mnf[sub] - 1)))
        figures[f"integrator_{kind}_max_rel_err_tsd"] = float(
            np.max(np.abs(numeric.tsd / exact.tsd[sub] - 1)))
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
                np.max(np.abs(getattr(numeric, m) / getattr(exact, m)[sample] - 1)))
        stop_e, stop_n = exact.stop_time[sample], numeric.stop_time
        both = np.isfinite(stop_e) & np.isfinite(stop_n)
        figures[f"exact_vs_integrator_{name}_max_stop_s"] = float(
            np.max(np.abs(stop_e - stop_n)[both], initial=0.0))
        figures[f"exact_vs_integrator_{name}_stop_mismatch"] = int(
            np.sum(np.isnan(stop_e) != np.isnan(stop_n)))
    figures["exact_sample_pairs"] = int(kp[sample].size)
    return figures


def run(*, only: str | None = None, quick: bool = False, nsim: int = 1000) -> dict:
    """Every speed figure: the 1-D solvers (``only="1d"``), MuJoCo (``"mujoco"``), robust
    runs (``"robust"``: :mod:`slipmj.analysis.robust_bench`) or all."""
    figures = {}
    if only in (None, "robust"):
        from slipmj.analysis import robust_bench

        figures.update(robust_bench.bench())
    if only in (None, "1d"):
        figures.update(bench_1d(quick=quick))
        figures.update(bench_exact(quick=quick))
    if only in (None, "mujoco"):
        from slipmj.gripper import bench as mujoco_bench

        figures.update(mujoco_bench.bench(nsim=nsim))
        stride = mujoco_bench.QUICK_STRIDE if quick else mujoco_bench.SWEEP_STRIDE
        figures.update(mujoco_bench.bench_sweep(stride))
    return figures
