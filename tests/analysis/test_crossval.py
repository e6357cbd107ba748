"""MuJoCo's contact friction against the exact 1-D model, nominal and every paper variation.

Grid: K_P in {10, 20, 55, 100} N s/m x K_I in {10, 30, 140, 500} N/m (the paper's corners
plus the two checked points of FACTS.md), PI and MPI, 4 s runs (every MPI run of this grid
and all but the slowest PI stops are within them; the 1-D model runs 4 s too). The 1-D
reference is the closed form, or the piecewise-exact solver with lag or noise (same noise
realisation, same unity-gain lag from zero force).

Tolerances: median |rel| <= 1 % and worst <= 3 % on MNF and TSD, the
same stop / no-stop answer, stop times within 6 ms, at the scene's 1 ms step. Measured
with ``slipmj crossval --variations`` (10 s runs, 1 ms): worst MNF 0.66 %, worst TSD
2.79 % (PI K_P = 100, K_I = 500 at v0 = 3 m/s: the controller's one-step delay), largest
median 0.60 %, stop times within 5.6 ms (the contact's 2 ms time constant and the 1 ms
sampling).
"""

import json

import numpy as np
import pytest

from slipmj.analysis.crossval import PAPER_VARIATIONS, crossval_variants, format_table
from slipmj.cli import main

KP = [10.0, 20.0, 55.0, 100.0]
KI = [10.0, 30.0, 140.0, 500.0]
DURATION = 4.0  # (s)


@pytest.fixture(scope="module", params=["pi", "mpi"])
def results(request):
    return crossval_variants(request.param, KP, KI, PAPER_VARIATIONS, DURATION)


@pytest.mark.parametrize("label", list(PAPER_VARIATIONS))
def test_agreement_within_tolerance(results, label):
    r = results[label]
    table = format_table({label: r})
    for m in ("mnf", "tsd"):
        assert r[f"median_{m}"] <= 0.01, table
        assert r[f"worst_{m}"] <= 0.03, table
    assert not r["dropped"].any() and not r["diverged"].any(), table


@pytest.mark.parametrize("label", list(PAPER_VARIATIONS))
def test_same_stops_at_the_same_times(results, label):
    """Stop / no-stop agrees for every pair; stop times within 6 ms (measured <= 5.6 ms)."""
    r = results[label]
    mj, ex = r["stop_time_mujoco"], r["stop_time_exact"]
    np.testing.assert_array_equal(np.isnan(mj), np.isnan(ex))
    assert r["stops_agree"] == len(KP) * len(KI)
    both = np.isfinite(mj)
    np.testing.assert_allclose(mj[both], ex[both], atol=6e-3)
    assert r["stop_error_max"] == pytest.approx(np.max(np.abs(mj - ex)[both]))


def test_trapezoid_tsd_removes_euler_bias(results):
    """TSD is the trapezoid of the velocity samples, MuJoCo's Euler slip plus
    dt (v0 - v_end) / 2; at the nominal plant it is the exact model's to 1 % (measured
    0.72 % PI, 0.50 % MPI), where Euler's own slip is off by up to 6 % (MPI K_P = 100:
    v0 dt / 2 = 0.5 mm on an 8 mm slip)."""
    r = results["nominal"]
    assert r["worst_tsd"] <= 0.01
    assert r["worst_tsd_euler"] > 2 * r["worst_tsd"]


def test_checked_values_of_facts(results):
    """FACTS.md: PI (10, 30): MNF 17.1926 N, TSD 0.48069 m; MPI (20, 30): 20 N, 0.119332 m."""
    result = results["nominal"]
    controller = result["controller"]
    checked = {"pi": (10.0, 30.0, 17.1926, 0.48069), "mpi": (20.0, 30.0, 20.0, 0.119332)}
    kp, ki, mnf, tsd = checked[controller]
    i = int(np.flatnonzero((result["kp"] == kp) & (result["ki"] == ki))[0])
    assert result["mnf_mujoco"][i] == pytest.approx(mnf, rel=2e-3)
    assert result["tsd_mujoco"][i] == pytest.approx(tsd, rel=2e-3)


def test_references_are_the_exact_solvers(results):
    for label, r in results.items():
        exact = "piecewise-exact" if ("T_act" in label or "noise" in label) else "closed-form"
        assert r["reference"] == exact, label


def test_format_table_has_a_line_per_variation(results):
    text = format_table(results)
    lines = text.splitlines()
    assert len(lines) == 2 + len(PAPER_VARIATIONS)
    assert "MNF" in lines[0] and "TSD" in lines[0] and "stops" in lines[0]
    assert "16/16" in lines[2]
    # the second column names the controller (it was once headed "kind"), its value
    # starting right under the header
    assert lines[0].split()[1] == "controller"
    at = lines[0].index("controller")
    assert lines[2][at:].split()[0] == results["nominal"]["controller"]


def test_cli_finger_mass_study(tmp_path, capsys):
    """``slipmj crossval --finger-mass ... --contact coupled``: one row per mass; MuJoCo's
    coupled friction departs from Coulomb's more with the heavier finger (MPI 20/30: TSD
    -0.07 % at 0.1 g, -11 % at 50 g, measured) and its contact force chatters more."""
    code = main(
        [
            "crossval",
            "--controller",
            "mpi",
            "--kp",
            "20",
            "--ki",
            "30",
            "--duration",
            "1",
            "--finger-mass",
            "1e-4",
            "5e-2",
            "--contact",
            "coupled",
            "--json",
            "--out",
            str(tmp_path / "cv"),
        ]
    )
    assert code == 0
    rows = json.loads(capsys.readouterr().out)["rows"]
    assert [r["variation"] for r in rows] == ["finger 0.1 g", "finger 50 g"]
    assert all(r["contact"] == "coupled" for r in rows)
    light, heavy = rows
    assert light["tsd_worst_pct"] < 0.5 < 5.0 < heavy["tsd_worst_pct"]
    assert heavy["contact_force_rms_dev_median"] > 3 * light["contact_force_rms_dev_median"]
    saved = json.loads((tmp_path / "cv" / "crossval.json").read_text())
    assert saved["rows"] == rows
