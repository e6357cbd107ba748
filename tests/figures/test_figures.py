"""Every experiment's figures, measured as a reader would see them.

Each experiment file runs on a reduced grid (1-D model), its figures are built, laid out
on the Agg canvas and checked: the paper's panels are all there with the quantities the
paper's captions give them, every data axes is labelled with units, every labelled curve
is in a legend, and no legend covers data (window extents against display coordinates;
:mod:`figure_checks`). The checks themselves are shown to fail on figures that break
each rule.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from figure_checks import (
    duplicated_panels,
    legend_overlaps,
    missing_from_legends,
    panels,
    solid_blocks,
    unlabelled_axes,
)
from helpers import EXPERIMENTS, small_grid

from slipmj.core.pareto import quantize
from slipmj.experiments import catalog, schema
from slipmj.experiments.plan import RunPlan
from slipmj.experiments.runner import run_experiment
from slipmj.figures import experiment as figures
from slipmj.figures.canvas import legend_outside, new_figure

FILES = sorted(EXPERIMENTS.glob("*.yaml"))
#: Enough gains for fronts with ties and several K_I per K_P, small enough to be quick;
#: 3 s runs (every MPI run has stopped by 1.6 s).
REDUCED = small_grid(10, 15)
#: Noisy sweeps run the piecewise-exact solver, 100 times the closed form's cost per pair,
#: but on a coarser grid their gain panels' bars grow into solid blocks that the figure
#: checks (rightly) refuse, so they take the same grid.
REDUCED_NOISY = REDUCED
#: A robust run's pareto.png draws the worst case, whose MPI front ties whole columns of
#: K_I: with 10 values of K_P each bar is a tenth of the panel wide, a block the checks
#: (rightly) refuse; the paper grid's 91 make each a hairline, 19 half as wide as 10.
REDUCED_ROBUST = ["sweep.kp.num=19", "sweep.ki.num=15", "duration=3"]


def _reduced(path: Path) -> list[str]:
    if "time_response" in path.read_text():
        return []
    exp = schema.load(path)
    if exp.uncertainty is not None:
        return REDUCED_ROBUST
    return REDUCED_NOISY if exp.plant.noise_psd > 0 else REDUCED


#: The paper's panels (from its captions): letter -> (words of the x label, of the y label).
PAPER_PANELS = {
    "time_response": {
        "a": ("time", "slip velocity"),
        "b": ("time", "slip distance"),
        "c": ("time", "normal force"),
        "d": ("TSD", "MNF"),
    },  # Figs. 3, 4, 7
    "pareto": {"a": ("TSD", "MNF"), "b": ("K_P", "K_I")},  # Figs. 5, 8
    "gains_vs_objectives": {"a": ("MNF", "K_"), "b": ("TSD", "K_")},  # Figs. 6, 9
    "fronts": {"a": ("TSD", "MNF"), "b": ("K_P", "K_I")},  # Figs. 10-14
    "feasible": {"": ("TSD", "MNF")},  # Fig. 15
}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """(experiment, groups) of every experiment file, computed once."""
    out = {}
    for path in FILES:
        exp = schema.load(path, _reduced(path))
        exp = exp.replace(snapshots=None)
        outcome = run_experiment(exp, tmp_path_factory.mktemp(path.stem), figures=False)
        out[path.stem] = (exp, outcome.groups)
    return out


# The robust figure needs the set's member runs: slipmj.experiments.robust_run draws it
# (tests/cli/test_cli_robust.py checks the run's picture).
CASES = [
    (p.stem, name)
    for p in FILES
    for name in schema.load(p).figures
    if not catalog.BY_NAME[name].takes_experiment
]


@pytest.fixture(scope="module")
def built(runs):
    """Every figure of every experiment, built and laid out once."""
    out = {}
    for stem, name in CASES:
        exp, groups = runs[stem]
        fig = catalog.BY_NAME[name].build(exp, groups)
        fig.canvas.draw()
        out[(stem, name)] = fig
    return out


def _words(label: str) -> str:
    return label.replace("$", "").replace("{", "").replace("}", "")


@pytest.mark.parametrize("stem, name", CASES, ids=[f"{s}-{n}" for s, n in CASES])
def test_figure_a_reader_can_trust(built, runs, stem, name):
    fig = built[(stem, name)]
    exp = runs[stem][0]
    found = panels(fig)
    for letter, (xword, yword) in PAPER_PANELS[name].items():
        axes = [
            ax
            for ax in fig.axes
            if (
                re.match(rf"^{letter}\d*\) ", ax.get_title(loc="left"))
                if letter
                else ax.get_title(loc="left")
                and not re.match(r"^([a-z]\)|extra:)", ax.get_title(loc="left"))
            )
        ]
        assert axes, f"{stem}/{name}: panel {letter or '(unlettered)'}) is missing: {found}"
        assert any(
            xword in _words(ax.get_xlabel()) and yword in _words(ax.get_ylabel()) for ax in axes
        ), f"{stem}/{name}: panel {letter}) should plot {yword} against {xword}"
    if len(RunPlan.of(exp).controllers) > 1:
        assert found.get("extra"), f"{stem}/{name}: the second controller's panels are extra"
    letters = set(found) - {"extra", ""}
    assert letters <= set(PAPER_PANELS[name]), f"{stem}/{name}: letters the paper lacks: {letters}"
    assert not unlabelled_axes(fig), unlabelled_axes(fig)
    assert fig.legends or any(ax.get_legend() for ax in fig.axes), f"{stem}/{name}: no legend"
    assert not missing_from_legends(fig), missing_from_legends(fig)
    assert not legend_overlaps(fig), legend_overlaps(fig)
    assert not duplicated_panels(fig), f"{stem}/{name}: {duplicated_panels(fig)} twice"
    assert not solid_blocks(fig), solid_blocks(fig)
    assert fig.get_suptitle(), f"{stem}/{name}: no title"


def _caption(fig) -> str:
    label = fig._supxlabel  # the caption (slipmj.figures.canvas.caption)
    return " ".join(label.get_text().split()) if label is not None else ""


@pytest.mark.parametrize("stem, name", CASES, ids=[f"{s}-{n}" for s, n in CASES])
def test_the_caption_states_the_deviations(built, runs, stem, name):
    text = _words(_caption(built[(stem, name)]))
    assert "9.81" in text and "slipmj's choice" in text
    assert "a correction" in text and "|m g + f_d|".replace(" ", "") in text.replace(" ", "")
    exp = runs[stem][0]
    if exp.kind.value == "sweep":  # the grid the figure was computed on
        assert f"K_P step {exp.kp.values[1] - exp.kp.values[0]:g} N s/m" in text
    if name == "gains_vs_objectives":
        assert "caption" in text and "other way round" in text


def test_time_responses_show_every_run_settled(built, runs):
    """Fig. 3: K_P = 30 never stops; its slip at the right edge is its TSD (within 0.5 %),
    and every time panel has the same range."""
    fig = built[("fig03_pi_kp", "time_response")]
    (group,) = runs["fig03_pi_kp"][1]
    r = group.result
    time_axes = [ax for ax in fig.axes if "time" in ax.get_xlabel()]
    assert len(time_axes) == 3 and len({ax.get_xlim() for ax in time_axes}) == 1
    t_end = time_axes[0].get_xlim()[1]
    k = np.searchsorted(r.t, t_end) - 1
    assert np.all(r.slip[:, k] >= 0.995 * r.tsd), (r.slip[:, k], r.tsd)
    assert np.isnan(r.stop_time[2]) and r.kp[2] == 30  # the run that never stops


def test_fig07_panels_compare_on_one_time_range(built):
    fig = built[("fig07_mpi_ki", "time_response")]
    ranges = {ax.get_xlim() for ax in fig.axes if "time" in ax.get_xlabel()}
    assert len(ranges) == 1, ranges


def test_fig15_rectangle_has_no_made_up_edge_and_counts_distinct_points(built, runs):
    fig = built[("fig15_mpi_feasible", "feasible")]
    exp, (group,) = runs["fig15_mpi_feasible"]
    (ax,) = [a for a in fig.axes if a.collections]
    (shade,) = [c for c in ax.collections if "feasible rectangle" in c.get_label()]
    x, y = shade.get_paths()[0].vertices.T
    assert x.min() == pytest.approx(ax.get_xlim()[0]), "the rectangle reaches the left edge"
    assert x.max() == pytest.approx(exp.bounds.max_slip)
    assert y.max() == pytest.approx(exp.bounds.max_force) and y.min() == 0
    # count the feasible distinct points independently of the figure code
    r, f = group.result, group.front
    inside = f[(r.mnf[f] <= exp.bounds.max_force) & (r.tsd[f] <= exp.bounds.max_slip)]
    distinct = {tuple(p) for p in quantize(np.column_stack([r.mnf, r.tsd])[inside]).tolist()}
    title = ax.get_title(loc="left")
    assert f"{len(distinct):,} feasible distinct points ({inside.size:,} gain pairs)" in title


def test_fronts_draw_ties_as_intervals(built, runs):
    """Fig. 10 b): one panel per variation; bars, not one marker per tied pair."""
    fig = built[("fig10_mpi_v0", "fronts")]
    exp, groups = runs["fig10_mpi_v0"]
    b_panels = [ax for ax in fig.axes if re.match(r"^b\d\) MPI, ", ax.get_title(loc="left"))]
    assert [ax.get_title(loc="left").split(":")[0] for ax in b_panels] == [
        f"b{i + 1}) MPI, {c.label}" for i, c in enumerate(RunPlan.of(exp).cases)
    ]
    for ax, g in zip(b_panels, groups):
        bars = ax.collections[0]
        assert len(bars.get_paths()) < g.front.size, "tied pairs share a bar"


FRONTS = [s for s, n in CASES if n == "fronts"]
GAINS = [s for s, n in CASES if n == "gains_vs_objectives"]


@pytest.mark.parametrize("stem", FRONTS)
def test_the_extra_panel_of_the_fronts_is_an_excess_a_reader_can_read(built, runs, stem):
    """Figs. 10-16's top-right panel: solid lines (a dash-dot over a sawtooth of a few %
    read as hatching), an axis that says excess in %, the reference at 0, the panel in
    the caption, and its numbers the brute-force least MNF of every gain pair whose TSD
    is within the bound, against the reference's."""
    fig = built[(stem, "fronts")]
    exp, groups = runs[stem]
    extra = [ax for ax in fig.axes if "extra force needed" in ax.get_title(loc="left")]
    by_controller = figures._by_controller(groups)  # the panels' order
    assert len(extra) == len(by_controller), [ax.get_title(loc="left") for ax in fig.axes]
    assert "Top right (extra)" in " ".join(fig._supxlabel.get_text().split())
    for ax, (_, mine) in zip(extra, by_controller):
        label = ax.get_ylabel()
        assert label.startswith("excess of least MNF over ") and label.endswith("(%)"), label
        assert {line.get_linestyle() for line in ax.lines} == {"-"}
        ref_line = [ln for ln in ax.lines if "(the reference: 0 %)" in ln.get_label()]
        assert len(ref_line) == 1 and not np.any(np.asarray(ref_line[0].get_ydata(), float))
        ref = figures._nominal(catalog.view_of(exp), mine)
        for g in mine:
            if g is ref:
                continue
            (line,) = [ln for ln in ax.lines if ln.get_label() == (g.label or "nominal")]
            x, y = (np.asarray(v, float) for v in line.get_data())
            for k in np.linspace(0, x.size - 1, 7).astype(int):
                least = g.result.mnf[g.result.tsd <= x[k]].min()
                least_ref = ref.result.mnf[ref.result.tsd <= x[k]].min()
                assert y[k] == pytest.approx(100 * (least / least_ref - 1), rel=1e-9, abs=1e-9)


