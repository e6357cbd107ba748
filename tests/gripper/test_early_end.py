"""Each MuJoCo simulation ends once it is done, and that changes MNF and TSD by at most
1e-6 relative and the stop time not at all.

Reference: the same simulations stepped to the full duration (``end_early=False``), in
the same batch layout. Pairs: a uniform sample of the paper grid
plus the corners and the borderline stops of Figs. 3-4, at the scene's step; 10 s PI runs
(the ones that never stop are continued in closed form) and 5 s MPI runs (every MPI run
ends settled by 1.54 s: the other 3.5 s show that a held bar does not creep, at half the
cost of the full 10 s reference).
"""

import numpy as np
import pytest

from slipmj.core import sliding_pi
from slipmj.core.grids import paper_grid
from slipmj.gripper import loop
from slipmj.gripper.simulate import simulate

DURATION = {"pi": 10.0, "mpi": 5.0}  # (s)


def _pairs():
    kp, ki = paper_grid()
    kp, ki = kp[::541], ki[::541]  # 83 pairs over every K_P row
    # and two loops just under critical damping: 17/51 oscillates so slowly that it is
    # continued at 5.6 s, 22/87 comes to rest at 2.2 s with friction on its cone (neither
    # stuck nor continued: stepped to the end)
    extra_kp, extra_ki = (
        [10.0, 10.0, 10.0, 100.0, 100.0, 30.0, 17.0, 22.0],
        [10.0, 20.0, 30.0, 10.0, 500.0, 30.0, 51.0, 87.0],
    )
    return np.concatenate([kp, extra_kp]), np.concatenate([ki, extra_ki])


KP, KI = _pairs()


@pytest.fixture(scope="module", params=["pi", "mpi"])
def runs(request):
    kind = request.param
    early = simulate(kind, KP, KI, duration=DURATION[kind])
    full = simulate(kind, KP, KI, duration=DURATION[kind], end_early=False)  # no end at all
    return kind, early, full


#: The early ends' promise: MNF and TSD those of the run stepped to the end within this (-).
EXACT = 1e-6


def test_ended_runs_keep_their_metrics_within_1e_6(runs):
    kind, early, full = runs
    assert np.all(full.extras["ended_at"] == DURATION[kind])
    assert not full.extras["continued"].any()
    np.testing.assert_allclose(early.tsd, full.tsd, rtol=EXACT, atol=0)
    np.testing.assert_allclose(early.mnf, full.mnf, rtol=EXACT, atol=0)
    np.testing.assert_array_equal(early.stop_time, full.stop_time)
    np.testing.assert_array_equal(early.finite_slip, full.finite_slip)
    np.testing.assert_array_equal(early.extras["dropped"], full.extras["dropped"])


def test_settled_runs_are_exact_and_the_others_untouched(runs):
    """A run that ended stuck and at rest has the full run's metrics bit for bit (a held
    bar does not creep); a run stepped to the end is bit for bit the same as in a batch
    where none ended (stepping only the live simulations does not disturb them)."""
    kind, early, full = runs
    ended = early.extras["ended_at"] < DURATION[kind]
    continued = early.extras["continued"]
    settled = ended & ~continued
    whole = ~ended
    for key in ("mnf", "tsd", "stop_time"):
        a, b = getattr(early, key), getattr(full, key)
        np.testing.assert_array_equal(a[settled | whole], b[settled | whole], err_msg=key)
    if kind == "mpi":  # MPI always stops: every run ends settled, soon
        assert np.all(settled) and np.max(early.extras["ended_at"]) < 2.0
    else:  # PI: the stopping ones settle, the creeping ones are continued
        assert settled.sum() >= 20 and continued.sum() >= 50
        assert np.all(np.isnan(early.stop_time[continued]))


def test_ending_early_saves_most_of_the_steps(runs):
    kind, early, full = runs
    saved = 1 - early.extras["ended_at"].sum() / full.extras["ended_at"].sum()
    assert saved > {"pi": 0.95, "mpi": 0.95}[kind], saved


