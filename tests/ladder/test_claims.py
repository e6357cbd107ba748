"""The claims table against hand-built results whose answers are known by construction.

The reference rung is built to satisfy every claim of the paper (the stop pattern of Figs.
3, 4 and 7, MPI at PI's MNF with half its TSD, an arc inside Fig. 15's rectangle); a
second rung breaks each claim on purpose. Each verdict, count and measure is then what
the construction says, computed here by hand.
"""

import math

import numpy as np
import pytest

from slipmj.errors import InputError
from slipmj.ladder import claims
from slipmj.ladder.claims import Runs, front_gap

KP = np.array([10.0, 20.0, 30.0, 55.0, 100.0])
KI = np.array([10.0, 20.0, 30.0, 140.0])


def _grid():
    kp, ki = np.meshgrid(KP, KI, indexing="ij")
    return kp.ravel(), ki.ravel()


PAPER_PI_STOPS = {(10.0, 30.0), (10.0, 20.0), (10.0, 140.0)}


def _stopped(kp, ki, stops):
    return np.array([(a, b) in stops for a, b in zip(kp, ki)])


def _paper_rung():
    """PI: MNF = K_P + K_I / 10 (N), TSD = 10 (1 + K_I / 140) / MNF (m): larger K_I costs
    slip, so many pairs lie behind the front. MPI: the same MNF, TSD = 1 / MNF: every
    pair on one front, below PI's; every MPI run stops."""
    kp, ki = _grid()
    mnf = kp + ki / 10.0
    pi = Runs(kp, ki, mnf, 10.0 * (1 + ki / 140.0) / mnf, _stopped(kp, ki, PAPER_PI_STOPS))
    mpi = Runs(kp, ki, mnf.copy(), 1.0 / mnf, np.ones(kp.size, bool))
    return pi, mpi


def _epsilon_brute_force(found: Runs, reference: Runs) -> float:
    """max over the reference front's p of min over found q of max(q_m/p_m, q_s/p_s)."""
    front = reference.points()[reference.front()]
    q = found.points()
    return max(float(np.min(np.maximum(q[:, 0] / m, q[:, 1] / s))) for m, s in front)


def _by_claim(rows):
    return {r.claim: r for r in rows}


FIG3 = "fig3: PI K_I=30, stops for K_P in"
FIG4 = "fig4: PI K_P=10, stops for K_I in"
FIG7 = "fig7: MPI K_P=10, stops for K_I in"
DOMINATES = "fig8: MPI front dominates PI's (epsilon of MPI vs PI front)"
CLUSTER = "fig8: median front gap ln D, MPI < PI (PI / MPI)"
FIG15 = "fig15: MPI Pareto gains in MNF<=40 N, TSD<=0.05 m"


def test_the_paper_rung_passes_every_claim():
    pi, mpi = _paper_rung()
    rows = _by_claim(claims.claim_rows("L0", pi, mpi, pi, mpi))
    for claim in (FIG3, FIG4, FIG7, DOMINATES, CLUSTER, FIG15):
        assert rows[claim].verdict == "pass", (claim, rows[claim])
    assert rows[FIG3].value == "{10}"
    assert rows[FIG4].value == "{20, 30}"
    assert rows[FIG7].value == "{10, 20, 30}"
    assert float(rows[DOMINATES].value) == pytest.approx(_epsilon_brute_force(mpi, pi), rel=1e-5)
    # MPI's TSD = 1 / MNF is inside TSD <= 0.05 m from MNF = 20 N: MNF in [20, 40] N holds
    # K_P 10 / K_I 140 (24), K_P 20 with every K_I (21-34), K_P 30 with K_I 10-30 (31-33)
    assert rows[FIG15].value == "8 gains"
    assert rows["MPI: least MNF with TSD <= 5 cm"].value.startswith("21 N")
    assert rows["MPI: share of L0's Pareto gains still Pareto"].value == "1"


def test_a_broken_rung_fails_each_claim():
    pi0, mpi0 = _paper_rung()
    kp, ki = pi0.kp, pi0.ki
    # PI 20/30 stops too (Fig. 3), K_P 10 / K_I 20 does not (Fig. 4); PI is now tight
    stops = (PAPER_PI_STOPS - {(10.0, 20.0)}) | {(20.0, 30.0)}
    pi = Runs(kp, ki, pi0.mnf, 1.0 / pi0.mnf, _stopped(kp, ki, stops))
    # MPI: K_P 10 / K_I 10 does not stop (Fig. 7); twice the old PI's spread slip, so its
    # front is behind PI's (Fig. 8), spread (clustering) and never within 0.05 m (Fig. 15)
    stopped = np.ones(kp.size, bool)
    stopped[mpi0.index(10.0, 10.0)] = False
    mpi = Runs(kp, ki, pi0.mnf, 2 * pi0.tsd, stopped)
    rows = _by_claim(claims.claim_rows("Lx", pi, mpi, pi0, mpi0))
    for claim in (FIG3, FIG4, FIG7, DOMINATES, CLUSTER, FIG15):
        assert rows[claim].verdict == "fail", (claim, rows[claim])
    assert (rows[FIG3].value, rows[FIG3].reference) == ("{10, 20}", "{10}")
    assert rows[FIG7].value == "{20, 30}"
    eps = float(rows[DOMINATES].value)
    assert eps == pytest.approx(_epsilon_brute_force(mpi, pi), rel=1e-5) and eps > 1
    assert rows[FIG15].value == "0 gains"
    assert rows["MPI: least MNF with TSD <= 5 cm"].value.startswith("nan")


