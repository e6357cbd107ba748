"""Speed figures of both models, each measured side by side in one run (``slipmj bench``).

Timed here, not in tests: the machine is shared and timings are noisy.
"""

from __future__ import annotations

import time

import numpy as np

from slipmj.core.grids import paper_grid
from slipmj.onedim import closed_form, integrator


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
        seconds, exact = _best_of(3, lambda: closed_form.solve(kind, kp, ki))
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


def run(*, only: str | None = None, quick: bool = False, nsim: int = 1000) -> dict:
    """Every speed figure: the 1-D solvers (``only="1d"``), MuJoCo (``"mujoco"``) or both."""
    figures = {}
    if only in (None, "1d"):
        figures.update(bench_1d(quick=quick))
    if only in (None, "mujoco"):
        from slipmj.gripper import bench as mujoco_bench

        figures.update(mujoco_bench.bench(nsim=nsim))
    return figures
