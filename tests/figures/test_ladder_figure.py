"""The ladder figure: one panel per controller with every rung's front, checked like every
figure (labels with units, legends that explain and do not cover data), from hand-built
groups (no simulation): two rungs, a 3 x 3 grid each."""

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


def _groups(exp):
    kp, ki = RunPlan.of(exp).gains
    out = []
    for case in RunPlan.of(exp).cases:
        for k, ctrl in enumerate(RunPlan.of(exp).controllers):
            mnf = kp + ki / 10.0 + case.index
            tsd = (1.0 + k + case.index) / mnf
            n = kp.size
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
            )
            out.append(Group.of(case, ctrl, result))
    return out


def test_every_rung_front_in_one_figure_a_reader_can_trust():
    exp = load(SOFT, ["sweep.kp=[10, 55, 100]", "sweep.ki=[10, 30, 500]"])
    fig = FIGURES["ladder"].build(exp, _groups(exp))
    titles = panels(fig)["extra"]
    assert len(titles) == 2 and "PI" in titles[0] and "MPI" in titles[1]
    for ax in fig.axes:  # one front per rung, named in the legend
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        assert [x.split(" ")[0] for x in labels] == ["L0", "L1", "L3-jaws"]
        assert len(ax.lines) == 3
    assert not unlabelled_axes(fig), unlabelled_axes(fig)
    assert not missing_from_legends(fig), missing_from_legends(fig)
    assert not legend_overlaps(fig), legend_overlaps(fig)
    text = " ".join(fig._supxlabel.get_text().split())
    for name in ("L0", "L1", "L3-jaws"):
        assert f"{name}: {BY_NAME[name].deciding}" in text
    assert "1e5 N/m" in text and "0.25 ms" in text and "9.81" in text
    assert rung_caption(["L0"]) == f"Rungs: L0: {BY_NAME['L0'].deciding}."