def test_share_of_l0_pareto_gains_by_hand():
    """L0's MPI front holds all 20 pairs; on the rung K_P = 100's four pairs slip 100 times
    more (dominated by K_P = 10, K_I = 10: 11 N, 0.09 m), the rest stay: 16 / 20."""
    pi, mpi = _paper_rung()
    worse = Runs(
        mpi.kp, mpi.ki, mpi.mnf, np.where(mpi.kp == 100, 100.0, 1.0) / mpi.mnf, mpi.stopped
    )
    row = _by_claim(claims.claim_rows("Ly", pi, worse, pi, mpi))[
        "MPI: share of L0's Pareto gains still Pareto"
    ]
    assert row.value == "0.8"


def test_front_gap_closed_forms():
    """Front {(1, 1)}: (2, 2) is ln 2 behind, (4, 1.5) ln 1.5, (1, 3) 0 (equal MNF:
    no factor shrinks both), the front point itself 0."""
    pts = np.array([[1.0, 1.0], [2.0, 2.0], [4.0, 1.5], [1.0, 3.0], [np.nan, 1.0]])
    gap = front_gap(pts)
    np.testing.assert_allclose(gap[:4], [0.0, math.log(2.0), math.log(1.5), 0.0], atol=1e-15)
    assert math.isnan(gap[4])


def test_clustering_measure_is_the_median_front_gap():
    """The paper rung: MPI all on its front (gap 0); PI's median gap is the brute-force
    median of ln D over its pairs."""
    pi, mpi = _paper_rung()
    row = _by_claim(claims.claim_rows("Lx", pi, mpi, pi, mpi))[CLUSTER]
    pi_gap, mpi_gap = (float(x) for x in row.value.split(" / "))
    pts = pi.points()
    front = pts[pi.front()]
    by_hand = [-math.log(min(max(r[0] / p[0], r[1] / p[1]) for r in front)) for p in pts]
    assert mpi_gap == 0.0
    assert pi_gap == pytest.approx(float(np.median(by_hand)), rel=1e-3) and pi_gap > 0


def test_explaining_quantities_are_nan_where_absent_and_creep_from_the_trapezoid():
    """creep_speed = |v0 - 2 (tsd - tsd_euler) / dt| of the stopped runs."""
    pi, mpi = _paper_rung()
    dt = 1e-3
    v_end = np.linspace(0.0, 0.04, pi.kp.size)
    euler = pi.tsd - 0.5 * dt * (1.0 - v_end)  # the trapezoid's offset from Euler's slip
    stop = np.where(pi.stopped, 2.0, np.nan)
    creeping = Runs(
        pi.kp,
        pi.ki,
        pi.mnf,
        pi.tsd,
        pi.stopped,
        {"tsd_euler": euler, "timestep": dt},
        stop_time=stop,
        duration=10.0,
    )
    # the creep after a stop at 2 s of a 10 s run: 8 s at the end speed
    np.testing.assert_allclose(
        creeping.creep_slip()[pi.stopped], 8.0 * v_end[pi.stopped], atol=1e-11
    )
    got = creeping.creep_speed()
    np.testing.assert_allclose(got[pi.stopped], v_end[pi.stopped], atol=1e-12)
    assert np.all(np.isnan(got[~pi.stopped]))
    rows = _by_claim(claims.claim_rows("Lx", creeping, mpi, pi, mpi))
    assert rows["PI: median max_rotation"].value == "nan"
    assert float(rows["PI: median creep_speed"].value) == pytest.approx(
        float(np.median(v_end[pi.stopped])), rel=1e-3
    )


def test_tables_and_refusals():
    pi, mpi = _paper_rung()
    rows = claims.ladder_rows({"L0": {"pi": pi, "mpi": mpi}, "L1": {"pi": pi, "mpi": mpi}})
    csv_text = claims.to_csv(rows)
    assert csv_text.splitlines()[0] == ",".join(claims.COLUMNS)
    assert len(csv_text.splitlines()) == 1 + len(rows)
    assert claims.to_markdown(rows).count("\n") == 2 + len(rows)
    with pytest.raises(InputError, match="reference rung L0"):
        claims.ladder_rows({"L1": {"pi": pi, "mpi": mpi}})
    with pytest.raises(InputError, match="expected pi and mpi"):
        claims.ladder_rows({"L0": {"pi": pi}})
    other = Runs(pi.kp[:-1], pi.ki[:-1], pi.mnf[:-1], pi.tsd[:-1], pi.stopped[:-1])
    with pytest.raises(InputError, match="reference rung's gains"):
        claims.claim_rows("Lx", other, mpi, pi, mpi)
