"""The piecewise-exact solver (lag, noise, disturbance) against the closed form, the RK4
integrator at a fine step, designed noise edges, and the values quoted in FACTS.md."""

import numpy as np
import pytest

from slipmj import simulation as backends
from slipmj.core.grids import paper_grid
from slipmj.core.plant import Plant
from slipmj.errors import PlantError
from slipmj.onedim import closed_form, integrator, piecewise_exact

NOMINAL = Plant()
#: The paper's variations (Figs. 10-14), lag with both initial states, and a disturbance.
VARIATIONS = {
    "tau 0.05 zero": NOMINAL.replace(tau=0.05),
    "tau 0.1 zero": NOMINAL.replace(tau=0.1),
    "tau 0.05 command": NOMINAL.replace(tau=0.05, lag_start="command"),
    "tau 0.1 command": NOMINAL.replace(tau=0.1, lag_start="command"),
    "psd 1e-5": NOMINAL.replace(noise_psd=1e-5),
    "psd 1e-4": NOMINAL.replace(noise_psd=1e-4, seed=2),
    "psd 1e-4 dt 10 ms": NOMINAL.replace(noise_psd=1e-4, noise_dt=0.01, seed=5),
    "tau 0.05 + psd 1e-4": NOMINAL.replace(tau=0.05, noise_psd=1e-4, noise_dt=0.02, seed=3),
    "v0 2": NOMINAL.replace(v0=2.0, tau=0.05),
    "v0 3": NOMINAL.replace(v0=3.0, noise_psd=1e-5),
    "m 0.8": NOMINAL.replace(mass=0.8, tau=0.1),
    "m 1.2": NOMINAL.replace(mass=1.2, noise_psd=1e-4),
    "friction x0.8": NOMINAL.scaled_friction(0.8).replace(tau=0.05),
    "friction x1.2": NOMINAL.scaled_friction(1.2).replace(noise_psd=1e-4, seed=7),
    "disturbance +3 N": NOMINAL.replace(disturbance=3.0, tau=0.1),
    "disturbance -12 N": NOMINAL.replace(disturbance=-12.0),
}


def _random_gains(n, seed):
    rng = np.random.default_rng(seed)
    return rng.integers(10, 101, n).astype(float), rng.integers(10, 501, n).astype(float)


def _agree(exact, numeric, *, rel=1e-4, stop_abs=1e-4):
    np.testing.assert_allclose(exact.mnf, numeric.mnf, rtol=rel)
    np.testing.assert_allclose(exact.tsd, numeric.tsd, rtol=rel)
    np.testing.assert_array_equal(np.isnan(exact.stop_time), np.isnan(numeric.stop_time))
    both = np.isfinite(exact.stop_time)
    np.testing.assert_allclose(exact.stop_time[both], numeric.stop_time[both], atol=stop_abs)


# -- the values quoted in FACTS.md -----------------------------------------------------------


@pytest.mark.parametrize(
    "start, values",
    [
        # (K_P, K_I, MNF, its last quoted digit, TSD, its last quoted digit)
        ("zero", [(30, 300, 58.0, 0.1, 0.129, 1e-3), (100, 500, 116, 1, 0.056, 1e-3)]),
        ("command", [(30, 300, 30.0, 0.1, 0.0447, 1e-4), (100, 500, 100, 1, 0.0083, 1e-4)]),
    ],
)
def test_the_quoted_values_for_tau_0_1(start, values):
    """T_act = 0.1 s, MPI: from zero force 58.0 N / 0.129 m and 116 N / 0.056 m; charged
    with the first command 30.0 N / 0.0447 m and 100 N / 0.0083 m (to the quoted digits)."""
    kp, ki, mnf, dm, tsd, dt = (np.array(c, float) for c in zip(*values))
    plant = Plant(tau=0.1, lag_start=start)
    r = piecewise_exact.solve("mpi", kp, ki, plant)
    assert np.all(np.abs(r.mnf - mnf) <= dm / 2), r.mnf
    assert np.all(np.abs(r.tsd - tsd) <= dt / 2), r.tsd
    # and the integrator, which honours lag_start too (3 s: the lag has settled by then)
    q = integrator.simulate("mpi", kp, ki, plant, duration=3.0, dt=2.5e-4)
    _agree(piecewise_exact.solve("mpi", kp, ki, plant, 3.0), q, rel=1e-6, stop_abs=1e-7)


