"""The tail bounds against the exact 1-D PI trajectories they bound.

Reference: the closed form, sampled densely over long runs (60 s, so that even the slow
over-damped pairs have reached their end). At random states along each trajectory, the
bounds must not be below what the rest of the exact run does, and the "will not stop"
certificate must never be given to a run that stops later.
"""

import numpy as np
import pytest

from slipmj.core import tail_bound
from slipmj.core.plant import Plant
from slipmj.onedim import closed_form

PLANT = Plant()
DURATION = 60.0  # (s)
T = np.linspace(0.0, DURATION, 60001)  # 1 ms samples


@pytest.fixture(scope="module")
def runs():
    rng = np.random.default_rng(7)
    kp = np.concatenate([rng.uniform(10, 100, 150), [10.0, 10.0, 30.0, 100.0, 100.0]])
    ki = np.concatenate([rng.uniform(10, 500, 150), [20.0, 30.0, 30.0, 10.0, 500.0]])
    return kp, ki, closed_form.solve("pi", kp, ki, PLANT, DURATION, t_eval=T)


def _state(kp, ki, exact, j):
    """The bounds' arguments at sample j of every run (the exact model's h is its slip)."""
    drive = PLANT.mass * PLANT.gravity
    return (kp, ki, PLANT.mass, PLANT.mu, drive, exact.slip[:, j], exact.velocity[:, j])


def test_bounds_hold_along_exact_trajectories(runs):
    kp, ki, exact = runs
    final = exact.slip[:, -1]
    checked = 0
    for j in range(0, T.size - 1, 997):
        sliding = exact.velocity[:, j] > 0
        remaining, force = tail_bound.pi_tail(*_state(kp, ki, exact, j))
        future_force = exact.normal_force[:, j:].max(axis=1)
        true_remaining = final - exact.slip[:, j]
        assert np.all(remaining[sliding] >= true_remaining[sliding] - 1e-9)
        assert np.all(force[sliding] >= future_force[sliding] * (1 - 1e-9))
        checked += sliding.sum()
    assert checked > 1000


def test_bound_is_tight_in_the_over_damped_tail(runs):
    """Where the loop creeps towards m g / (mu K_I), the bound is about twice the truth:
    the energy allows an overshoot past h* as large as the gap below it (measured
    2.00-2.07); ending at a 1e-3 bound costs one slow time constant's ln 2 more."""
    kp, ki, exact = runs
    j = int(np.searchsorted(T, 5.0))
    creeping = np.isnan(exact.stop_time) & (exact.velocity[:, j] > 1e-6)
    remaining, _ = tail_bound.pi_tail(*_state(kp, ki, exact, j))
    true_remaining = exact.slip[:, -1] - exact.slip[:, j]
    ratio = remaining[creeping] / true_remaining[creeping]
    assert creeping.sum() > 20
    assert np.all((ratio >= 1.0) & (ratio < 2.2)), np.percentile(ratio, [0, 50, 100])


def test_will_not_stop_is_never_said_of_a_run_that_stops_later(runs):
    kp, ki, exact = runs
    stop = np.nan_to_num(exact.stop_time, nan=np.inf)
    said = 0
    for j in range(1, T.size, 101):
        sliding = exact.velocity[:, j] > 0
        sure = tail_bound.pi_will_not_stop(*_state(kp, ki, exact, j)) & sliding
        assert not np.any(sure & (stop > T[j]) & np.isfinite(stop)), kp[sure & np.isfinite(stop)]
        said += sure.sum()
    # and it is said of the runs that creep for ever, once their fast mode is gone
    assert said > 0
    j = int(np.searchsorted(T, 2.0))
    never = np.isinf(stop) & (exact.velocity[:, j] > 0)
    zeta2 = (PLANT.mu * kp) ** 2 / (4 * PLANT.mass * PLANT.mu * ki)
    clear = never & (zeta2 > 1.2)
    sure = tail_bound.pi_will_not_stop(*_state(kp, ki, exact, j))
    assert clear.sum() > 20 and np.all(sure[clear])


def test_applies_only_to_the_linear_coulomb_loop():
    one = dict(
        tau=[0.0, 0.1, 0.0, 0.0], viscous=[0.0, 0.0, 1.0, 0.0], stribeck=[False, False, False, True]
    )
    assert tail_bound.applies(monotonic=False, noise_psd=0.0, **one).tolist() == [
        True,
        False,
        False,
        False,
    ]
    assert not tail_bound.applies(monotonic=True, noise_psd=0.0, **one).any()
    assert not tail_bound.applies(monotonic=False, noise_psd=1e-5, **one).any()


def test_no_equilibrium_means_no_bound():
    remaining, force = tail_bound.pi_tail(10.0, 0.0, 1.0, 0.7, 9.81, 0.1, 0.5)
    assert np.isinf(remaining) and np.isinf(force)
    assert not tail_bound.pi_will_not_stop(10.0, 0.0, 1.0, 0.7, 9.81, 0.1, 0.5)


def test_a_certified_run_creeps_up_to_h_star_from_below(runs):
    """Where the certificate is given, the rest of the exact run slips at most h* - h (and
    in the creeping tail nearly that)."""
    kp, ki, exact = runs
    final = exact.slip[:, -1]
    drive = PLANT.mass * PLANT.gravity
    seen = 0
    for j in range(1, T.size - 1, 211):
        sure = tail_bound.pi_will_not_stop(*_state(kp, ki, exact, j)) & (exact.velocity[:, j] > 0)
        creep = tail_bound.pi_creep_remaining(ki, PLANT.mu, drive, exact.slip[:, j])
        true_remaining = final - exact.slip[:, j]
        assert np.all(creep[sure] >= true_remaining[sure] - 1e-9)
        seen += sure.sum()
    assert seen > 1000
