"""The ladder figure: one panel per controller with every rung's front, checked like every
figure (labels with units, legends that explain and do not cover data), from hand-built
groups (no simulation): three rungs, a 3 x 3 grid each; on the last, gain pairs with K_I =
10 drop their object (an outcome of its own: off the fronts, counted in the last panel)."""

import numpy as np
from figure_checks import legend_overlaps, missing_from_legends, panels, unlabelled_axes

from slipmj.core.controllers import Controller
from slipmj.core.groups import Group
from slipmj.core.results import RunResult
from slipmj.experiments.catalog import BY_NAME as FIGURES
from slipmj.experiments.plan import RunPlan
from slipmj.experiments.schema import load
from slipmj.figures.ladder import rung_caption
from slipmj.ladder.rungs import BY_NAME
from tests.helpers import REPO

SOFT = REPO / "experiments" / "ladder" / "ladder_soft.yaml"


def _groups(exp, gains=None):
    kp, ki = RunPlan.of(exp).gains if gains is None else gains
    out = []
    for case in RunPlan.of(exp).cases:
        for k, ctrl in enumerate(RunPlan.of(exp).controllers):
            mnf = kp + ki / 10.0 + case.index
            tsd = (1.0 + k + case.index) / mnf
            n = kp.size
            drops = (ki == 10.0) & (case.value == "L3-jaws")
            result = RunResult(
                Controller.of(ctrl),
                kp,
                ki,
                mnf,
                tsd,
                np.full(n, np.nan),
                np.ones(n, bool),
                np.zeros(n, bool),
                "hand-built",
                exp.duration,
                extras={"dropped": drops},
            )
            out.append(Group.of(case, ctrl, result))
    return out


def test_every_rung_front_in_one_figure_a_reader_can_trust():
    exp = load(SOFT, ["sweep.kp=[10, 55, 100]", "sweep.ki=[10, 30, 500]"])
    fig = FIGURES["ladder"].build(exp, _groups(exp))
    titles = panels(fig)["extra"]
    assert len(titles) == 3 and "PI" in titles[0] and "MPI" in titles[1]
    assert "drops" in titles[2]
    groups = _groups(exp)
    for j, ax in enumerate(fig.axes[:2]):  # one front per rung, named in the legend
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        assert [x.split(" ")[0] for x in labels] == ["L0", "L1", "L3-jaws"]
        assert "3 of 9 dropped" in labels[2] and "dropped" not in labels[0]
        assert len(ax.lines) == 3
        # the dropped pairs are on no front: L3-jaws' front has only K_I 30 and 500
        jaws = [g for g in groups if g.label == "L3-jaws"][j]
        assert set(jaws.result.ki[jaws.front]) <= {30.0, 500.0}
    bars = fig.axes[2]
    widths = [round(p.get_width(), 6) for p in bars.patches]
    assert widths == [1.0, 1.0, round(6 / 9, 6)] * 2  # PI's three rungs, then MPI's
    assert [t.get_text() for t in bars.get_yticklabels()] == ["L0", "L1", "L3-jaws"]
    assert " 3 dropped" in [t.get_text() for t in bars.texts]
    assert not unlabelled_axes(fig), unlabelled_axes(fig)
    assert not missing_from_legends(fig), missing_from_legends(fig)
    assert not legend_overlaps(fig), legend_overlaps(fig)
    text = " ".join(fig._supxlabel.get_text().split())
    for name in ("L0", "L1", "L3-jaws"):
        assert f"{name}: {BY_NAME[name].deciding}" in text
    assert "1e5 N/m" in text and "0.25 ms" in text and "9.81" in text
    assert rung_caption(["L0"]) == f"Rungs: L0: {BY_NAME['L0'].deciding}."


def test_a_searchs_ladder_figure_says_its_gains_were_searched():
    """From ``ladder_search.yaml``: the caption names the search (budget, seed, the box)
    instead of a sub-grid's values, and the drops panel counts the searched pairs."""
    exp = load(REPO / "experiments" / "ladder" / "ladder_search.yaml", ["vary.rung=[L0, L3-jaws]"])
    rng = np.random.default_rng(3)
    gains = (10 + 90 * rng.random(7), np.append(10 + 490 * rng.random(6), 10.0))
    fig = FIGURES["ladder"].build(exp, _groups(exp, gains))
    text = " ".join(fig._supxlabel.get_text().split())
    assert "found by a search on each rung and controller (900 simulations each, seed 0)" in text
    assert "K_P 10-100 N s/m, K_I 10-500 N/m" in text and "sub-grid" not in text
    assert "drops" in panels(fig)["extra"][2] and "searched gain pairs" in panels(fig)["extra"][2]
    assert " 1 dropped" in [t.get_text() for t in fig.axes[2].texts]  # K_I 10 on L3-jaws
    assert not missing_from_legends(fig), missing_from_legends(fig)
    assert not legend_overlaps(fig), legend_overlaps(fig)
