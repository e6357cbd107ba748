"""Speed of robust runs (``slipmj bench --only robust``): the two robust speed sets over the
paper's full grid, both controllers.

* The 5 x 5 x 5 closed-form set (mu x mass x v0, 125 plants): the worst-case reduction
  alone per controller (beside one plain closed-form solve of the grid, for the ratio),
  and the whole ``slipmj run`` of that experiment without figures (nominal chunks, the
  reduction, results.csv with the worst-case columns, robust_pareto.csv and
  members.csv), into a temporary folder.
* The 3 x 3 x 3 x 3 set with actuator lag (mu x mass x v0 x T_act, 81 plants, the
  piecewise-exact solver; :func:`lag_experiment`, ``experiments/robust_lag.yaml``): the
  whole run on a local Dask cluster of 2 workers (``slipmj run ... --workers 2``), its
  wall time from the cluster's start to its close and the CPU seconds of every process.

Timed here, not in tests: the machine is shared and timings are noisy.
"""

from __future__ import annotations

import tempfile
import time

from slipmj.core.grids import paper_grid
from slipmj.experiments import robust
from slipmj.onedim import closed_form

#: The set of the robust speed goal (as in experiments/robust_*.yaml).
SET = {
    "plant.mu": {"min": 0.5, "max": 0.9, "num": 5},
    "plant.mass": {"min": 0.8, "max": 1.2, "num": 5},
    "plant.v0": {"min": 1.0, "max": 2.0, "num": 5},
}


def _paper_grid_experiment(name: str, uncertainty: dict, **keys):
    """Both laws over the paper grid around the paper's plant, with ``uncertainty``
    (and any other experiment ``keys``)."""
    from slipmj.experiments import schema

    spec = {
        "name": name,
        "controller": ["pi", "mpi"],
        "sweep": {
            "kp": {"start": 10, "stop": 100, "num": 91},
            "ki": {"start": 10, "stop": 500, "num": 491},
        },
        "uncertainty": uncertainty,
        "figures": ["pareto"],
        **keys,
    }
    return schema.from_mapping(spec, "<bench>")


def experiment():
    """The benchmark's experiment: both laws, the paper grid, :data:`SET`."""
    return _paper_grid_experiment("bench_robust", SET)


#: The lag set (as experiments/robust_lag.yaml; a test checks they agree).
LAG_SET = {
    "plant.mu": [0.5, 0.7, 0.9],
    "plant.mass": [0.8, 1.0, 1.2],
    "plant.v0": [0.5, 1.0, 1.5],
    "plant.tau": [0.02, 0.05, 0.1],
}
#: Workers of the lag set's run (the goal: <= 60 s on 2 cores).
LAG_WORKERS = 2


def lag_experiment():
    """experiments/robust_lag.yaml's experiment: both laws, the paper grid, :data:`LAG_SET`
    around the paper's plant."""
    return _paper_grid_experiment(
        "bench_robust_lag", LAG_SET, bounds={"max_force": 60, "max_slip": 0.2}
    )


def bench_lag_run(workers: int = LAG_WORKERS) -> dict:
    """The lag set's whole run (tables, no figures) on a local Dask cluster of
    ``workers``: ``robust_lag_run_s`` (wall, from starting the cluster to closing it, as
    ``slipmj run --workers`` spends it) and ``robust_lag_run_cpu_s`` (user + system CPU of
    this process and the cluster's). Empty where dask.distributed is not installed."""
    import resource

    from slipmj.errors import UnavailableError
    from slipmj.experiments import runner
    from slipmj.experiments.pool import DaskPool

    def cpu() -> float:
        own = resource.getrusage(resource.RUSAGE_SELF)
        kids = resource.getrusage(resource.RUSAGE_CHILDREN)  # the reaped workers
        return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime

    exp = lag_experiment()
    with tempfile.TemporaryDirectory() as out:
        t0, c0 = time.perf_counter(), cpu()
        try:
            pool = DaskPool(workers=workers)
        except UnavailableError:
            return {}
        try:
            runner.run_experiment(exp, out, figures=False, force=True, pool=pool)
        finally:
            pool.close()
        return {
            "robust_lag_members": len(exp.uncertainty),
            "robust_lag_workers": workers,
            "robust_lag_run_s": round(time.perf_counter() - t0, 1),
            "robust_lag_run_cpu_s": round(cpu() - c0, 1),
        }


def bench() -> dict:
    from slipmj.experiments import runner

    exp = experiment()
    kp, ki = paper_grid()
    uset = exp.uncertainty
    figures: dict = {
        "robust_members": len(uset),
        "robust_pairs": int(kp.size),
        "robust_runs": len(uset) * int(kp.size) * 2,
    }
    for kind in ("pi", "mpi"):
        t0 = time.perf_counter()
        closed_form.solve(kind, kp, ki)
        one = time.perf_counter() - t0
        t0 = time.perf_counter()
        robust.worst_case(kind, kp, ki, uset)
        reduce = time.perf_counter() - t0
        figures[f"robust_{kind}_worst_case_s"] = round(reduce, 3)
        figures[f"robust_{kind}_one_member_s"] = round(one, 4)
        figures[f"robust_{kind}_ratio_to_members_x_one"] = round(reduce / (one * len(uset)), 3)
    with tempfile.TemporaryDirectory() as out:
        t0, c0 = time.perf_counter(), time.process_time()
        runner.run_experiment(exp, out, figures=False, force=True)
        figures["robust_run_both_s"] = round(time.perf_counter() - t0, 3)
        # CPU seconds of this process: on a shared machine the steadier figure
        figures["robust_run_both_cpu_s"] = round(time.process_time() - c0, 3)
    return figures
