"""The measured causes behind the free-object rungs (``slipmj ladder physics``), each
against its closed form: the torsion a patch holds, gravity's whole twist torque, what
the tactile sensor's magnitudes cannot see, and the pads walking off a turned block's
face."""

from __future__ import annotations

import math

import pytest

from slipmj.analysis import grasp_physics as gp


def test_the_torsion_onset_is_the_patch_with_its_torsional_term():
    """At mu_static 1.0 and 20 N: f_n sqrt((mu r)^2 + mu_t^2) = 0.2267 N m; MuJoCo's onset
    (bisection to 0.2 / 2^8 of it) within 0.5 %, the solver-free check to 1e-6, and the
    lever alone (mu f_n r) 6.4 % low."""
    t = gp.torsion(1.0, steps=8)
    closed = 20.0 * math.sqrt((1.0 * gp.LEVER) ** 2 + 0.004**2)
    assert t["closed_form_Nm"] == pytest.approx(closed, rel=1e-12)
    assert t["closed_form_Nm"] == pytest.approx(0.2267, abs=1e-4)
    assert t["mujoco_onset_Nm"] == pytest.approx(closed, rel=5e-3)
    assert t["check_Nm"] == pytest.approx(closed, rel=1e-6)
    assert t["lever_only_Nm"] / closed == pytest.approx(0.936, abs=1e-3)


@pytest.fixture(scope="module")
def twist():
    return gp.twist_and_tactile(0.01)


def test_the_twist_torque_is_gravitys_whole_moment(twist):
    """Gravity's moment about the pads' normal through their centre, over the whole run of
    the block 10 mm off-centre (MPI 55/140, it turns 0.28 rad and is held): m g ((e + y_c)
    cos(theta) - (d + s) sin(theta)) to 1e-12 N m; without the pads' drift y_c across the
    block the formula is more than 10 % of the initial m g e off."""
    assert twist["held"] and 0.2 < twist["largest_turn_rad"] < 0.4
    assert twist["twist_initial_Nm"] == pytest.approx(1.0 * 9.81 * 0.01, rel=1e-12)
    assert twist["twist_with_pads_across_worst_error_Nm"] < 1e-12
    assert twist["twist_formula_worst_error_Nm"] > 0.1 * twist["twist_initial_Nm"]
    assert 1e-4 < twist["pads_across_block_largest_m"] < 5e-3


def test_the_tactile_sensor_sees_magnitudes_and_not_the_sideways_slip(twist):
    """The sensor's channels are |v . y| and |v . z|: the stop's upward rebound reads as
    downward slip (so the reading differs from the signed slip at the pads' centre), and
    the sideways slip omega x lever at the pad points, more than 5 % of the start's 1 m/s,
    is in neither channel."""
    assert twist["slip_upward_largest_m_s"] > 0.0
    assert twist["tactile_worst_error_m_s"] >= twist["slip_upward_largest_m_s"]
    assert twist["sideways_slip_largest_m_s"] > 0.05
    assert twist["along_slip_largest_m_s"] == pytest.approx(1.0, rel=1e-9)


def test_a_turned_block_loses_its_first_contact_at_the_faces_edge():
    """PI 100/500 with the centre of mass 15 mm off-centre turns the block until a pad
    point passes the face's half width (20 mm): the first point goes within 0.2 mm of the
    edge, after a turn of more than 0.5 rad."""
    f = gp.face(duration=0.15)
    loss = f["first_loss"]
    assert loss is not None and f["fewest_points"] < f["points_at_start"]
    assert loss["pad_points_across_m"] == pytest.approx(gp.FACE_HALF[0], abs=2e-4)
    assert loss["pad_points_along_m"] < gp.FACE_HALF[1]
    assert loss["turn_rad"] > 0.5