@pytest.mark.parametrize("stem", GAINS)
def test_gain_plots_tell_every_glyph_apart(built, stem):
    """Figs. 6 and 9: one legend entry per glyph (Fig. 6 had two identical ones), and a
    tied set's lowest and highest K_I differ in colour, not only in fill (filled and open
    of one colour merged into a solid band in a2/b2)."""
    fig = built[(stem, "gains_vs_objectives")]
    for ax in fig.axes:
        legend = ax.get_legend()
        if legend is None:
            continue
        texts = [t.get_text() for t in legend.get_texts()]
        assert len(set(texts)) == len(texts), texts
        glyphs = [
            (h.get_marker(), str(h.get_color()), str(h.get_markerfacecolor()), h.get_linestyle())
            for h in legend.legend_handles
            if hasattr(h, "get_marker")
        ]
        assert len(set(glyphs)) == len(glyphs), glyphs
    from matplotlib.colors import to_rgb

    pairs = 0
    for ax in fig.axes:
        low = [ln for ln in ax.lines if "lowest (or only)" in ln.get_label()]
        high = [ln for ln in ax.lines if "highest $K_I$ of a tied set" in ln.get_label()]
        for lo, hi in zip(low, high):
            fill = np.array(to_rgb(lo.get_markerfacecolor()))
            edge = np.array(to_rgb(hi.get_markeredgecolor()))
            assert np.linalg.norm(fill - edge) > 0.4, (fill, edge)
            pairs += 1
    assert pairs or stem == "fig06_pi_pareto_gains", "MPI's tied sets are drawn"


