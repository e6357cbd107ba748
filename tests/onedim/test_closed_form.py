"""The exact 1-D solution against checked values, its own ODE and the integrator."""

import numpy as np
import pytest

from slipmj.core.controllers import MPI, PI
from slipmj.core.grids import paper_grid
from slipmj.core.plant import Plant
from slipmj.onedim import closed_form, integrator


# Values of the exact 1-D model quoted in shared/FACTS.md (nominal plant), given there to
# six significant digits: the tolerance is half a unit in the last digit.
@pytest.mark.parametrize(
    "kind, kp, ki, mnf, tsd, stop",
    [("pi", 10, 30, 17.1926, 0.48069, 0.9139), ("mpi", 20, 30, 20.0, 0.119332, 0.238663)],
)
def test_matches_checked_values(kind, kp, ki, mnf, tsd, stop):
    r = closed_form.solve(kind, kp, ki)
    assert r.mnf[0] == pytest.approx(mnf, abs=5e-5)
    assert r.tsd[0] == pytest.approx(tsd, abs=5e-6)
    assert r.stop_time[0] == pytest.approx(stop, abs=5e-5)


@pytest.mark.parametrize("kind", ["pi", "mpi"])
@pytest.mark.parametrize("kp, ki", [(10, 30), (20, 30), (20, 70), (100, 10), (100, 500), (60, 200)])
def test_time_series_obeys_the_equation_of_motion(kind, kp, ki):
    """m v' = m g - mu f_n while sliding and x' = v, by central differences on the series."""
    plant = Plant()
    t = np.linspace(0, 10, 100001)
    r = closed_form.solve(kind, kp, ki, plant, t_eval=t)
    v, x, f = r.velocity[0], r.slip[0], r.normal_force[0]
    dt = t[1] - t[0]
    dv = (v[2:] - v[:-2]) / (2 * dt)
    dx = (x[2:] - x[:-2]) / (2 * dt)
    sliding = (v[:-2] > 1e-3) & (v[2:] > 1e-3)  # both neighbours sliding: no kink inside
    residual = plant.mass * dv - (plant.driving_force - plant.mu * f[1:-1])
    # A central difference errs by g''' dt^2 / 6, and the fastest mode decays at most
    # at rate a = mu K_P / m, so |v'''| <= a^3 v0 and |x'''| <= a^2 v0 (up to a factor 2).
    a = plant.mu * kp / plant.mass
    assert np.max(np.abs(residual[sliding])) < 2 * plant.mass * a**3 * plant.v0 * dt**2 / 6
    assert np.max(np.abs(dx - v[1:-1])[sliding]) < 2 * a**2 * plant.v0 * dt**2 / 6
    assert np.max(f) == pytest.approx(r.mnf[0], rel=1e-6)
    assert x[-1] == pytest.approx(r.tsd[0], rel=1e-12)
    if kind == "mpi":
        assert np.all(np.diff(f) >= -1e-9), "MPI force must never decrease"


def _integrator_matches_closed_form(kind, kp, ki, duration=10.0):
    """The integrator (default step) and the closed form agree to 1e-4 on the pairs given."""
    exact = closed_form.solve(kind, kp, ki, duration=duration)
    numeric = integrator.simulate(kind, kp, ki, duration=duration)
    assert not numeric.diverged.any()
    np.testing.assert_allclose(numeric.mnf, exact.mnf, rtol=1e-4)
    np.testing.assert_allclose(numeric.tsd, exact.tsd, rtol=1e-4)
    # Stop times agree to 1e-4 s wherever the velocity reaches 0 well above round-off.
    # MPI's velocity falls linearly to 0, so its stop is always sharp; PI's is not
    # always: near critical damping v creeps to 0 below 1e-12 m/s, where "the instant
    # it reaches 0" is not defined in floating point. Those are left out here.
    slide = closed_form._Sliding(kp, ki, Plant())
    probe = np.nan_to_num(np.clip(exact.stop_time - 0.05, 0, None))
    sharp = np.isfinite(exact.stop_time)
    if kind == "pi":
        sharp &= np.abs(slide.velocity(probe)) > 1e-9
    assert np.all(np.isfinite(numeric.stop_time[sharp]))
    np.testing.assert_allclose(numeric.stop_time[sharp], exact.stop_time[sharp], atol=1e-4)
    assert sharp.sum() > 0.3 * kp.size


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["pi", "mpi"])
def test_integrator_matches_closed_form_on_the_whole_paper_grid(kind):
    """Two independent solvers of the same model agree to 1e-4 on all 44,681 gain pairs
    (about 90 s for PI: ``-m slow``)."""
    _integrator_matches_closed_form(kind, *paper_grid())


@pytest.mark.parametrize("kind", ["pi", "mpi"])
def test_integrator_matches_closed_form_on_a_sample_of_the_grid(kind):
    """The same on every 89th pair (503 pairs over every K_P row and 400-odd K_I values: 89
    is prime to the 491 K_I values of a row) and the grid's four corners, where the modes
    are fastest and slowest, over 2 s (the integrator's cost is per step, hardly per
    pair: the whole grid's 10 s is behind ``-m slow``). By 2 s most runs have stopped;
    the others are compared mid-creep, where the slip is still changing."""
    kp, ki = paper_grid()
    kp = np.concatenate([kp[::89], [10.0, 10.0, 100.0, 100.0]])
    ki = np.concatenate([ki[::89], [10.0, 500.0, 10.0, 500.0]])
    assert np.unique(ki).size > 350 and np.unique(kp).size == 91
    _integrator_matches_closed_form(kind, kp, ki, duration=2.0)