def test_continued_runs_end_once_the_pads_have_settled(runs):
    """A run is continued once MuJoCo's steps are the sliding recurrence: the pads'
    contact force settled on the actuator's, within the loop's fast time constants
    (0.035-0.4 s on the paper grid, measured), never at the first look."""
    kind, early, _ = runs
    if kind == "pi":
        continued = early.extras["continued"]
        ended = early.extras["ended_at"]
        assert np.all(ended[continued] >= 2 * loop.END_CHECK_DT)
        _, _, disc = sliding_pi.pi_modes(KP, KI, 1.0, 0.7)
        over_damped = continued & (disc > 0)
        assert np.all(ended[over_damped] < 0.6), ended[over_damped].max()
        # the slowly oscillating 17/51 is continued too, before the end
        slow = (KP == 17.0) & (KI == 51.0)
        assert continued[slow].all() and np.all(ended[slow] < DURATION["pi"])


def test_the_continued_end_waits_while_series_are_recorded():
    """Recorded series are filled with their last value after an end, which is only
    exact for a settled run: with ``record=True`` no run is continued."""
    r = simulate("pi", [100.0, 10.0], [50.0, 30.0], duration=3.0, record=True)
    assert r.extras["ended_at"][0] == 3.0 and not r.extras["continued"][0]
    assert r.extras["ended_at"][1] < 3.0  # PI 10/30 stops at 0.95 s and settles
    np.testing.assert_array_equal(r.slip[1, -5:], r.slip[1, -1])


def test_a_bar_that_would_slip_off_the_pads_is_seen_to_drop():
    """PI whose final slip m g / (mu K_I) (with a disturbance) lies just past the pads'
    end: it must not be continued past the drop (an earlier early end reported a held
    bar with TSD 3.044 m where the full run drops it)."""
    from slipmj.core.plant import Plant

    plant = Plant(disturbance=90.19)
    early = simulate("pi", 23.15, 46.88, plant, duration=5.0)
    full = simulate("pi", 23.15, 46.88, plant, duration=5.0, end_early=False)
    assert full.extras["dropped"][0] and early.extras["dropped"][0]
    assert not early.finite_slip[0] and not full.finite_slip[0]


def test_a_users_controller_is_stepped_to_the_end():
    """Only the built-in laws end early: a user's class might change its command while
    the bar is held. examples/user_pi.py (the built-in PI's law) then gives the built-in's
    numbers bit for bit when the built-in is stepped to the end too."""
    from pathlib import Path

    from slipmj.core.controllers import Controller

    path = Path(__file__).resolve().parents[2] / "examples" / "user_pi.py"
    user = Controller(f"{path}:UserPI")
    got = simulate(user, [10.0, 100.0], [30.0, 300.0], duration=2.0)
    built_in = simulate("pi", [10.0, 100.0], [30.0, 300.0], duration=2.0, end_early=False)
    assert np.all(got.extras["ended_at"] == 2.0)
    for key in ("mnf", "tsd", "stop_time"):
        np.testing.assert_array_equal(getattr(got, key), getattr(built_in, key))


def test_soft_pads_with_coulomb_friction_are_continued_exactly_too():
    """L1's soft pads hold by Coulomb friction (noslip), so once the pads' spring has
    settled MuJoCo's steps pass the recurrence's test and the PI runs that never stop are
    continued there too; the regularised soft pads creep and never are. Reference: the
    same runs on L1 stepped to the end, 3 s."""
    from slipmj.ladder import rungs

    settings = rungs.rung("L1").settings
    kp, ki = np.array([100.0, 50.0, 30.0, 60.0, 10.0]), np.array([10.0, 100.0, 50.0, 30.0, 30.0])
    early = simulate("pi", kp, ki, duration=3.0, settings=settings)
    full = simulate("pi", kp, ki, duration=3.0, settings=settings, end_early=False)
    assert early.extras["continued"].sum() >= 3
    np.testing.assert_allclose(early.tsd, full.tsd, rtol=EXACT, atol=0)
    np.testing.assert_allclose(early.mnf, full.mnf, rtol=EXACT, atol=0)
    np.testing.assert_array_equal(early.stop_time, full.stop_time)
    creeping = simulate(
        "pi", kp[:1], ki[:1], duration=0.2, settings=settings.replace(contact="soft-regularised")
    )
    assert not creeping.extras["continued"].any()
