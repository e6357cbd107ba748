"""Numbers the docs state about the paper's full grid, recomputed (slow: full grids).

docs/reading-figures.md and docs/guide.md quote how much of Fig. 11's grid is
Pareto-optimal with the actuator lag started from zero force and charged with the first
command; they once quoted numbers of another version. This reruns the exact 1-D model on
the paper's 44,681 gain pairs and reads the numbers back from the pages.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from slipmj.core.pareto import distinct_points
from slipmj.experiments import schema
from slipmj.experiments.runner import run_experiment

REPO = Path(__file__).resolve().parents[1]


@pytest.mark.slow
@pytest.mark.parametrize(
    "start, share, points", [("zero", "14.0 %", "6,249"), ("command", "83.7 %", "1,213")]
)
def test_fig11_shares_the_docs_quote(tmp_path, start, share, points):
    exp = schema.load(
        REPO / "experiments" / "fig11_mpi_actuator_lag.yaml",
        ["vary.plant.tau=[0.05]", f"plant.lag_start={start}"],
    )
    (g,) = run_experiment(exp, tmp_path / start, figures=False).groups
    got = f"{100 * g.front.size / g.result.n:.1f} %"
    n = distinct_points(np.column_stack([g.result.mnf, g.result.tsd]), g.front)
    assert (got, f"{n:,}") == (share, points), "the docs' numbers moved: rerun and update them"
    reading = (REPO / "docs" / "reading-figures.md").read_text(encoding="utf-8")
    guide = " ".join((REPO / "docs" / "guide.md").read_text(encoding="utf-8").split())
    assert share in reading
    assert share in guide and points in guide