def test_fig3_overdamped_cases_never_stop():
    """Overdamped PI (a^2 > 4b) approaches 0 exponentially: no finite stop, finite slip."""
    r = closed_form.solve("pi", [20, 30], 30)
    assert np.all(np.isnan(r.stop_time)) and np.all(r.finite_slip)
    # the slip tends to x* = m g / (mu K_I) = 0.467143 m
    assert r.tsd == pytest.approx(9.81 / (0.7 * 30), rel=1e-4)


def test_disturbance_acts_as_extra_driving_force():
    """f_d enters only through m g + f_d: a disturbance equal to 0.2 m g equals g * 1.2."""
    a = closed_form.solve("mpi", [15, 40], [25, 300], Plant(disturbance=0.2 * 9.81))
    b = closed_form.solve("mpi", [15, 40], [25, 300], Plant(gravity=1.2 * 9.81))
    np.testing.assert_allclose(a.mnf, b.mnf, rtol=1e-12)
    np.testing.assert_allclose(a.tsd, b.tsd, rtol=1e-12)


def test_refuses_what_it_cannot_solve():
    for plant in (Plant(tau=0.05), Plant(noise_psd=1e-5), Plant(disturbance=-20)):
        with pytest.raises(closed_form.ClosedFormNotApplicable):
            closed_form.solve("pi", 10, 30, plant)
    with pytest.raises(closed_form.ClosedFormNotApplicable):
        closed_form.solve("pi", 10, 0)


# The metrics solve each damping regime on its own (one formula, shared exponentials);
# the general path evaluates every regime's formula and picks per element. Same bits.
_EDGE_KP = np.array([0.0, 0.0, 5.0, 1e-3, 2 * np.sqrt(0.7 * 30 / 1.0) / 0.7])
_EDGE_KI = np.array([1.0, 1e-6, 1e-9, 1e3, 30.0])  # the last pair: critical damping


@pytest.mark.parametrize("kind", ["pi", "mpi"])
@pytest.mark.parametrize(
    "plant",
    [
        Plant(),
        Plant(mu=0.5, mass=0.8, v0=1.0),
        Plant(mu=0.9, mass=1.2, v0=2.0),
        Plant(v0=0.0),
        Plant(disturbance=-9.81),  # m g + f_d = 0: nothing drives the body
        Plant(disturbance=3.0, v0=0.3),
    ],
)
def test_metrics_are_the_general_formulas_bit_for_bit(kind, plant):
    from slipmj.core.controllers import builtin

    kp, ki = paper_grid()
    kp, ki = np.concatenate([kp, _EDGE_KP]), np.concatenate([ki, _EDGE_KI])
    controller = builtin(kind)
    reference = closed_form.general(controller, kp, ki, plant, 10.0)[:3]
    fast = closed_form.metrics(controller, kp, ki, plant, 10.0)
    both = closed_form.metrics_of((PI, MPI), kp, ki, plant, 10.0)[controller]  # shared work
    regimes = [
        i.size
        for _, i in closed_form._regimes(plant.mu * kp / plant.mass, plant.mu * ki / plant.mass)[0]
    ]
    assert min(regimes[:2]) > 1000  # both main regimes are exercised
    for want, got, joint in zip(reference, fast, both):
        np.testing.assert_array_equal(got, want)
        np.testing.assert_array_equal(joint, want)


@pytest.mark.parametrize("controller", ["pi", "mpi"])
def test_the_time_a_slip_is_reached_against_the_integrator(controller):
    """time_to_slip (bisection on the closed form) against the RK4 integrator's slip
    series, interpolated between its 1 ms samples, to 2e-5 s; inf where the TSD is
    shorter (MPI at K_P 55, 100 stops within 18 mm): the block's 40.5 mm usable slip."""
    from slipmj import simulation

    kp = np.array([10.0, 55.0, 100.0, 10.0, 55.0])
    ki = np.array([10.0, 10.0, 10.0, 500.0, 500.0])
    distance, duration = 0.0405, 0.5
    got = closed_form.time_to_slip(controller, kp, ki, Plant(), distance, duration)
    ref = simulation.simulate(
        "1d", controller, kp, ki, Plant(), duration, record=True, method="integrator"
    )
    for i in range(kp.size):
        slip = ref.slip[i]
        if slip[-1] < distance:
            assert got[i] == np.inf, (kp[i], ki[i])
            continue
        j = int(np.argmax(slip >= distance))  # first sample past it; interpolate back
        t = ref.t[j - 1] + (distance - slip[j - 1]) / (slip[j] - slip[j - 1]) * (
            ref.t[j] - ref.t[j - 1]
        )
        assert got[i] == pytest.approx(t, abs=2e-5), (kp[i], ki[i])
    assert np.isfinite(got).sum() == (4 if controller == "pi" else 2)
