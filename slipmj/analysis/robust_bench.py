"""Speed of the robust reduction (``slipmj bench --only robust``): the 5 x 5 x 5 closed-form
set (mu x mass x v0, 125 plants) over the paper's full grid, both controllers, worst case
and tables included, beside one plain closed-form solve of the grid for the ratio.

Timed here, not in tests: the machine is shared and timings are noisy.
"""

from __future__ import annotations

import time

from slipmj.core import robust
from slipmj.core.grids import paper_grid
from slipmj.core.uncertainty import parse
from slipmj.experiments import robust_tables
from slipmj.onedim import closed_form

#: The set of issue 20's speed goal (experiments/robust_*.yaml).
SET = {"plant.mu": {"min": 0.5, "max": 0.9, "num": 5},
       "plant.mass": {"min": 0.8, "max": 1.2, "num": 5},
       "plant.v0": {"min": 1.0, "max": 2.0, "num": 5}}


def bench() -> dict:
    kp, ki = paper_grid()
    uset = parse(SET)
    figures: dict = {"robust_members": len(uset), "robust_pairs": int(kp.size),
                     "robust_runs": len(uset) * int(kp.size) * 2}
    total = 0.0
    for kind in ("pi", "mpi"):
        t0 = time.perf_counter()
        closed_form.solve(kind, kp, ki)
        one = time.perf_counter() - t0
        t0 = time.perf_counter()
        worst = robust.worst_case(kind, kp, ki, uset)
        t1 = time.perf_counter()
        text = robust_tables.robust_pareto_table(worst)
        members = robust_tables.members_table(worst, uset)
        t2 = time.perf_counter()
        figures[f"robust_{kind}_worst_case_s"] = round(t1 - t0, 3)
        figures[f"robust_{kind}_tables_s"] = round(t2 - t1, 3)
        figures[f"robust_{kind}_one_member_s"] = round(one, 4)
        figures[f"robust_{kind}_ratio_to_members_x_one"] = round((t1 - t0) / (one * len(uset)),
                                                                 3)
        figures[f"robust_{kind}_members_csv_rows"] = members.count("\n") - 1
        figures[f"robust_{kind}_table_bytes"] = len(text) + len(members)
        total += t2 - t0
    figures["robust_total_s"] = round(total, 3)
    return figures
