"""The bar is held by MuJoCo's contact friction, and that friction is Coulomb's.

References are independent of the MuJoCo model: free fall (v0 t + g t^2 / 2), the exact
1-D closed form, and the model's own state (a held bar must not move).
"""

import warnings

import numpy as np
import pytest

from slipmj.core.plant import Plant
from slipmj.errors import PlantError
from slipmj.gripper import friction, loop
from slipmj.gripper import simulate as _simulate
from slipmj.gripper.settings import GripperSettings
from slipmj.onedim import closed_form

G = 9.81  # (m/s^2), Plant's default
#: These physics checks run at 0.1 ms, ten times finer than the scene's step, where the
#: controller's one-step delay is small against the tolerances checked here.
DT = 1e-4  # (s)
#: MuJoCo's floor on friction coefficients (mjMINMU): a pair of friction 0 keeps this.
MJ_MIN_MU = 1e-5


def simulate(*args, **kwargs):
    return _simulate.simulate(*args, **{"timestep": DT, **kwargs})


def simulate_variants(*args, **kwargs):
    return _simulate.simulate_variants(*args, **{"timestep": DT, **kwargs})


def test_frictionless_pads_let_the_bar_fall_freely(monkeypatch):
    """With the pairs' coefficient 0, MPI squeezes up to hundreds of N and the bar falls.

    Euler's slip is v0 t + g t^2 / 2 + g t dt / 2 (a right Riemann sum of v = v0 + g t);
    MuJoCo keeps a friction coefficient of at least 1e-5, which can take off at most
    1e-5 times the double integral of the normal force over the mass. Measured: the slip
    falls short of Euler's free fall by that amount to 0.3 % (0.56 mm after 1.73 m, at
    up to 1450 N): all the friction there is comes through the contacts' coefficient.
    """

    def frictionless(stuck, speed, plant, normal):
        return np.zeros_like(plant.mu)

    monkeypatch.setattr(friction, "coefficient", frictionless)
    r = simulate("mpi", [20.0, 100.0], [30.0, 500.0], duration=0.5, record=True)
    t = r.t
    free = 1.0 * t + 0.5 * G * t**2 + 0.5 * G * t * DT
    impulse = np.concatenate(
        [
            np.zeros((2, 1)),
            np.cumsum(0.5 * np.diff(t) * (r.normal_force[:, 1:] + r.normal_force[:, :-1]), axis=1),
        ],
        axis=1,
    )
    double = np.concatenate(
        [
            np.zeros((2, 1)),
            np.cumsum(0.5 * np.diff(t) * (impulse[:, 1:] + impulse[:, :-1]), axis=1),
        ],
        axis=1,
    )
    deficit = free - r.slip
    assert np.all(deficit >= -1e-9), deficit.min()
    assert np.all(deficit <= 1.05 * MJ_MIN_MU * double + 1e-9)
    assert r.mnf.tolist() == pytest.approx([169.8, 1453], rel=2e-3)  # the squeeze was real
    assert not r.stopped.any()
    # the same runs with the pads' friction: the exact model's slip
    monkeypatch.undo()
    held = simulate("mpi", [20.0, 100.0], [30.0, 500.0], duration=0.5)
    exact = closed_form.solve("mpi", [20.0, 100.0], [30.0, 500.0], Plant(), 0.5)
    np.testing.assert_allclose(held.tsd, exact.tsd, rtol=1e-3)


@pytest.fixture()
def no_early_end(monkeypatch):
    """Runs to the end even once every bar has been stuck (to watch it stay put)."""
    monkeypatch.setattr(loop, "SETTLED_HOLD", np.inf)


def test_a_stopped_bar_does_not_creep(no_early_end):
    """After PI 10/30 and MPI 20/30 stop, the bar stays put: measured |v| below 1e-18
    m/s from 20 ms after the stop (bound 1e-15 m/s, i.e. 1e-12 mm/s)."""
    for kind, kp, ki in (("pi", 10.0, 30.0), ("mpi", 20.0, 30.0)):
        r = simulate(kind, kp, ki, duration=1.5, record=True)
        after = r.t >= r.stop_time[0] + 0.02
        assert after.sum() > 400
        assert np.abs(r.velocity[0, after]).max() < 1e-15
        creep = (r.slip[0, -1] - r.slip[0, after][0]) / (r.t[-1] - r.t[after][0])
        assert abs(creep) < 1e-15, f"{kind}: creep {creep:.3g} m/s"
        assert r.extras["ended_at"][0] == 1.5


def test_borderline_stop_of_pi_10_20():
    """PI K_P = 10, K_I = 20 (paper Fig. 4) stops at 2.21860 s in the exact model, where
    static friction only just holds the bar; MuJoCo measured 2.2195 s (one contact time
    constant and the step's sampling). A velocity threshold of 1e-3 m/s stopped it at
    2.03 s; calling 99.9 % of the cone "on the cone" made it never stop."""
    exact = closed_form.solve("pi", 10.0, 20.0, Plant(), 3.0)
    r = simulate("pi", 10.0, 20.0, duration=3.0)
    assert exact.stop_time[0] == pytest.approx(2.21860, abs=1e-5)
    assert r.stop_time[0] == pytest.approx(exact.stop_time[0], abs=3e-3)
    assert r.tsd[0] == pytest.approx(exact.tsd[0], rel=1e-4)


