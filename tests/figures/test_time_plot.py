"""``slipmj simulate --plot``'s figure: a title with lag and noise, plain tick labels on
panel d when two models agree to 1e-7, and panel d's markers in the legend."""

from __future__ import annotations

import dataclasses

from figure_checks import legend_overlaps, missing_from_legends

from slipmj import simulation
from slipmj.core.plant import Plant
from slipmj.figures import captions
from slipmj.figures.runs import build_time_plot


def test_two_models_that_agree_get_plain_ticks_and_keyed_markers():
    one_d = simulation.simulate("1d", "mpi", 20.0, 30.0, Plant(), 1.0, record=True)
    # a stand-in for MuJoCo: TSD 1e-7 m more, as `simulate --backend mujoco` gave
    other = dataclasses.replace(one_d, tsd=one_d.tsd + 1e-7)
    fig = build_time_plot([("MuJoCo", other), ("1-D", one_d)], title="t")
    fig.canvas.draw()
    (ax_d,) = [ax for ax in fig.axes if ax.get_title(loc="left").startswith("d) ")]
    for axis in (ax_d.xaxis, ax_d.yaxis):
        assert axis.get_major_formatter().get_offset() == "", "no offset notation"
    lo, hi = ax_d.get_xlim()
    assert hi - lo >= 2 * 0.02 * float(one_d.tsd[0]) * 0.999, "a readable span"
    texts = [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().texts]
    assert "MuJoCo: MNF and TSD (d), colour: its gains" in texts
    assert "1-D: MNF and TSD (d), colour: its gains" in texts
    assert not missing_from_legends(fig) and not legend_overlaps(fig)


def test_the_title_names_lag_and_noise():
    plain = captions.headline(Plant())
    assert plain.endswith("no lag, no noise"), plain
    lagged = captions.headline(
        Plant(tau=0.05, lag_start="command", noise_psd=1e-4, noise_dt=0.01, seed=3)
    )
    assert "lag T_act = 0.05 s from the first command" in lagged
    assert "noise PSD 0.0001 held 0.01 s, seed 3" in lagged
    assert "from zero force" in captions.headline(Plant(tau=0.1))
