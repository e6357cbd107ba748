"""A picture of the grasp beside the run's time series, the cursor at its instant."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from figure_checks import unlabelled_axes

from slipmj.figures.grasp import build_frame_beside_series, frame_beside_series


def _recording(stop=0.6):
    t = np.linspace(0.0, 2.0, 2001)
    v = np.clip(1.0 - t / stop, 0.0, None)
    slip = np.cumsum(v) * (t[1] - t[0])
    return SimpleNamespace(
        t=t, velocity=v, slip=slip, normal_force=10 + 5 * np.minimum(t, stop), stop_time=stop
    )


@pytest.mark.parametrize("time", [0.0, 0.25, 0.6])
def test_the_cursor_marks_the_frame_instant_in_every_series(time):
    rec = _recording()
    fig = build_frame_beside_series(np.zeros((30, 40, 3), np.uint8), rec, time, "PI")
    series = [ax for ax in fig.axes if ax.lines]
    assert [ax.get_ylabel().split(" $")[0] for ax in series] == [
        "slip velocity",
        "slip",
        "normal force",
    ]
    k = int(np.argmin(np.abs(rec.t - time)))
    values = {
        "slip velocity": rec.velocity[k],
        "slip": 1000 * rec.slip[k],
        "normal force": rec.normal_force[k],
    }
    for ax in series:
        cursor = [ln for ln in ax.lines if ln.get_color() == "C3" and len(ln.get_xdata()) == 2]
        assert cursor and np.allclose(cursor[0].get_xdata(), rec.t[k])
        dot = [ln for ln in ax.lines if ln.get_marker() == "o"][0]
        assert dot.get_ydata()[0] == pytest.approx(values[ax.get_ylabel().split(" $")[0]])
        lo, hi = ax.get_xlim()
        assert lo <= rec.t[k] <= hi
    # stacked panels on one time axis: units on every y label, the time under the last
    assert [m for m in unlabelled_axes(fig) if "no x label" not in m] == []
    assert series[-1].get_xlabel() == "time $t$ (s)"


def test_it_is_written_as_a_png(tmp_path):
    path = frame_beside_series(
        np.zeros((30, 40, 3), np.uint8), _recording(), 0.3, "t", tmp_path / "x_series.png"
    )
    assert path.read_bytes()[:4] == b"\x89PNG"
