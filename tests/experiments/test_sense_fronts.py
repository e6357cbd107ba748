"""pareto.csv is checked against results.csv as the run computed it: the front of the
runs that held the object (a dropped run, whose object left the grasp, is on no front)."""

from pathlib import Path

import pytest

from slipmj.errors import DamagedFileError
from slipmj.experiments.sense import check_tables


def _row(kp, mnf, tsd, dropped):
    return {
        "case": 0,
        "controller": "pi",
        "kp": kp,
        "ki": 30.0,
        "mnf": mnf,
        "tsd": tsd,
        "stop_time": float("nan"),
        "dropped": dropped,
    }


# the dropped run (K_P 10) has the least MNF and TSD: on a front of every row it would
# dominate both held runs; of the held runs the front is K_P 20 and 30
ROWS = [_row(10.0, 10.0, 0.04, 1), _row(20.0, 20.0, 0.08, 0), _row(30.0, 30.0, 0.06, 0)]


def _check(pareto):
    check_tables(Path("results.csv"), ROWS, Path("pareto.csv"), pareto, duration=10.0)


def test_the_front_of_the_held_runs_is_accepted_and_one_with_the_dropped_run_refused():
    _check([ROWS[1], ROWS[2]])
    with pytest.raises(DamagedFileError, match="is not the Pareto front of results.csv"):
        _check([ROWS[0]])  # the front of every row, dropped one included
    with pytest.raises(DamagedFileError, match="is not the Pareto front"):
        _check([ROWS[2]])


def test_a_table_without_the_dropped_column_holds_no_drop():
    rows = [{k: v for k, v in r.items() if k != "dropped"} for r in ROWS]
    check_tables(Path("results.csv"), rows, Path("pareto.csv"), [rows[0]], duration=10.0)
