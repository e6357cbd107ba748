"""The main job's figure: one front in two models, checked as the paper's figures are."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from figure_checks import (
    legend_overlaps,
    missing_from_legends,
    panels,
    solid_blocks,
    unlabelled_axes,
)

from slipmj import simulation
from slipmj.core.grids import gain_grid
from slipmj.core.pareto import pareto_front
from slipmj.figures.models import MARKED_PAIRS, build_models_front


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
    assert not solid_blocks(fig), solid_blocks(fig)
    titles = [ax.get_title(loc="left") for ax in fig.axes]
    assert any("TSD" in t and "median |diff| 0.10 %, worst +0.10 %" in t for t in titles)
    assert any("MNF" in t and "median |diff| 0.00 %, worst +0.00 %" in t for t in titles)
    texts = [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().texts]
    assert any("the same gain pairs as the 1-D model's" in t for t in texts)


def _marker_lines(fig):
    ax = next(a for a in fig.axes if a.get_title(loc="left").startswith("a)"))
    circles = [ln for ln in ax.lines if ln.get_marker() == "o"]
    crosses = [ln for ln in ax.lines if ln.get_marker() == "x"]
    assert len(circles) == 1 and len(crosses) == 1
    return circles[0], crosses[0]


def test_each_circle_holds_its_cross(fronts):
    """Where the two models coincide both stay visible: the 1-D model's open circles are
    larger than MuJoCo's crosses and drawn under them, at the same gain pairs (the
    positions are the two results' own numbers), and few enough to be markers, not a
    band."""
    exact, sample, other = fronts
    fig = build_models_front(*fronts, title="t", note="n")
    circle, cross = _marker_lines(fig)
    assert circle.get_markerfacecolor() == "none"
    assert circle.get_markersize() >= 2 * cross.get_markersize()
    assert circle.get_zorder() < cross.get_zorder()
    fronts_lines = [ln for ln in circle.axes.lines if ln not in (circle, cross)]
    assert fronts_lines and all(ln.get_zorder() < circle.get_zorder() for ln in fronts_lines)
    tsd_1d, mnf_1d = circle.get_data()
    tsd_mj, mnf_mj = cross.get_data()
    assert 2 <= len(tsd_1d) == len(tsd_mj) <= MARKED_PAIRS
    for t, m, t2, m2 in zip(tsd_1d, mnf_1d, tsd_mj, mnf_mj):
        row = np.flatnonzero((sample.tsd == t) & (sample.mnf == m))[0]  # the 1-D point
        assert t2 == pytest.approx(other.tsd[row], rel=1e-12)  # MuJoCo's, same pair
        assert m2 == pytest.approx(other.mnf[row], rel=1e-12)
    # spread along the front: from its least to its largest TSD
    front = pareto_front(np.column_stack([sample.mnf, sample.tsd]))
    assert (tsd_1d.min(), tsd_1d.max()) == (sample.tsd[front].min(), sample.tsd[front].max())


def test_the_maps_hold_each_pairs_difference(fronts):
    """Each map cell is ``100 (MuJoCo / 1-D - 1)`` of the gain pair at its (K_P, K_I),
    read back from the drawn image through its extent (a transposed or shifted map
    fails), with a colour scale symmetric about 0 that reaches the worst pair."""
    exact, sample, _ = fronts
    # a stand-in for MuJoCo whose difference grows with K_P and falls with K_I
    other = dataclasses.replace(
        sample,
        mnf=sample.mnf * (1 + 1e-4 * sample.kp),
        tsd=sample.tsd * (1 - 1e-5 * sample.ki),
    )
    fig = build_models_front(exact, sample, other, title="t", note="n")
    for key in ("mnf", "tsd"):
        ax = next(
            a for a in fig.axes if a.get_title(loc="left").startswith(f"extra: {key.upper()}")
        )
        (image,) = ax.images
        values = np.ma.filled(image.get_array(), np.nan)
        x0, x1, y0, y1 = image.get_extent()
        rows, cols = values.shape
        expected = 100 * (getattr(other, key) / getattr(sample, key) - 1)
        for kp, ki, want in zip(sample.kp, sample.ki, expected):
            col = int((kp - x0) / (x1 - x0) * cols)
            row = int((ki - y0) / (y1 - y0) * rows)
            assert values[row, col] == pytest.approx(want, rel=1e-9, abs=1e-12)
        assert np.isfinite(values).sum() == sample.n  # one cell per pair, none twice
        worst = float(np.max(np.abs(expected)))
        assert image.norm.vmax == pytest.approx(worst) and image.norm.vmin == pytest.approx(-worst)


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
    one_d = [t for t in texts if t.startswith("1-D model") and "Pareto-optimal front" in t]
    assert len(one_d) == 1, texts
    assert not any("sample" in t for t in texts), texts
    assert any("MuJoCo gripper, the same grid" in t for t in texts)
    assert not any("sample" in ax.get_title(loc="left") for ax in fig.axes)
    assert not missing_from_legends(fig) and not legend_overlaps(fig)
    # a true sample keeps its own 1-D front
    fig = build_models_front(*fronts, title="t", note="n")
    texts = [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().texts]
    assert len([t for t in texts if t.startswith("1-D model") and "Pareto-optimal" in t]) == 2