def test_mpi_ties_where_its_force_holds_kp_v0_as_the_caption_says(built, runs):
    """The caption's reason for MPI's ties, checked on every tied set of Fig. 9's MPI
    front: its MNF is K_P v0 (the PI output's value at t = 0) and each K_I of it makes
    the PI output fall from t = 0, K_I v0 < K_P (mu K_P v0 - m g - f_d) / m."""
    from slipmj.figures import gains as tied

    exp, groups = runs["fig09_mpi_pareto_gains"]
    (g,) = [g for g in groups if g.controller.name == "mpi"]
    p = g.case.plant
    iv = tied.intervals(g.result, g.front)
    wide = iv.count > 1
    assert wide.sum() > 3, "MPI ties whole ranges of K_I"
    assert iv.mnf[wide] == pytest.approx(iv.kp[wide] * p.v0, rel=1e-9)
    falls = (
        iv.ki_hi[wide] * p.v0 < iv.kp[wide] * (p.mu * iv.kp[wide] * p.v0 - p.driving_force) / p.mass
    )
    assert falls.all(), iv.kp[wide][~falls]
    text = " ".join(
        built[("fig09_mpi_pareto_gains", "gains_vs_objectives")]._supxlabel.get_text().split()
    )
    assert "Why MPI ties" in text and "$f_n = K_P v_0$" in text


