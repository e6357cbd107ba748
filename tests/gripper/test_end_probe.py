"""When runs end, as the estimate predicts it: the loop's own end rules on every kind of
object (a free one is never continued; an object leaves the grasp at its usable slip), and
where the load turns the object, the probe of a few gains on the model, each checked
against the same runs stepped to their ends."""

from __future__ import annotations

import numpy as np
import pytest

from slipmj import simulation
from slipmj.core.controllers import PI
from slipmj.core.plant import Plant
from slipmj.gripper import end_probe, run_cost
from slipmj.gripper.loop import END_CHECK_DT
from slipmj.ladder import rungs

#: The 3 x 3 sub-grid of the paper's (N s/m, N/m).
KP = np.repeat([10.0, 55.0, 100.0], 3)
KI = np.tile([10.0, 80.0, 500.0], 3)


def _settings(rung: str):
    settings = rungs.rung(rung).settings
    return settings.with_timestep(simulation.mujoco_timestep(None, settings))


def _stepped_ends(settings, kp, ki, duration) -> np.ndarray:
    result = simulation.simulate("mujoco", PI, kp, ki, Plant(), duration, gripper=settings)
    return np.asarray(result.extras["ended_at"], float)


def test_a_free_object_s_pi_runs_are_not_continued():
    """The jaws hold a free box: the loop never continues its PI runs by the bar's
    recurrence, so those that never stop and whose slow mode is still far from its end
    run to the end (the estimate once ended them after nine fast time constants,
    0.13-0.24 s); the one that stops ends at its 1-D stop plus the hold. Against the runs
    stepped, within one end check."""
    settings = _settings("L3-jaws")
    rules = run_cost.end_rules(settings)
    assert rules.settled and not rules.continued and not rules.turns
    kp, ki, duration = np.array([55.0, 10.0, 100.0]), np.array([10.0, 500.0, 80.0]), 0.4
    predicted = run_cost.expected_ends(PI, kp, ki, Plant(), duration, rules)
    assert predicted[0] == predicted[2] == duration
    ended = _stepped_ends(settings, kp, ki, duration)
    np.testing.assert_allclose(ended, predicted, atol=END_CHECK_DT + 1e-9)


def test_a_free_object_s_decaying_pi_slide_ends_where_its_1d_modes_say():
    """PI 100/500, 80/500 and 70/400 never stop; the loop ends them once their slow
    mode's geometric rest is 1 % of the slip and the fast mode has left the ratios
    (0.725, 0.495 and 0.565 s in the jaws): the 1-D modes predict 0.72, 0.485, 0.555 s.
    Against the runs stepped, within 30 ms."""
    settings = _settings("L3-jaws")
    rules = run_cost.end_rules(settings)
    assert rules.decaying and not rules.continued
    kp, ki, duration = np.array([100.0, 80.0, 70.0]), np.array([500.0, 500.0, 400.0]), 1.4
    predicted, kinds = run_cost.predicted_ends(PI, kp, ki, Plant(), duration, rules)
    assert list(kinds) == [run_cost.CONTINUED] * 3
    ended = _stepped_ends(settings, kp, ki, duration)
    assert (ended < 0.8).all()
    np.testing.assert_allclose(ended, predicted, atol=0.03)


def test_a_block_that_leaves_the_grasp_ends_where_its_slip_passes_the_pads():
    """The centred block leaves the grasp after 40.5 mm of slip: the runs whose 1-D slip
    gets there end where it does (0.039, 0.097 and 0.21 s), the one that stops short of
    it (K_I 500) settles. Against the runs stepped, within 10 ms (the 1-D release against
    MuJoCo's, whose controller acts on a 1 ms sample of the tactile slip)."""
    settings = _settings("L3-block")
    rules = run_cost.end_rules(settings)
    assert rules.usable_slip == pytest.approx(0.0405) and not rules.turns
    kp, ki, duration = np.array([10.0, 55.0, 100.0, 55.0]), np.array([10.0, 80.0, 10.0, 500.0]), 0.3
    predicted, kinds = run_cost.predicted_ends(PI, kp, ki, Plant(), duration, rules)
    assert list(kinds) == [run_cost.RELEASED] * 3 + [run_cost.SETTLED]
    ended = _stepped_ends(settings, kp, ki, duration)
    np.testing.assert_allclose(ended, predicted, atol=0.01)


def test_an_off_centre_load_is_measured_by_the_probe():
    """The 15 mm off-centre block turns in the grasp: its runs drop sooner or settle
    later than the 1-D model says (which puts the latest end at 0.72 s, PI 100/500's
    decaying end; they all end by 0.46 s). The probe steps 3 of the 9 gains and scales
    the rest; against the same 9 runs stepped: the sum of their ends within 30 % (the
    estimate's band), the latest within 10 %."""
    settings = _settings("L3-block-com15mm")
    rules = run_cost.end_rules(settings)
    assert rules.turns
    duration = 1.0
    one_d = run_cost.expected_ends(PI, KP, KI, Plant(), duration, rules)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(end_probe, "PROBE_RUNS", 3)
        probed, probe = end_probe.probed_ends(PI, KP, KI, Plant(), duration, settings, rules, 2)
    assert probe.kp.size == 3 and probe.horizon == end_probe.PROBE_HORIZON
    ended = _stepped_ends(settings, KP, KI, duration)
    assert one_d.max() > 1.5 * ended.max()  # what the probe has to find
    assert probed.sum() == pytest.approx(ended.sum(), rel=0.3)
    assert probed.max() == pytest.approx(ended.max(), rel=0.1)
    for one_kp, one_ki, m in zip(probe.kp, probe.ki, probe.measured):  # its own: the same
        i = int(np.flatnonzero((one_kp == KP) & (one_ki == KI))[0])
        assert m == pytest.approx(ended[i], abs=1e-9)
