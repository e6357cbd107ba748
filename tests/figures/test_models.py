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
