"""The main job's figure: one front in two models, checked as the paper's figures are."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from figure_checks import legend_overlaps, missing_from_legends, panels, unlabelled_axes

from slipmj import simulation
from slipmj.core.grids import gain_grid
from slipmj.figures.models import build_models_front


@pytest.fixture(scope="module")
def fronts():
    kp, ki = gain_grid(np.arange(10.0, 101.0, 3), np.arange(10.0, 501.0, 35))
    exact = simulation.simulate("1d", "mpi", kp, ki)
    pick = np.flatnonzero((kp % 15 == 10) & (ki % 70 == 10))  # a sample of the same grid
    sample = simulation.simulate("1d", "mpi", kp[pick], ki[pick])
    # a stand-in for MuJoCo: the same runs, 0.1 % more slip
    other = dataclasses.replace(sample, tsd=sample.tsd * 1.001)
    return exact, sample, other


def test_the_two_model_figure_reads_well(fronts):
    fig = build_models_front(*fronts, title="t", note="n")
    assert set(panels(fig)) == {"a", "extra"}
    assert not unlabelled_axes(fig)
    assert not missing_from_legends(fig)
    assert not legend_overlaps(fig)
    texts = [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().texts]
    assert any("TSD: median |diff| 0.10 %, worst 0.10 %" in t for t in texts)
    assert any("the same gain pairs as the 1-D model's" in t for t in texts)


def test_the_sample_must_hold_the_same_pairs(fronts):
    exact, sample, other = fronts
    shifted = dataclasses.replace(other, ki=other.ki + 1)
    with pytest.raises(ValueError, match="same gain pairs"):
        build_models_front(exact, sample, shifted)


def test_a_whole_grid_is_not_called_a_sample(fronts):
    """quickstart's default runs MuJoCo on the whole grid: one 1-D front in the legend
    (not the same front twice) and no "sample" anywhere."""
    exact = fronts[0]
    other = dataclasses.replace(exact, tsd=exact.tsd * 1.001)
    fig = build_models_front(exact, exact, other, title="t", note="n")
    texts = [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().texts]
    one_d = [t for t in texts if t.startswith("1-D model")]
    assert len(one_d) == 1, texts
    assert not any("sample" in t for t in texts), texts
    assert any("MuJoCo gripper, the same grid" in t for t in texts)
    assert not any("sample" in ax.get_title(loc="left") for ax in fig.axes)
    assert not missing_from_legends(fig) and not legend_overlaps(fig)
    # a true sample keeps its own 1-D front
    fig = build_models_front(*fronts, title="t", note="n")
    texts = [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().texts]
    assert len([t for t in texts if t.startswith("1-D model")]) == 2
