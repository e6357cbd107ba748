"""The claims table against hand-built results whose answers are known by construction.

The reference rung is built to satisfy every claim of the paper (the stop pattern of Figs.
3, 4 and 7, MPI at PI's MNF with half its TSD, an arc inside Fig. 15's rectangle); a
second rung breaks each claim on purpose. Each verdict, count and measure is then what
the construction says, computed here by hand.
"""

import csv
import io
import math

import numpy as np
import pytest

from slipmj.errors import InputError
from slipmj.ladder import claims
from slipmj.ladder.claims import Runs, front_gap

BOUNDS = claims.Bounds(max_force=40.0, max_slip=0.05)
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
    rows = _by_claim(claims.claim_rows("L0", pi, mpi, pi, mpi, BOUNDS))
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
    rows = _by_claim(claims.claim_rows("Lx", pi, mpi, pi0, mpi0, BOUNDS))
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
    row = _by_claim(claims.claim_rows("Ly", pi, worse, pi, mpi, BOUNDS))[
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
    row = _by_claim(claims.claim_rows("Lx", pi, mpi, pi, mpi, BOUNDS))[CLUSTER]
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
    rows = _by_claim(claims.claim_rows("Lx", creeping, mpi, pi, mpi, BOUNDS))
    assert rows["PI: median max_rotation"].value == "nan"
    assert float(rows["PI: median creep_speed"].value) == pytest.approx(
        float(np.median(v_end[pi.stopped])), rel=1e-3
    )


def test_tables_and_refusals():
    pi, mpi = _paper_rung()
    both = {"L0": {"pi": pi, "mpi": mpi}, "L1": {"pi": pi, "mpi": mpi}}
    rows = claims.ladder_rows(both, bounds=BOUNDS)
    versions = {"mujoco": "4.2.0", "slipmj": "0.2.0", "numpy": "2", "python": "3.11"}
    csv_text = claims.to_csv(rows, versions)
    lines = csv_text.splitlines()
    assert lines[0] == ",".join(claims.COLUMNS)
    assert len(lines) == 1 + len(rows)
    assert lines[1].endswith(",not checked,L0,4.2.0,0.2.0")
    md = claims.to_markdown(rows, versions, bounds=BOUNDS)
    assert "Computed with MuJoCo 4.2.0, slipmj 0.2.0" in md
    assert "No solver check in this run" in md and "none of these is a finding yet" in md
    assert md.count("\n| L") == len(rows)  # one table line per row
    with pytest.raises(InputError, match="reference rung L0"):
        claims.ladder_rows({"L1": {"pi": pi, "mpi": mpi}})
    with pytest.raises(InputError, match="expected pi and mpi"):
        claims.ladder_rows({"L0": {"pi": pi}})
    other = Runs(pi.kp[:-1], pi.ki[:-1], pi.mnf[:-1], pi.tsd[:-1], pi.stopped[:-1])
    with pytest.raises(InputError, match="reference rung's gains"):
        claims.claim_rows("Lx", other, mpi, pi, mpi)


def _without(runs: Runs, keep: np.ndarray) -> Runs:
    return Runs(runs.kp[keep], runs.ki[keep], runs.mnf[keep], runs.tsd[keep], runs.stopped[keep])


def test_a_claim_whose_gains_the_grid_lacks_is_not_testable():
    """Fig. 4 and 7 need K_I 10, 20 and 30 at K_P 10, Fig. 3 K_P 10, 20, 30 at K_I 30: a
    sub-grid without K_I = 20 (or K_P = 20) says so instead of judging the rest."""
    pi, mpi = _paper_rung()
    keep = pi.ki != 20.0
    rows = _by_claim(
        claims.claim_rows("L0", *(_without(r, keep) for r in (pi, mpi, pi, mpi)), BOUNDS)
    )
    for claim in (FIG4, FIG7):
        assert rows[claim].verdict == claims.NOT_TESTABLE
        assert rows[claim].value == "gains missing: K_I 20"
    assert rows[FIG3].verdict == "pass"  # K_I = 30 with K_P 10, 20, 30 is still there
    keep = pi.kp != 20.0
    rows = _by_claim(
        claims.claim_rows("L0", *(_without(r, keep) for r in (pi, mpi, pi, mpi)), BOUNDS)
    )
    assert rows[FIG3].verdict == claims.NOT_TESTABLE and "K_P 20" in rows[FIG3].value
    # the optional K_P 55 and 100 may be missing: Fig. 3 is judged on 10, 20, 30
    keep = pi.kp <= 30.0
    rows = _by_claim(
        claims.claim_rows("L0", *(_without(r, keep) for r in (pi, mpi, pi, mpi)), BOUNDS)
    )
    assert (rows[FIG3].verdict, rows[FIG3].value) == ("pass", "{10}")


def test_fig15_reads_the_experiments_bounds_and_needs_a_pair_inside_them():
    """MPI's TSD is 1 / MNF: inside TSD <= 0.05 m from MNF 20 N on. Bounds of 15 N leave
    no pair of the reference inside (not testable, not a fail; the least MNF within 5 cm
    is still 21 N); 25 N hold the pairs counted by hand (every MPI pair is on its front);
    no bounds at all: not testable."""
    pi, mpi = _paper_rung()
    tight = claims.Bounds(max_force=15.0, max_slip=0.05)
    row = _by_claim(claims.claim_rows("L0", pi, mpi, pi, mpi, tight))
    name = "fig15: MPI Pareto gains in MNF<=15 N, TSD<=0.05 m"
    assert row[name].verdict == claims.NOT_TESTABLE
    assert row[name].value == "no gain pair of the reference rung inside the bounds"
    assert row["MPI: least MNF with TSD <= 5 cm"].key == 21.0
    wider = claims.Bounds(max_force=25.0, max_slip=0.05)
    row = _by_claim(claims.claim_rows("L0", pi, mpi, pi, mpi, wider))
    name = "fig15: MPI Pareto gains in MNF<=25 N, TSD<=0.05 m"
    inside = (mpi.mnf <= 25.0) & (mpi.tsd <= 0.05)
    assert row[name].verdict == "pass" and row[name].value == f"{int(inside.sum())} gains"
    none = _by_claim(claims.claim_rows("L0", pi, mpi, pi, mpi, None))
    assert none["fig15: MPI Pareto gains in the bounds"].verdict == claims.NOT_TESTABLE


def test_dropped_runs_are_their_own_outcome():
    """On the rung, MPI's K_P = 10 runs drop their object: they leave its front (which is
    then the other 16 pairs: every MPI pair is on the front), never count as stopped
    (Fig. 7 fails, listing them), are left out of the shifts, and the share that holds is
    16 / 20."""
    pi, mpi = _paper_rung()
    drops = mpi.kp == 10.0
    dropping = Runs(
        mpi.kp, mpi.ki, mpi.mnf, 3.0 * mpi.tsd, mpi.stopped, {"dropped": drops.astype(float)}
    )
    assert set(dropping.front()) == set(np.flatnonzero(~drops))
    rows = _by_claim(claims.claim_rows("Lx", pi, dropping, pi, mpi, BOUNDS))
    assert rows[FIG7].verdict == "fail" and rows[FIG7].value == "{}, dropped {10, 20, 30}"
    held = rows["MPI: share of gains that hold the object"]
    assert held.key == pytest.approx(16 / 20) and held.value == "0.8 (4 of 20 dropped)"
    # every held pair slips 3 times more: +200 %, the dropped ones do not enter
    change = rows["MPI: TSD change vs L0 (held gains), median"]
    assert change.key == pytest.approx(2.0) and change.value == "+200 %"
    assert rows["MPI: TSD change vs L0 (held gains), worst"].key == pytest.approx(2.0)
    assert rows["MPI: MNF change vs L0 (held gains), worst"].key == pytest.approx(0.0)


def test_the_reference_rung_is_the_one_named():
    """Against L1 (slipping twice as far), L0's TSD change is -50 %; the rows name it."""
    pi, mpi = _paper_rung()
    slip2 = Runs(mpi.kp, mpi.ki, mpi.mnf, 2 * mpi.tsd, mpi.stopped)
    runs = {"L0": {"pi": pi, "mpi": mpi}, "L1": {"pi": pi, "mpi": slip2}}
    rows = _by_claim(r for r in claims.ladder_rows(runs, "L1", BOUNDS) if r.rung == "L0")
    assert rows["MPI: TSD change vs L1 (held gains), median"].key == pytest.approx(-0.5)
    assert "MPI: share of L1's Pareto gains still Pareto" in rows


def test_solver_check_holds_only_what_both_solvers_give():
    """The tighter solver's rows: identical ones hold; a flipped stop (PI 20/30 stops too)
    makes Fig. 3 solver-sensitive; a TSD shift of +200 % that becomes +170 % holds (within
    25 %), one that becomes +100 % does not; both values are in the tables."""
    pi, mpi = _paper_rung()
    far = Runs(mpi.kp, mpi.ki, mpi.mnf, 3.0 * mpi.tsd, mpi.stopped)
    shipped = claims.ladder_rows(
        {"L0": {"pi": pi, "mpi": mpi}, "L1": {"pi": pi, "mpi": far}}, bounds=BOUNDS
    )
    same = claims.solver_check(shipped, shipped)
    assert {c.solver for c in same} <= {claims.HOLDS, claims.MEASURE}
    stops = _stopped(pi.kp, pi.ki, PAPER_PI_STOPS | {(20.0, 30.0)})
    flipped = Runs(pi.kp, pi.ki, pi.mnf, pi.tsd, stops)
    for factor, outcome in ((2.7, claims.HOLDS), (2.0, claims.SENSITIVE)):
        near = Runs(mpi.kp, mpi.ki, mpi.mnf, factor * mpi.tsd, mpi.stopped)
        tight = claims.ladder_rows(
            {"L0": {"pi": pi, "mpi": mpi}, "L1": {"pi": flipped, "mpi": near}}, bounds=BOUNDS
        )
        checked = {(c.row.rung, c.row.claim): c for c in claims.solver_check(shipped, tight)}
        assert checked[("L1", FIG3)].solver == claims.SENSITIVE
        assert checked[("L0", FIG3)].solver == claims.HOLDS
        # the hand-built runs report no rotation: NaN under both, nothing to check
        assert checked[("L1", "PI: median max_rotation")].solver == claims.MEASURE
        shift = checked[("L1", "MPI: TSD change vs L0 (held gains), median")]
        assert shift.solver == outcome, factor
        assert shift.row.value == "+200 %" and shift.tight.value == f"{100 * (factor - 1):+.3g} %"
    md = claims.to_markdown(list(checked.values()), bounds=BOUNDS, check="Check: tight.")
    findings, rest = md.split("## Solver-sensitive", 1)
    sensitive, untestable = rest.split("## Not testable on this grid", 1)
    assert "| L0 | " + FIG3 in findings and "| L1 | " + FIG3 in sensitive
    assert "| L1 | MPI: TSD change vs L0 (held gains), median | - | 0 | +200 % | - |" in sensitive
    assert "+100 %" in sensitive and "Check: tight." in md
    assert "median max_rotation" not in md  # claims.csv only
    table = list(csv.DictReader(io.StringIO(claims.to_csv(list(checked.values())))))
    fig3 = next(r for r in table if (r["rung"], r["claim"]) == ("L1", FIG3))
    assert (fig3["rung_value"], fig3["verdict"]) == ("{10}", "pass")
    assert (fig3["tight_value"], fig3["tight_verdict"]) == ("{10, 20}", "fail")
    assert (fig3["solver_check"], fig3["reference_rung"]) == ("solver-sensitive", "L0")


def _front_epsilon_brute_force(found: Runs, reference: Runs) -> float:
    """max over the reference front's p of min over found's front q of max(q_m/p_m, q_s/p_s)."""
    q = found.points()[found.front()]
    return max(
        float(np.min(np.maximum(q[:, 0] / m, q[:, 1] / s)))
        for m, s in reference.points()[reference.front()]
    )


def test_a_search_rungs_own_samples_give_the_fronts_claims_and_say_what_is_not_testable():
    """From a search each rung has its own gains. The reference is the paper rung; the
    rung's search ran 12 of its 20 pairs (those with K_P >= 30: none of the named gains)
    plus 3 pairs of its own, with PI slipping twice as far on every pair. By construction:
    the named-gain claims and the clustering are not testable, the TSD change is +100 %
    on the 12 pairs both ran (worst too), MNF 0 %, the fronts are compared both ways by
    the epsilon indicator (brute force over the fronts), dominance and the least MNF come
    from the rung's samples; the same runs on a grid are refused (other gains)."""
    pi0, mpi0 = _paper_rung()
    shared = pi0.kp >= 30.0
    extra_kp, extra_ki = np.array([33.3, 44.4, 77.7]), np.array([11.1, 222.2, 333.3])

    def searched_rung(ref: Runs, tsd_factor: float) -> Runs:
        kp = np.concatenate([ref.kp[shared], extra_kp])
        ki = np.concatenate([ref.ki[shared], extra_ki])
        mnf = kp + ki / 10.0
        tsd = np.concatenate([tsd_factor * ref.tsd[shared], tsd_factor * 10.0 / mnf[-3:]])
        return Runs(kp, ki, mnf, tsd, np.ones(kp.size, bool))

    pi, mpi = searched_rung(pi0, 2.0), searched_rung(mpi0, 1.0)
    rows = _by_claim(claims.claim_rows("Ls", pi, mpi, pi0, mpi0, BOUNDS, searched=True))
    for claim in (FIG3, FIG4, FIG7):
        assert rows[claim].verdict == claims.NOT_TESTABLE, claim
        assert rows[claim].value.startswith("gains missing: "), rows[claim].value
    assert rows[CLUSTER].verdict == claims.NOT_TESTABLE
    assert rows[CLUSTER].value == claims.SAMPLER_GAPS
    both = "held gains both searches ran"
    for what in ("median", "worst"):
        tsd = rows[f"PI: TSD change vs L0 ({both}), {what}"]
        assert tsd.key == pytest.approx(1.0) and tsd.value == "+100 % (12 pairs)"
        assert rows[f"MPI: TSD change vs L0 ({both}), {what}"].key == pytest.approx(0.0)
        assert rows[f"PI: MNF change vs L0 ({both}), {what}"].key == pytest.approx(0.0)
    for name, runs, ref in (("PI", pi, pi0), ("MPI", mpi, mpi0)):
        kept = rows[f"{name}: share of L0's Pareto gains still Pareto"]
        assert kept.verdict == claims.NOT_TESTABLE
        eps = rows[f"{name}: epsilon of the front against L0's / of L0's against it"]
        ahead, behind = (float(x) for x in eps.value.split(" / "))
        assert ahead == pytest.approx(_front_epsilon_brute_force(runs, ref), rel=1e-5)
        assert behind == pytest.approx(_front_epsilon_brute_force(ref, runs), rel=1e-5)
        assert eps.key == pytest.approx(_front_epsilon_brute_force(runs, ref), rel=1e-12)
    # the least MNF within 5 cm, from the rung's own samples: MPI's TSD = 1 / MNF is inside
    # from 20 N, and its least MNF sampled is K_P 30 / K_I 10's 31 N (L0's 21 N); PI's
    # TSD 20 (1 + K_I / 140) / MNF is never inside
    least = rows["MPI: least MNF with TSD <= 5 cm"]
    assert least.key == 31.0 and least.reference == "21 N"
    assert math.isnan(rows["PI: least MNF with TSD <= 5 cm"].key)
    # PI's front is L0's K_P >= 30 part slipping twice as far: L0's front is ahead
    pi_eps = rows["PI: epsilon of the front against L0's / of L0's against it"]
    assert pi_eps.key > 1.5
    dom = float(rows[DOMINATES].value)
    assert dom == pytest.approx(_epsilon_brute_force(mpi, pi), rel=1e-5)
    # the reference rung against itself: every front measure 1, no change
    self_rows = _by_claim(claims.claim_rows("L0", pi0, mpi0, pi0, mpi0, BOUNDS, searched=True))
    assert self_rows["MPI: epsilon of the front against L0's / of L0's against it"].value == "1 / 1"
    with pytest.raises(InputError, match="reference rung's gains"):
        claims.claim_rows("Ls", pi, mpi, pi0, mpi0, BOUNDS)


def test_a_search_that_shares_no_pair_with_the_reference_says_so():
    pi0, mpi0 = _paper_rung()
    moved = [Runs(r.kp + 0.5, r.ki, r.mnf, r.tsd, r.stopped) for r in (pi0, mpi0)]
    rows = _by_claim(claims.claim_rows("Ls", *moved, pi0, mpi0, BOUNDS, searched=True))
    row = rows["PI: TSD change vs L0 (held gains both searches ran), median"]
    assert row.verdict == claims.NOT_TESTABLE
    assert row.value == "no held gain pair both searches ran"


def test_common_pairs_match_gain_pairs_not_positions():
    pi0, _ = _paper_rung()
    order = np.arange(pi0.kp.size)[::-1]
    flipped = Runs(pi0.kp[order], pi0.ki[order], pi0.mnf[order], pi0.tsd[order], pi0.stopped)
    i, j = claims.common_pairs(flipped, pi0)
    np.testing.assert_array_equal(i, np.arange(pi0.kp.size))
    np.testing.assert_array_equal(j, order)