@pytest.mark.parametrize(
    "kind, kp, ki, mnf, tsd, stop",
    [("pi", 10, 30, 17.1926, 0.48069, 0.9139), ("mpi", 20, 30, 20.0, 0.119332, 0.238663)],
)
def test_checked_values_of_facts(kind, kp, ki, mnf, tsd, stop):
    """FACTS.md's values of the exact 1-D model hold for this solver too."""
    r = piecewise_exact.solve(kind, kp, ki)
    assert r.mnf[0] == pytest.approx(mnf, abs=5e-5)
    assert r.tsd[0] == pytest.approx(tsd, abs=5e-6)
    assert r.stop_time[0] == pytest.approx(stop, abs=5e-5)


# -- against the closed form, where both apply -----------------------------------------------


@pytest.mark.parametrize("kind, stride", [("mpi", 3), ("pi", 7)])
@pytest.mark.parametrize(
    "plant",
    [NOMINAL, Plant(v0=3.0), Plant(mass=0.8, disturbance=2.0)],
    ids=["nominal", "v0 3", "m 0.8 + 2 N"],
)
def test_agrees_with_the_closed_form(kind, stride, plant):
    """No lag, no noise: the same numbers to ~1e-12 (a third of the paper grid for MPI)."""
    kp, ki = (g[::stride] for g in paper_grid())
    exact = closed_form.solve(kind, kp, ki, plant)
    r = piecewise_exact.solve(kind, kp, ki, plant)
    np.testing.assert_allclose(r.mnf, exact.mnf, rtol=1e-12)
    np.testing.assert_allclose(r.tsd, exact.tsd, rtol=1e-11)
    np.testing.assert_array_equal(np.isnan(r.stop_time), np.isnan(exact.stop_time))
    both = np.isfinite(exact.stop_time)
    np.testing.assert_allclose(r.stop_time[both], exact.stop_time[both], rtol=0, atol=1e-10)


def test_time_series_match_the_closed_form():
    t = np.linspace(0.0, 2.0, 2001)
    for kind in ("pi", "mpi"):
        a = closed_form.solve(kind, [10, 20, 60], [30, 70, 200], t_eval=t)
        b = piecewise_exact.solve(kind, [10, 20, 60], [30, 70, 200], t_eval=t)
        for key in ("velocity", "slip", "normal_force"):
            np.testing.assert_allclose(getattr(b, key), getattr(a, key), rtol=0, atol=1e-11)


# -- against the integrator at a fine step ---------------------------------------------------


@pytest.mark.parametrize("kind", ["pi", "mpi"])
@pytest.mark.parametrize("label", VARIATIONS)
def test_agrees_with_the_integrator(kind, label):
    """Random gains (seeded) over the paper's variations, 1.5 s runs, RK4 at 5e-4 s:
    MNF and TSD within 1e-4 relative, stop times within 1e-4 s, and the same runs stop.

    (The step: RK4's cost is its step count. At 5e-4 s the worst gap over these 32 cases
    is measured 3.2e-5 on MNF (MPI's peak sampled at the steps), 1.6e-5 on TSD and 1e-6 s
    on a stop: the same tolerance holds with a margin of three, at half the cost of
    2.5e-4 s.)"""
    plant = VARIATIONS[label]
    kp, ki = _random_gains(8, seed=sum(map(ord, label + kind)))
    exact = piecewise_exact.solve(kind, kp, ki, plant, duration=1.5)
    numeric = integrator.simulate(kind, kp, ki, plant, duration=1.5, dt=5e-4)
    _agree(exact, numeric)