# -- the checks catch what they are meant to catch ----------------------------------------


def _broken(*, legend_loc="center", xlabel="time $t$ (s)", ylabel="slip $v$ (m/s)"):
    fig, ax = new_figure(figsize=(4, 3))
    t = np.linspace(0, 1, 200)
    ax.plot(t, np.sin(6 * t), label="sin")
    ax.plot(t, np.cos(6 * t), label="cos")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title("a) test", loc="left")
    if legend_loc == "outside":
        legend_outside(ax, where="right")
    elif legend_loc is not None:
        ax.legend(loc=legend_loc)
    return fig


def test_checks_fail_on_a_legend_over_data():
    assert legend_overlaps(_broken(legend_loc="center"))
    assert not legend_overlaps(_broken(legend_loc="outside"))


def test_checks_fail_on_a_missing_legend_or_label():
    assert missing_from_legends(_broken(legend_loc=None)) == ["sin", "cos"]
    assert unlabelled_axes(_broken(xlabel="")) == ["'a) test': no x label"]
    assert unlabelled_axes(_broken(ylabel="slip")) == ["'a) test': y label 'slip' has no unit"]


def test_checks_fail_on_a_missing_panel():
    assert panels(_broken()) == {"a": ["a) test"]}


def test_a_feasible_figure_of_several_variations_keeps_its_width(tmp_path):
    """With several variations (a ladder's rungs) each verdict has its own title line:
    on one line eight rungs made the saved picture 4,330 px wide for its 1,140 and
    collapsed its axes. The picture keeps about the width the figure asks for."""
    from PIL import Image

    from slipmj.figures.canvas import save_figure

    exp = schema.load(
        EXPERIMENTS / "fig10_mpi_v0.yaml",
        [*REDUCED, "figures=[feasible]", "bounds.max_force=40", "bounds.max_slip=0.05"],
    )
    outcome = run_experiment(exp, tmp_path / "run", figures=False)
    fig = figures.build_feasible(catalog.view_of(exp), outcome.groups)
    width_px = fig.get_size_inches()[0] * 120
    saved = Image.open(save_figure(fig, tmp_path / "f.png", dpi=120)).size[0]
    assert saved <= 1.1 * width_px, (saved, width_px)
    (ax,) = [a for a in fig.axes if a.collections]
    lines = ax.get_title(loc="left").split("\n")
    assert len(outcome.groups) > 1 and len(lines) == 1 + len(outcome.groups), lines
    for g, line in zip(outcome.groups, lines[1:]):
        assert line.startswith(f"{g.label}: "), line
    # the figure grows with its lines: the data keep at least a third of its height
    assert ax.get_position().height > 1 / 3, ax.get_position()