def test_noslip_results_do_not_depend_on_the_finger_mass():
    """The default solver keeps the main solver's friction inside its cone, so the contact
    force is the actuator's and 0.1 g and 50 g fingers give the same run (measured to
    1e-7 relative); both are the exact model's within 0.05 % (trapezoid TSD)."""
    runs = {}
    for mass in (1e-4, 5e-2):
        s = GripperSettings(finger_mass=mass)
        runs[mass] = [
            simulate(kind, kp, ki, duration=1.0, settings=s)
            for kind, kp, ki in (("pi", 10.0, 30.0), ("mpi", 20.0, 30.0))
        ]
    for light, heavy in zip(runs[1e-4], runs[5e-2]):
        np.testing.assert_allclose(light.mnf, heavy.mnf, rtol=1e-6)
        np.testing.assert_allclose(light.tsd, heavy.tsd, rtol=1e-6)
        assert heavy.extras["contact_force_rms_dev"][0] < 1e-6
        exact = closed_form.solve(heavy.controller, heavy.kp, heavy.ki, Plant(), 1.0)
        np.testing.assert_allclose(heavy.mnf, exact.mnf, rtol=5e-4)
        np.testing.assert_allclose(heavy.tsd, exact.tsd, rtol=5e-4)


def test_coupled_friction_departs_more_as_the_finger_grows():
    """MuJoCo's standard coupled friction pushes a sliding pad away at about mu times the
    slip speed, and a heavier finger returns later and harder: the contact force chatters
    and MPI 20/30's slip comes out short. Measured (sphere pads, 3 s): TSD -0.07 %,
    -0.55 %, -3.3 %, -11.4 % and rms chatter 0.48, 0.97, 2.8, 6.1 of the applied force at
    0.1 g, 1 g, 10 g, 50 g."""
    exact = closed_form.solve("mpi", 20.0, 30.0, Plant(), 1.0).tsd[0]
    errors, chatter = [], []
    for mass in (1e-4, 1e-3, 1e-2, 5e-2):
        r = simulate(
            "mpi",
            20.0,
            30.0,
            duration=1.0,
            settings=GripperSettings(finger_mass=mass, contact="coupled"),
        )
        errors.append(r.tsd[0] / exact - 1)
        chatter.append(r.extras["contact_force_rms_dev"][0])
    assert np.all(np.diff(np.abs(errors)) > 0), errors
    assert np.all(np.diff(chatter) > 0), chatter
    assert abs(errors[0]) < 0.005 and abs(errors[-1]) > 0.05, errors


@pytest.mark.filterwarnings("ignore:.*faster than the MuJoCo step")  # K_P = 1e6 is, too
def test_a_saturated_command_is_clamped_and_said():
    """MPI with K_P = 1e6 commands 1e6 N on a 5000 N actuator: MNF is the 5000 N it
    applied, and one warning says how many saturated and the largest command."""
    with pytest.warns(UserWarning, match=r"1 of 2 simulation\(s\) commanded more .* 1e\+06 N"):
        r = simulate("mpi", [1e6, 20.0], [0.0, 30.0], duration=0.05)
    assert r.mnf[0] == 5000.0 and r.extras["mnf_command"][0] == pytest.approx(1e6)
    assert r.extras["saturated"].tolist() == [True, False]
    assert r.mnf[1] == pytest.approx(20.0)


def test_non_physical_plants_are_refused_or_flagged():
    """A bar lighter than 1/100 of a finger is refused (the contact cannot follow the
    finger); a loop faster than the step is warned about, and a bar that MuJoCo pushes up
    against gravity is marked diverged, not reported as a negative slip."""
    with pytest.raises(PlantError, match="too light"):
        simulate("pi", 10.0, 30.0, Plant(mass=1e-6), duration=0.01)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = simulate("mpi", 20.0, 30.0, Plant(mass=1e-3), duration=0.01)
    text = " ".join(str(w.message) for w in caught)
    assert "faster than the MuJoCo step" in text and "meaningless" in text
    assert "upwards" in text and r.diverged[0] and np.isnan(r.tsd[0])
    # with lighter fingers the same bar is allowed, and a slower loop agrees with the exact model
    s = GripperSettings(finger_mass=1e-4)
    light = simulate_variants("mpi", 0.02, 0.03, Plant(mass=1e-3), duration=0.5, settings=s)
    exact = closed_form.solve("mpi", 0.02, 0.03, Plant(mass=1e-3), 0.5)
    np.testing.assert_allclose(light.tsd, exact.tsd, rtol=1e-3)