@pytest.mark.parametrize(
    "plant",
    [
        Plant(tau=0.05, lag_start="command"),
        Plant(tau=0.1),
        Plant(tau=0.05, noise_psd=1e-4, noise_dt=0.02, seed=2),
    ],
    ids=["charged lag", "lag from zero", "lag + noise"],
)
def test_mnf_is_the_maximum_of_the_force(plant):
    """PI's force has interior maxima: MNF is the largest, not a sub-step sample of it.

    (A lag charged with the command starts with f_n' = 0 and may peak within the first
    sub-step: PI 23/171 at T_act = 0.05 s peaks at 23.1292 N at 0.041 s.)"""
    kp, ki = _random_gains(24, seed=11)
    kp[0], ki[0] = 23.0, 171.0
    t = np.linspace(0.0, 1.0, 20001)  # a maximum between samples is missed by < 1e-5
    r = piecewise_exact.solve("pi", kp, ki, plant, duration=1.0, t_eval=t)
    top = r.normal_force.max(axis=1)
    assert np.all(r.mnf >= top * (1 - 1e-12))
    np.testing.assert_allclose(r.mnf, top, rtol=1e-5)
    if plant.lag_start == "command" and not plant.noise_psd:
        assert r.mnf[0] == pytest.approx(23.129233, abs=1e-6)


def test_integrator_converges_to_it_from_zero_force():
    """With f_n(0) = 0 the RK4 error against the exact answer falls at fourth order."""
    plant = Plant(tau=0.05)
    kp, ki = np.array([10.0, 40.0, 90.0]), np.array([30.0, 200.0, 450.0])
    ref = piecewise_exact.solve("pi", kp, ki, plant, duration=2.0)
    errors = []
    for dt in (4e-3, 2e-3):
        r = integrator.simulate("pi", kp, ki, plant, duration=2.0, dt=dt)
        errors.append(np.max(np.abs(r.tsd / ref.tsd - 1)))
    assert errors[1] < errors[0] / 2**3.5, errors


def test_time_series_with_lag_follow_the_integrator():
    """Dense output with lag and noise: v, slip and f_n at the integrator's samples."""
    plant = Plant(tau=0.05, noise_psd=1e-4, noise_dt=0.02, seed=1)
    q = integrator.simulate(
        "mpi",
        [20.0, 70.0],
        [50.0, 400.0],
        plant,
        duration=0.6,
        dt=2.5e-4,
        record=True,
        record_dt=1e-3,
    )
    r = piecewise_exact.solve("mpi", [20.0, 70.0], [50.0, 400.0], plant, 0.6, t_eval=q.t)
    assert r.normal_force[:, 0].tolist() == [0.0, 0.0]  # lag_start zero
    for key, scale in (("velocity", 1.0), ("slip", 0.1), ("normal_force", 50.0)):
        np.testing.assert_allclose(getattr(r, key), getattr(q, key), rtol=0, atol=1e-5 * scale)
    assert np.all(np.diff(r.normal_force, axis=1) >= -1e-9)  # MPI: f_n never decreases


# -- noise hold edges, with designed noise ----------------------------------------------------


class _Designed:
    """Stands in for BandLimitedWhiteNoise: the given samples, held for sample_time."""

    samples_to_use = None

    def __init__(self, psd, sample_time, duration, seed=0):
        self.psd, self.sample_time = psd, sample_time
        count = int(np.ceil(duration / sample_time + 1e-9)) + 1
        s = np.asarray(self.samples_to_use, float)
        self.samples = np.resize(s, count) if psd > 0 else np.zeros(count)

    def index(self, t):
        k = np.floor(np.asarray(t, dtype=float) / self.sample_time + 1e-9).astype(int)
        return np.clip(k, 0, self.samples.shape[0] - 1)

    def __call__(self, t):
        return self.samples[self.index(t)]


@pytest.fixture
def designed_noise(monkeypatch):
    def use(samples):
        _Designed.samples_to_use = samples
        for module in (piecewise_exact, integrator):
            monkeypatch.setattr(module, "BandLimitedWhiteNoise", _Designed)

    return use


