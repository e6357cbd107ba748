"""Free objects held by friction alone (docs/ladder-physics.md): the torsion a patch grasp
holds against its closed form and the solver-free check, a held off-centre block against
the check, the release of a block that slips out of the grasp against the same run
stepped through its fall, and the early end of every free-object rung against runs
stepped to the end."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from slipmj.core.holdable import least_cone_use
from slipmj.gripper import grasp_hold
from slipmj.gripper import loop as loop_module
from slipmj.gripper import model as mm
from slipmj.gripper.settings import GripperSettings
from slipmj.gripper.simulate import simulate
from slipmj.gripper.single_run import single_run, squeezed_block
from slipmj.ladder import rungs

#: The patch pads' points: (+-7.5, +-7.5) mm from the pad's centre; torsion 4 mm.
LEVER = np.hypot(0.0075, 0.0075)  # (m)
MU_T = 0.004  # (m)


def _twist_rate(torque: float, mu: float) -> float:
    """The block's turn rate (rad/s) after 50 ms of a torque (N m) about the pads' normal,
    held (the stuck impratio)."""
    model, index, data = squeezed_block(mu, stuck=True)
    data.qfrc_applied[index.obj_dof + 3] = torque  # the body's x: the pads' normal
    for _ in range(200):
        mujoco.mj_step(model, data)
    return float(abs(data.qvel[index.obj_dof + 3]))


@pytest.mark.parametrize("mu", [0.7, 1.0])
def test_a_patch_holds_the_torsion_of_its_closed_form(mu):
    """Four points per pad at lever r hold f_n sqrt((mu r)^2 + mu_t^2) about the pads'
    normal (0.1687 N m at mu 0.7 and 20 N, 0.2267 at 1.0; mu f_n r alone is 12 % low):
    MuJoCo's contacts hold 0.5 % below it and turn 0.5 % above it (with the stuck
    impratio, as a held object has it), and the solver-free check of the same contacts
    gives the same capacity."""
    capacity = 20.0 * np.sqrt((mu * LEVER) ** 2 + MU_T**2)
    assert 20.0 * mu * LEVER / capacity == pytest.approx({0.7: 0.880, 1.0: 0.936}[mu], abs=1e-3)
    assert _twist_rate(0.995 * capacity, mu) < 1e-12
    assert _twist_rate(1.005 * capacity, mu) > 1e-2
    model, index, data = squeezed_block(mu)
    mujoco.mj_forward(model, data)
    contacts, _ = grasp_hold.grasp_contacts(model, data, index, mu)
    hold = least_cone_use(contacts, np.zeros(3), np.array([capacity, 0.0, 0.0]))
    assert hold.cone_use == pytest.approx(1.0, abs=1e-4)  # the contact points' 1 um offsets


def _run(settings, kind, kp, ki, duration, **ends):
    run = single_run(settings, kind, kp, ki, duration, **ends)
    return run.model, run.stepper, run.loop, run.controller


def test_a_held_off_centre_block_is_holdable_by_the_solver_free_check():
    """MPI 55/140 holds the block with its centre of mass 10 mm off the axis (after a
    swing of 0.28 rad). Its own contact forces are a holding set, so the least cone use
    (at mu_static) with MuJoCo's normal forces is at most theirs, and with the pads'
    forces spread freely at most that."""
    settings = rungs.rung("L3-block-com10mm").settings
    model, stepper, loop, _ = _run(settings, "mpi", 55.0, 140.0, 0.3, end_settled=False)
    while loop.advance():
        pass
    assert loop.stuck[0] and loop.max_rotation[0] > 0.2
    own = float(stepper.max_cone_use(loop.mu_used)[0])  # MuJoCo's contacts, mu_static 1
    mujoco.mj_forward(model, stepper.data)
    hold = grasp_hold.hold_of(model, stepper.data, stepper.index, 1.0)
    assert hold.spread.cone_use <= own + 1e-6 and own < 1.0
    assert hold.free.cone_use <= hold.spread.cone_use + 1e-6
    assert hold.free.holdable and hold.free.cone_use > 0.05


def test_a_block_that_slips_out_is_released_at_the_usable_slip():
    """MPI 20/30 slips 0.119 m in the 1-D model, more than the block's 40.5 mm: the run
    ends on the step its slip passes the usable slip, with that step's MNF and TSD, the
    same as the run stepped on through the fall had there."""
    settings = rungs.rung("L3-block").settings
    model, stepper, loop, controller = _run(settings, "mpi", 20.0, 30.0, 0.5)
    usable, dt = stepper.index.usable_slip, model.opt.timestep
    assert usable == pytest.approx(0.0405)
    while loop.advance():
        pass
    early = loop.result(controller, "mujoco-single", 0.5)
    release = early.extras["release_slip"][0]
    v = stepper.velocity[0]
    assert early.extras["dropped"][0] and not early.finite_slip[0]
    assert 0.0 < release - usable <= v * dt + 1e-12
    assert early.extras["ended_at"][0] < 0.1
    # the reference: the same run stepped on, its metrics taken where it passed the slip
    _, ref_stepper, ref, _ = _run(settings, "mpi", 20.0, 30.0, 0.5, end_at_release=False)
    at_release = None
    while ref.advance():
        if at_release is None and ref_stepper.slip_in_grasp()[0] > usable:
            tsd = ref_stepper.slip[0] + 0.5 * dt * (1.0 - ref_stepper.velocity[0])
            at_release = (ref.mnf[0], tsd)
    full = ref.result(controller, "mujoco-single", 0.5)
    assert early.mnf[0] == at_release[0] and early.tsd[0] == pytest.approx(at_release[1], 1e-12)
    assert full.tsd[0] > 5.0 * early.tsd[0]  # the fall the released run does not count


FREE_RUNGS = ("L2", "L3-block", "L3-block-com10mm", "L3-block-com15mm", "L3-finger", "L3-jaws")
#: Gains that hold the object soon on every free rung, and one that drops the block.
KP, KI = [100.0, 55.0, 40.0, 20.0], [30.0, 140.0, 80.0, 30.0]


@pytest.mark.parametrize("name", FREE_RUNGS)
def test_held_free_objects_end_early_with_the_full_runs_metrics(name):
    """A held object ends its run once it is stuck with margin and at rest; its MNF and TSD
    are then those of the run stepped to the end within 1e-6, with the same stop."""
    settings = rungs.rung(name).settings
    early = simulate("mpi", KP, KI, duration=0.4, settings=settings)
    full = simulate("mpi", KP, KI, duration=0.4, settings=settings, end_early=False)
    ended = early.extras["ended_at"] < 0.4
    assert ended[:2].all()  # MPI 100/30 and 55/140 hold every object within 0.1 s
    np.testing.assert_array_equal(early.extras["dropped"], full.extras["dropped"])
    np.testing.assert_array_equal(early.stop_time, full.stop_time)
    np.testing.assert_allclose(early.mnf, full.mnf, rtol=1e-6)
    np.testing.assert_allclose(early.tsd, full.tsd, rtol=1e-6)
    assert not early.diverged.any()


def test_a_near_critical_pi_slide_ends_on_its_two_modes_sum():
    """Near critical damping (PI 61/464, 51/361 on the block: rates 9.9 and 33 /s) the fast
    mode still lives when noslip first reaches its cap (0.6 s) and one mode never fits
    while the solver is converged; the two-mode fit ends the runs at 0.17-0.21 s, their
    TSD that of the runs stepped to 0.55 s (no capped step) within 1e-7 (measured 7e-9)."""
    settings = rungs.rung("L3-block").settings
    kp, ki = [61.124, 50.77], [463.54, 360.89]
    early = simulate("pi", kp, ki, duration=0.55, settings=settings)
    full = simulate("pi", kp, ki, duration=0.55, settings=settings, end_early=False)
    assert early.extras["continued"].all() and (early.extras["ended_at"] < 0.25).all()
    assert (full.extras["noslip_capped_steps"] == 0).all()
    np.testing.assert_array_equal(early.mnf, full.mnf)
    np.testing.assert_allclose(early.tsd, full.tsd, rtol=1e-7)


def test_a_decaying_pi_slide_on_a_free_object_ends_on_its_geometric_sum():
    """PI 100/500 never stops (its slow root, 5.42 /s on the block): MuJoCo's slip
    increments shrink by q = 0.9733 per 5 ms to 8 digits, so its run ends near 0.7 s with
    the geometric sum of the rest added; MNF and TSD are those of the run stepped to the end
    within 1e-6 (measured 1.4e-13 on the block, 7.5e-10 in the jaws), no stop in either.
    On the block the shipped noslip meets its tolerance on every step of the stepped run
    (none capped), so the reference is MuJoCo's converged physics. PI 30/140's two modes
    (7 and 14 /s) are both alive at 1 s: it ends on the two modes' sum at 0.59 s. PI
    100/30's slow mode (0.3 /s) leaves far more than 1 % of its slip to come until the
    run's own end is near: it ends at 1.385 s, three checks before it. PI 55/500 sticks
    and ends settled."""
    for name, kp, ki in (
        ("L3-block", [100.0, 55.0], [500.0, 500.0]),
        ("L3-jaws", [100.0, 80.0, 30.0, 100.0], [500.0, 500.0, 140.0, 30.0]),
    ):
        settings = rungs.rung(name).settings
        early = simulate("pi", kp, ki, duration=1.4, settings=settings)
        full = simulate("pi", kp, ki, duration=1.4, settings=settings, end_early=False)
        summed = early.extras["continued"]
        assert summed[0] and early.extras["ended_at"][0] < 0.8, name
        if name == "L3-jaws":
            assert summed[1] and summed[2] and early.extras["ended_at"][2] < 1.4
            assert early.extras["ended_at"][3] > 1.35
        else:  # converged to the tolerance on every step it took
            assert full.extras["noslip_capped_steps"][0] == 0
            assert np.isfinite(early.stop_time[1]) and early.extras["ended_at"][1] < 0.2
        assert np.isnan(early.stop_time[summed]).all()
        np.testing.assert_array_equal(early.stop_time, full.stop_time)
        np.testing.assert_array_equal(early.mnf, full.mnf)
        np.testing.assert_allclose(early.tsd, full.tsd, rtol=1e-6)


def test_a_swing_that_dies_out_on_the_cones_ends_at_rest():
    """The block 10 mm off-centre under PI 100/500 and 55/500 swings 0.89 rad and comes to
    rest at its kinetic limit (every contact on its cone, 6e-11 m/s, 2.4e-9 rad/s) without
    the stop the stuck test looks for, so it never sticks; PI 46.9/410.8 and 48/408.6
    stick at 0.174-0.175 s with a contact on the edge of its static cone, so they are not
    held with margin (48/408.6 then creeps at 5e-12 m/s, its slip per check repeating to
    1 %: the solver's noise, not a slide). Each ends at rest before 0.6 s, with the stop
    of the run stepped to 2 s, and its MNF, TSD and largest rotation are that run's
    within 1e-6 (measured 3e-9)."""
    settings = rungs.rung("L3-block-com10mm").settings
    kp, ki = [100.0, 55.0, 46.9, 48.0], [500.0, 500.0, 410.8, 408.6]
    early = simulate("pi", kp, ki, duration=2.0, settings=settings)
    full = simulate("pi", kp, ki, duration=2.0, settings=settings, end_early=False)
    assert (early.extras["ended_at"] < 0.6).all() and not early.extras["continued"].any()
    assert np.isnan(early.stop_time[:2]).all() and (early.stop_time[2:] < 0.2).all()
    np.testing.assert_array_equal(early.stop_time, full.stop_time)
    assert (full.extras["max_cone_use"] > 1.0 - 1e-9).all()  # on its cones to the end
    np.testing.assert_array_equal(early.mnf, full.mnf)
    np.testing.assert_allclose(early.tsd, full.tsd, rtol=1e-6)
    np.testing.assert_allclose(early.extras["max_rotation"], full.extras["max_rotation"], rtol=1e-6)


def test_a_block_coming_to_rest_on_its_cones_is_solved_to_its_tolerance():
    """The block 15 mm off-centre under PI 44.5/450.2 swings 1.06 rad and its swing dies
    out on its cones' edge at 0.5 s, where noslip needs about 600 sweeps a step: the
    sliding cap (300) is reached once, and from there the near-stop cap converges it. It
    comes to rest as under the tight solver at the same step (ten times the sweeps and
    iterations, tolerance 1e-12): slip within 1e-9 m, no capped step there; its run ends
    at rest before 0.6 s with the metrics of the run stepped to 1 s. Capped at 300
    throughout it crept at 6.6e-8 m/s and 2.8e-6 rad/s to the end of the run."""
    settings = rungs.rung("L3-block-com15mm").settings
    kp, ki = [44.5], [450.2]
    early = simulate("pi", kp, ki, duration=1.0, settings=settings)
    full = simulate("pi", kp, ki, duration=1.0, settings=settings, end_early=False)
    tight = simulate(
        "pi", kp, ki, duration=1.0, settings=settings.replace(solver="tight"), end_early=False
    )
    assert full.extras["noslip_capped_steps"][0] == 1  # the step that hands over
    assert tight.extras["noslip_capped_steps"][0] == 0
    assert full.tsd[0] == pytest.approx(tight.tsd[0], abs=1e-9)
    turned = full.extras["max_rotation"][0], tight.extras["max_rotation"][0]
    assert turned[0] == pytest.approx(turned[1], abs=1e-7)
    assert early.extras["ended_at"][0] < 0.6 and np.isnan(early.stop_time[0])
    np.testing.assert_array_equal(early.mnf, full.mnf)
    np.testing.assert_allclose(early.tsd, full.tsd, rtol=1e-6)
    np.testing.assert_allclose(early.extras["max_rotation"], full.extras["max_rotation"], rtol=1e-6)


def test_a_stop_the_near_stop_cap_cannot_resolve_goes_back_to_the_sliding_cap():
    """Near critical damping the centred block under PI 64/500 slows to 1e-5 m/s by 0.3 s,
    and from 0.36 s on 20,000 noslip sweeps a step do not converge: the near-stop cap it
    gets from its first capped step lasts until ``UNRESOLVED_STEPS`` such steps in a row
    (at most ``CONVERGE_TIME``), and then the run goes back to the sliding cap (300),
    each step costing 300 sweeps again and not 20,000, its capped steps counting the
    creep."""
    settings = rungs.rung("L3-block").settings
    run = single_run(settings, "pi", 63.955, 499.999, 0.6, end_early=False)
    be, loop = run.stepper, run.loop
    near, capped, slow = [], [], []
    while loop.advance():
        near.append(bool(loop.cap_near_stop[0]))  # the cap this step had
        capped.append(int(loop.capped_steps[0]))
        slow.append(float(be.contact_speed()[0]) < loop_module.V_CONVERGED)
    near, capped, slow = np.array(near), np.diff(capped, prepend=0) > 0, np.array(slow)
    first = np.flatnonzero(capped & ~near)[0]  # the step that hands over
    converging = np.flatnonzero(near[first + 1 :]) + first + 1
    assert converging.size > 0 and slow[first:].all()
    span = (converging[-1] - first) * run.model.opt.timestep  # s
    assert span <= loop_module.CONVERGE_TIME + 2 * run.model.opt.timestep
    after = np.arange(converging[-1] + 1, near.size)
    assert after.size > 400 and not near[after].any()  # the sliding cap again
    assert capped[after].mean() > 0.9  # and its steps counted as capped


@pytest.mark.slow
def test_a_block_turning_on_at_rest_ends_within_its_share_of_rotation():
    """At rest on its cones' edge the 10 mm off-centre block under PI 38.1/500 turns on at
    a steady 2.8e-8 rad/s (its contacts 6e-10 m/s, noslip converged in 8,500 sweeps a
    step): it ends at rest before 0.6 s, where its turn over the rest of the run is under
    1e-6 of its 0.67 rad, and its MNF, TSD and largest rotation are those of the run
    stepped to 5 s within 1e-6 (that run takes about 4.5 minutes here)."""
    settings = rungs.rung("L3-block-com10mm").settings
    kp, ki = [38.135], [499.975]
    early = simulate("pi", kp, ki, duration=5.0, settings=settings)
    full = simulate("pi", kp, ki, duration=5.0, settings=settings, end_early=False)
    assert early.extras["ended_at"][0] < 0.6 and not early.extras["continued"][0]
    assert np.isnan(early.stop_time[0]) and np.isnan(full.stop_time[0])
    assert full.extras["noslip_capped_steps"][0] <= 2  # converged through the rest
    np.testing.assert_array_equal(early.mnf, full.mnf)
    np.testing.assert_allclose(early.tsd, full.tsd, rtol=1e-6)
    np.testing.assert_allclose(early.extras["max_rotation"], full.extras["max_rotation"], rtol=1e-6)


def test_a_grasp_without_contact_is_refused():
    loaded = mm.load(settings=GripperSettings(scene="block"))
    model, index = loaded.model, loaded.index
    data = mujoco.MjData(model)
    data.qpos[:2] = -0.005  # both fingers 5 mm open: no pad touches
    mujoco.mj_forward(model, data)
    with pytest.raises(ValueError, match="no pad touches"):
        grasp_hold.grasp_contacts(model, data, index, 0.7)


@pytest.mark.parametrize(
    ("name", "offset"), [("L3-block-com10mm", 0.01), ("L3-block-com15mm", 0.015)]
)
def test_an_off_centre_block_falls_by_its_slip_and_its_swing(name, offset):
    """An off-centre block swings about the pads while it slides: its centre of mass,
    level with the pads' centre at the start and ``e`` across it, falls by the slip at the
    pads plus ``e sin(theta)`` (rigid-body kinematics; theta its turn about the pads'
    normal). So the slip at the pads, which decides whether the block leaves the grasp,
    is shorter than on the centred block (MPI 55/30: 16.58 mm at 10 mm, 15.51 mm at 15 mm,
    against 17.43 mm) while the centre of mass falls farther (19.27, 22.50 mm). Measured:
    within 0.15 mm; the pads' drift across the block is the rest."""
    run = single_run(rungs.rung(name).settings, "mpi", 55.0, 30.0, 0.15, end_settled=False)
    data, ix = run.stepper.data, run.index
    mujoco.mj_kinematics(run.model, data)
    com0 = data.xipos[ix.object_body].copy()
    while run.loop.advance():
        pass
    mujoco.mj_kinematics(run.model, data)
    quat = data.qpos[ix.obj_qpos + 3 : ix.obj_qpos + 7]
    theta = 2.0 * np.arctan2(abs(quat[1]), quat[0])
    fall = float((data.xipos[ix.object_body] - com0) @ ix.direction)
    slip = float(run.stepper.slip[0])
    assert run.loop.stuck[0] and theta > 0.2
    assert fall == pytest.approx(slip + offset * np.sin(theta), abs=1.5e-4)
    centred = simulate(
        "mpi", [55.0], [30.0], duration=0.3, settings=rungs.rung("L3-block").settings
    )
    assert slip < centred.tsd[0] - 5e-4 < fall
