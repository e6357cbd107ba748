"""MuJoCo vs the exact 1-D closed form at the nominal plant (tau = 0, no noise).

Grid: K_P in {10, 20, 55, 100} N s/m x K_I in {10, 30, 140, 500} N/m (the paper's
corners plus the two checked points of FACTS.md). Tolerances: median |rel| <= 1 %,
worst <= 3 % on MNF and TSD. What is expected (dt = 1e-4 s): Euler's position update
biases the slip by -v0 dt / 2 = -0.05 mm, 0.6 % of the smallest TSD here (8.3 mm).
"""

import numpy as np
import pytest

from slipmj.analysis.crossval import crossval, format_table

KP = [10.0, 20.0, 55.0, 100.0]
KI = [10.0, 30.0, 140.0, 500.0]


@pytest.fixture(scope="module", params=["pi", "mpi"])
def result(request):
    return crossval(request.param, KP, KI, duration=10.0)


def test_agreement_within_tolerance(result):
    table = format_table(result)
    for m in ("mnf", "tsd"):
        assert result[f"median_{m}"] <= 0.01, table
        assert result[f"worst_{m}"] <= 0.03, table


def test_nothing_dropped_or_diverged(result):
    assert not result["dropped"].any() and not result["diverged"].any()


def test_stop_times_agree(result):
    """Stops (and never-stops) match; times within 2 ms (the last 1e-4 m/s of the stop)."""
    mj, ex = result["stop_time_mujoco"], result["stop_time_exact"]
    np.testing.assert_array_equal(np.isnan(mj), np.isnan(ex))
    both = np.isfinite(mj)
    np.testing.assert_allclose(mj[both], ex[both], atol=2e-3)


def test_checked_values_of_facts(result):
    """FACTS.md: PI (10, 30): MNF 17.1926 N, TSD 0.48069 m; MPI (20, 30): 20 N, 0.119332 m."""
    kind = result["kind"]
    kp, ki, mnf, tsd = (10.0, 30.0, 17.1926, 0.48069) if kind == "pi" else (20.0, 30.0, 20.0, 0.119332)
    i = int(np.flatnonzero((result["kp"] == kp) & (result["ki"] == ki))[0])
    assert result["mnf_mujoco"][i] == pytest.approx(mnf, rel=2e-3)
    assert result["tsd_mujoco"][i] == pytest.approx(tsd, rel=2e-3)


def test_format_table_lists_both_metrics(result):
    text = format_table([result])
    assert "MNF" in text and "TSD" in text and result["kind"] in text


@pytest.fixture(scope="module")
def variations():
    """MPI under the paper's lag, noise and initial-velocity variations, 3 x 3 grid.

    4 s runs: every MPI run of this grid stops by about 1.6 s; noise (which never lets
    a batch end early) then costs 4 s, not 10 s, of simulated time.
    """
    from slipmj.analysis.crossval import PAPER_VARIATIONS, crossval_variants

    plants = {k: PAPER_VARIATIONS[k] for k in ("T_act = 0.1 s", "noise PSD 1e-4", "v0 = 3 m/s")}
    return crossval_variants("mpi", [10.0, 55.0, 100.0], [10.0, 140.0, 500.0], plants, 4.0)


@pytest.mark.parametrize("label", ["T_act = 0.1 s", "noise PSD 1e-4", "v0 = 3 m/s"])
def test_variations_agree_with_the_1d_integrator(variations, label):
    """Lag and noise have no closed form: the reference is the piecewise-exact solver.

    Both models read the same noise realisation and the same unity-gain lag, so the same
    tolerances as at the nominal plant hold (measured worst: TSD 0.60 %, 0.60 %, 0.67 %).
    """
    r = variations[label]
    assert r["reference"] == ("piecewise-exact" if label != "v0 = 3 m/s" else "closed-form")
    for m in ("mnf", "tsd"):
        assert r[f"median_{m}"] <= 0.01 and r[f"worst_{m}"] <= 0.03, (label, m, r[f"worst_{m}"])