def test_noise_jumps_inside_a_sliding_interval(designed_noise):
    """20 ms samples jump up and down while MPI slides: each jump up raises the held peak
    at once (K_P dw), each jump down holds it; against RK4 at 2e-4 s."""
    designed_noise([0.0, 0.15, -0.2, 0.25, -0.1, 0.05])
    plant = Plant(noise_psd=1.0, noise_dt=0.02)
    kp, ki = np.array([15.0, 40.0, 80.0, 20.0]), np.array([40.0, 120.0, 450.0, 300.0])
    for kind in ("mpi", "pi"):
        exact = piecewise_exact.solve(kind, kp, ki, plant, duration=1.2)
        _agree(
            exact,
            integrator.simulate(kind, kp, ki, plant, duration=1.2, dt=2e-4),
            rel=1e-5,
            stop_abs=1e-6,
        )
    # MPI 15/40 tracks its rising PI output: at t = 0.02 s the force jumps by K_P * 0.15
    r = piecewise_exact.solve("mpi", 15.0, 40.0, plant, duration=0.03, t_eval=[0.0199, 0.02])
    f_before, f_after = r.normal_force[0]
    assert f_after - f_before == pytest.approx(15.0 * 0.15, rel=0.02)


def test_noise_jump_breaks_a_stuck_body_loose(designed_noise):
    """PI stuck at rest: a jump down of the noise drops the command below m g / mu_st at the
    sample boundary, the body breaks away right then and sticks again later."""
    # PI 10/30 stops at 0.914 s without noise; w = 0 until 1.0 s, then -0.5 m/s for 0.1 s
    designed_noise([0.0] * 10 + [-0.5] + [0.0] * 10)
    plant = Plant(noise_psd=1.0, noise_dt=0.1)
    exact = piecewise_exact.solve(
        "pi", 10.0, 30.0, plant, duration=1.6, t_eval=[0.99, 0.9999, 1.0, 1.001, 1.01]
    )
    v = exact.velocity[0]
    assert v[0] == 0 and v[1] == 0 and v[2] == 0 and v[3] > 0 and v[4] > v[3]
    assert 1.0 < exact.stop_time[0] < 1.6  # stuck again, later
    numeric = integrator.simulate("pi", 10.0, 30.0, plant, duration=1.6, dt=2e-4)
    _agree(exact, numeric, rel=1e-7, stop_abs=1e-7)
    # without the jump it stays stuck from 0.914 s
    designed_noise([0.0])
    still = piecewise_exact.solve("pi", 10.0, 30.0, plant, duration=1.6)
    assert still.stop_time[0] == pytest.approx(0.9139, abs=5e-5)


def test_noise_after_an_mpi_stop_raises_the_held_force(designed_noise):
    """Stuck MPI with noise: h' = w keeps the PI output moving; the held force rises with
    every new maximum (closed-form sum over the samples) and the body stays put."""
    designed_noise([0.0, 0.0, 0.0, 0.3, 0.2, -0.3, 0.4, 0.1])  # quiet until every run stopped
    for tau in (0.0, 0.05):
        plant = Plant(noise_psd=1.0, noise_dt=0.1, tau=tau)
        kp, ki = np.array([20.0, 60.0, 90.0]), np.array([30.0, 250.0, 480.0])
        exact = piecewise_exact.solve("mpi", kp, ki, plant, duration=2.0)
        numeric = integrator.simulate("mpi", kp, ki, plant, duration=2.0, dt=2.5e-4)
        # (RK4 samples MPI's peak at its steps: about 5e-6 low at 90/480 with this step)
        _agree(exact, numeric, rel=2e-5, stop_abs=1e-6)
        quiet = piecewise_exact.solve("mpi", kp, ki, plant.replace(noise_psd=0.0), duration=2.0)
        np.testing.assert_allclose(exact.stop_time, quiet.stop_time, rtol=1e-13)  # for good
        np.testing.assert_allclose(exact.tsd, quiet.tsd, rtol=1e-13)
        assert exact.mnf[0] == quiet.mnf[0] and np.all(exact.mnf[1:] > quiet.mnf[1:] + 1.0)


