"""Speed of robust runs (``slipmj bench --only robust``): the 5 x 5 x 5 closed-form set
(mu x mass x v0, 125 plants) over the paper's full grid, both controllers.

Two figures: the worst-case reduction alone per controller (beside one plain closed-form
solve of the grid, for the ratio), and the whole ``slipmj run`` of that experiment without
figures (nominal chunks, the reduction, results.csv with the worst-case columns,
robust_pareto.csv and members.csv), into a temporary folder.

Timed here, not in tests: the machine is shared and timings are noisy.
"""

from __future__ import annotations

import tempfile
import time

from slipmj.core.grids import paper_grid
from slipmj.experiments import robust
from slipmj.onedim import closed_form

#: The set of issue 20's speed goal (as in experiments/robust_*.yaml).
SET = {
    "plant.mu": {"min": 0.5, "max": 0.9, "num": 5},
    "plant.mass": {"min": 0.8, "max": 1.2, "num": 5},
    "plant.v0": {"min": 1.0, "max": 2.0, "num": 5},
}


def experiment():
    """The benchmark's experiment: both laws, the paper grid, :data:`SET`."""
    from slipmj.experiments import schema

    return schema.from_mapping(
        {
            "name": "bench_robust",
            "controller": ["pi", "mpi"],
            "sweep": {
                "kp": {"start": 10, "stop": 100, "num": 91},
                "ki": {"start": 10, "stop": 500, "num": 491},
            },
            "uncertainty": SET,
            "figures": ["pareto"],
        },
        "<bench>",
    )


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