# -- plant edge cases -------------------------------------------------------------------------


def test_upward_disturbance_and_start_from_rest():
    """|f_d| > m g upwards: stops, cannot hold, slides up; v0 = 0: slides off at once."""
    cases = [
        (Plant(disturbance=-2 * 9.81), "pi", [20.0, 30.0], [0.0, 50.0]),
        (Plant(v0=0.0), "mpi", [30.0, 80.0], [100.0, 400.0]),
        (Plant(v0=0.0, tau=0.05, lag_start="command"), "pi", [30.0], [100.0]),
        (Plant(v0=0.0, gravity=0.0), "mpi", [30.0], [100.0]),
    ]
    for plant, kind, kp, ki in cases:
        exact = piecewise_exact.solve(kind, kp, ki, plant, duration=1.5)
        _agree(
            exact,
            integrator.simulate(kind, kp, ki, plant, duration=1.5, dt=2.5e-4),
            rel=1e-6,
            stop_abs=1e-6,
        )
    r = piecewise_exact.solve("mpi", 30.0, 100.0, Plant(v0=0.0, gravity=0.0), duration=2.0)
    assert r.tsd[0] == 0.0 and r.stop_time[0] == 0.0


def test_lag_start_is_validated_and_idle_without_lag():
    with pytest.raises(PlantError, match="^lag_start: expected one of zero, command") as err:
        Plant(lag_start="charged")
    assert err.value.key == "lag_start"
    assert Plant().lag_start == "zero"
    kp, ki = np.array([20.0, 90.0]), np.array([30.0, 400.0])
    a = piecewise_exact.solve("mpi", kp, ki, Plant(noise_psd=1e-4))
    b = piecewise_exact.solve("mpi", kp, ki, Plant(noise_psd=1e-4, lag_start="command"))
    np.testing.assert_array_equal(a.mnf, b.mnf)
    np.testing.assert_array_equal(a.tsd, b.tsd)


def test_a_sweep_equals_its_runs_one_by_one():
    """Vectorisation changes nothing, and every run of a sweep sees the same noise."""
    kp, ki = np.array([10.0, 35.0, 90.0]), np.array([20.0, 150.0, 480.0])
    plant = Plant(tau=0.05, noise_psd=1e-4, noise_dt=0.05, seed=4)
    sweep = piecewise_exact.solve("mpi", kp, ki, plant)
    for i in range(3):
        alone = piecewise_exact.solve("mpi", kp[i], ki[i], plant)
        assert alone.tsd[0] == pytest.approx(sweep.tsd[i], rel=1e-13)
        assert alone.mnf[0] == pytest.approx(sweep.mnf[i], rel=1e-13)


def test_backends_pick_the_exact_solvers():
    picks = {
        Plant(): "closed-form",
        Plant(tau=0.05): "piecewise-exact",
        Plant(noise_psd=1e-5): "piecewise-exact",
        Plant(disturbance=-20.0): "piecewise-exact",
    }
    for plant, method in picks.items():
        assert backends.simulate("1d", "mpi", 20.0, 30.0, plant, 1.0).method == method
    r = backends.simulate("1d", "mpi", 20.0, 30.0, Plant(tau=0.05), 1.0, method="integrator")
    assert r.method.startswith("rk4")
    r = backends.simulate("1d", "mpi", 20.0, 30.0, Plant(), 1.0, method="piecewise-exact")
    assert r.method == "piecewise-exact" and r.mnf[0] == pytest.approx(20.0, rel=1e-12)
    r = backends.simulate("1d", "pi", 10.0, 30.0, Plant(tau=0.05), 2.0, record=True)
    assert r.t.shape == (2001,) and r.normal_force.shape == (1, 2001)
