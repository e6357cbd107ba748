"""The mechanisms of the realism ladder's rungs L2 and L3 (docs/ladder-physics.md): the
patch scene against the exact 1-D model, the tactile slip sensor against the box's own
velocity, the box's rotation under an off-centre load, the momentum balance of the box
against MuJoCo's contact forces, the control period against per-step control, and the
finger spring's static deflection against F / k. Each asserts a number against an
independent reference with a stated tolerance."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from slipmj.core.controllers import PIController
from slipmj.core.grids import gain_grid
from slipmj.core.plant import Plant
from slipmj.errors import InputError
from slipmj.gripper import model as mm
from slipmj.gripper.loop import ClosedLoop
from slipmj.gripper.plant_arrays import PlantArrays
from slipmj.gripper.settings import GripperSettings
from slipmj.gripper.simulate import simulate
from slipmj.gripper.stepping import SingleStepper
from slipmj.onedim import closed_form

PATCH = GripperSettings(scene="patch")


# -- L2, centred and rigid: the exact model's numbers --

#: Measured on K_P {10, 55, 100} x K_I {10, 30, 140, 500} (PI) and K_P {10, 20, 55, 100} x
#: the same K_I (MPI), 2 s, 1 ms: MNF median 0, worst 0.52 %; TSD median 0.08 % / 0.03 %,
#: worst 0.72 % / 0.50 % (the bar's and the jaws' numbers: the one-step delay of the 1 ms
#: loop); stop times within 1.8 ms. The bar's own tolerances (tests/gripper/test_scenes.py).
AGREE_MEDIAN = 2e-3
AGREE_WORST = 1e-2
AGREE_STOP = 2e-3  # (s)
#: A centred box turns only by what the noslip solve leaves. Where it stops, at most
#: 3.5e-11 rad (measured: this test's gains, 2 s at 1 ms; the stop steps solved with up
#: to 20,000 sweeps, the scene's near-stop cap); MuJoCo's default tolerance 1e-6 left
#: 1.85e-7 rad (PI 10/10) and a cap of 1,000 at the stop 1.2e-8 rad (MPI 100/30). Where it
#: creeps to its final slip (PI 100/500, which never stops) the sweeps reach their cap of
#: 30 on the creep's steps: stepped to its end it turns by 1.37e-7 rad over the 2 s
#: (4.1e-8 with 100 sweeps, 1.2e-8 with 300; the loop's decaying end stops it at 0.73 s,
#: before the sweeps reach their cap, after 4.9e-11 rad). That residue falls
#: with the cap, so it is the solver's, and it moves TSD by 1e-8 or less: the tight
#: solver (10x the sweeps, tolerance 1e-12) must bring it under CREEP_ROTATION_TIGHT
#: (7.0e-9 rad measured). The near-stop cap that converges a slow object's rest (the loop's
#: "Converged near rest") does not take this creep: it gives up after 0.3 s of a creep
#: that never comes to rest, as the decaying end takes such a run long before.
CENTRED_ROTATION = 1e-9  # (rad)
CREEP_ROTATION = 1.5e-7  # (rad)
CREEP_ROTATION_TIGHT = 2e-8  # (rad)


@pytest.mark.parametrize("kind", ["pi", "mpi"])
def test_patch_scene_agrees_with_the_exact_model(kind):
    kp, ki = gain_grid([10.0, 20.0, 100.0], [10.0, 30.0, 500.0])  # PI 10/30, MPI 20/30 in it
    r = simulate(kind, kp, ki, duration=2.0, settings=PATCH)
    e = closed_form.solve(kind, kp, ki, Plant(), 2.0)
    for got, want in ((r.mnf, e.mnf), (r.tsd, e.tsd)):
        err = np.abs(got / want - 1.0)
        assert np.median(err) <= AGREE_MEDIAN and err.max() <= AGREE_WORST, err
    np.testing.assert_array_equal(np.isfinite(r.stop_time), np.isfinite(e.stop_time))
    assert np.nanmax(np.abs(r.stop_time - e.stop_time)) < AGREE_STOP
    assert not r.extras["dropped"].any() and not r.diverged.any()
    # every pad point touches while sliding; centred, the box barely turns
    np.testing.assert_array_equal(r.extras["contact_points"], 8.0)
    stops = np.isfinite(e.stop_time)
    assert r.extras["max_rotation"][stops].max() < CENTRED_ROTATION
    assert np.all(r.extras["max_rotation"][~stops] < CREEP_ROTATION)  # PI's creeping runs


def test_a_creeping_centred_box_turns_only_by_what_noslip_leaves():
    """The rotation of a centred box that creeps to its final slip (PI 100/500 never
    stops) falls with noslip's sweeps: the solver's residue, not a twist of the grasp."""
    kp, ki = np.array([100.0]), np.array([500.0])
    runs = {
        solver: simulate(
            "pi",
            kp,
            ki,
            duration=2.0,
            settings=GripperSettings(scene="patch", solver=solver),
            end_early=False,  # through the creep's steps (the decaying end stops before)
        )
        for solver in ("shipped", "tight")
    }
    shipped, tight = (runs[s].extras["max_rotation"][0] for s in ("shipped", "tight"))
    assert shipped < CREEP_ROTATION
    assert tight < CREEP_ROTATION_TIGHT and tight < shipped / 5.0
    np.testing.assert_allclose(runs["tight"].tsd, runs["shipped"].tsd, rtol=1e-7)


# -- the tactile sensor against the box's velocity --

#: MuJoCo evaluates the sensor in the step's forward pass: after a step it reads the state
#: at the step's start, to round-off (FACTS: 2e-13 m/s). Floor while stuck: the held box
#: creeps at 1e-11 m/s (loop.V_FROZEN_FREE's note).
TACTILE_TOL = 1e-9  # (m/s)
#: Above this slip speed a 1 cm off-centre box's pad points all touch (m/s; below, see
#: the tactile test).
TWIST_SPEED = 5e-3  # (m/s)


def _stepped(settings, kp, ki, duration):
    loaded = mm.load(settings=settings)
    model = loaded.model
    params = PlantArrays.of(Plant(), 1)
    be = SingleStepper(model, loaded.index, params)
    loop = ClosedLoop(
        be,
        PIController([kp], [ki]),
        params,
        duration,
        model.opt.timestep,
        record=False,
        end_early=False,
        end_settled=False,
        settings=settings,
    )
    return model, be, loop


@pytest.mark.parametrize("offset", [0.0, 0.01])
def test_tactile_slip_speed_is_the_box_speed_relative_to_the_pads(offset):
    """The reference: the velocity along the slip of the box's material point at the
    pads' centre, from the state the sensor saw (after ``mj_step`` MuJoCo's positions and
    sensors are those of the step's start): ``v_o + omega x (c - x_o)``, v_o and x_o the
    body origin's velocity and position, c the pads' centre (the pads do not move along
    the slip)."""
    settings = PATCH.replace(slip_sensor="tactile", com_offset=offset)
    _, be, loop = _stepped(settings, 10.0, 30.0, 1.2)
    ix, data = be.index, be.data
    dof, body = ix.obj_dof, ix.object_body
    qvel = np.array(data.qvel)
    sliding, held = [], []
    while loop.advance():
        omega = data.xmat[body].reshape(3, 3) @ qvel[dof + 3 : dof + 6]  # local -> world
        centre = data.geom_xpos[list(ix.pad_geoms)].mean(axis=0)
        at_pads = qvel[dof : dof + 3] + np.cross(omega, centre - data.xpos[body])
        reading = be.tactile_velocity()[0]
        (held if loop.stuck[0] else sliding).append((reading, at_pads @ ix.direction))
        qvel = np.array(data.qvel)
    s, h = np.array(sliding), np.array(held)
    assert len(s) > 800  # PI 10/30 slides for 0.914 s (exact model)
    # the taxels' mean is the speed at the pads' centre while every taxel touches and
    # slips the same way (measured to 3e-15 m/s above 5 mm/s at 1 cm). Below, the
    # off-centre box swings on after its slip has nearly stopped, rolls about its long
    # axis and lifts some pad points (contact points 6-7 of 8): the mean over the taxels
    # still touching is then off by up to 1.2e-4 m/s, so there the check starts at 5 mm/s
    fast = s[:, 1] > (TWIST_SPEED if offset else -1.0)
    assert fast.sum() > 800
    assert np.abs(s[fast, 0] - s[fast, 1]).max() < TACTILE_TOL
    if offset:  # the swinging box does not stick again within the run
        return
    # held: the magnitude of the (creep) velocity; the box's speed falls 100-fold a step
    # once held (2e-4, 2e-6, 2e-8, 2e-10 m/s, measured), so from the fifth held step on
    # the reading is below the floor
    assert len(h) > 200
    assert np.abs(h[:, 0] - np.abs(h[:, 1])).max() < TACTILE_TOL
    assert np.abs(h[5:, 0]).max() < TACTILE_TOL


def test_tactile_loop_reproduces_the_measured_one_step_lag():
    """FACTS measured PI/MPI fed by the tactile sensor at 1 ms: TSD -0.24 % / -0.49 %
    against the exact model; here within 0.05 % of those figures."""
    for kind, kp, ki, shift in (("pi", 10.0, 30.0, -0.0024), ("mpi", 20.0, 30.0, -0.0049)):
        r = simulate(kind, kp, ki, duration=1.0, settings=PATCH.replace(slip_sensor="tactile"))
        e = closed_form.solve(kind, kp, ki, Plant(), 1.0)
        assert r.tsd[0] / e.tsd[0] - 1.0 == pytest.approx(shift, abs=5e-4)
        assert r.extras["sensor_delay"] == pytest.approx(1.5e-3)  # 1 step + half a period


# -- the box's rotation under an off-centre load --


def test_rotation_grows_with_the_centre_of_mass_offset():
    """Near 0 centred (``CENTRED_ROTATION``), growing with the offset. Bound:
    a frictionless pendulum released at rest swings at most to twice its equilibrium
    angle atan(e / d), d >= 0.08 m the centre of mass below the pads."""
    rotation = {}
    for offset in (0.0, 0.01, 0.02):
        r = simulate("pi", 10.0, 30.0, duration=1.0, settings=PATCH.replace(com_offset=offset))
        rotation[offset] = float(r.extras["max_rotation"][0])
        assert not r.extras["dropped"][0]
        assert rotation[offset] <= 2.0 * np.arctan(offset / 0.08) + 1e-6
    assert rotation[0.0] < CENTRED_ROTATION
    assert 1e-3 < rotation[0.01] < rotation[0.02]


# -- momentum balance on the box --

#: The friction impulse from MuJoCo's contact forces against m (v0 - v_end) + m g t,
#: v the centre of mass's velocity. Centred, MuJoCo's step integrates exactly these forces
#: (semi-implicit Euler): 1e-9 relative. Turning, the free joint integrates its origin's
#: velocity, and the centre of mass's follows only to O(dt) (its offset turns within the
#: step): measured 1.3e-7 relative at 2 cm; 1e-6.
MOMENTUM_TOL = {0.0: 1e-9, 0.02: 1e-6}


@pytest.mark.parametrize("offset", [0.0, 0.02])
def test_friction_impulse_balances_the_box_momentum(offset):
    settings = PATCH.replace(com_offset=offset)
    model, be, loop = _stepped(settings, 10.0, 30.0, 0.6)
    ix = be.index
    box = set(ix.object_geoms)
    data = be.data
    force = np.zeros(6)
    impulse = 0.0
    steps = 0
    while loop.advance():
        for i in range(data.ncon):
            c = data.contact[i]
            if not ({int(c.geom[0]), int(c.geom[1])} & box):
                continue
            mujoco.mj_contactForce(model, data, i, force)
            world = np.asarray(c.frame).reshape(3, 3).T @ force[:3]  # on geom2, from geom1
            on_box = world if int(c.geom[1]) in box else -world
            impulse += -(on_box @ ix.direction) * model.opt.timestep  # against the slip
        steps += 1
    # the centre of mass's velocity (the free joint's is its body origin's, at the pads)
    mujoco.mj_kinematics(model, data)
    body = ix.object_body
    omega = data.xmat[body].reshape(3, 3) @ data.qvel[ix.obj_dof + 3 : ix.obj_dof + 6]
    v_com = data.qvel[ix.obj_dof : ix.obj_dof + 3] + np.cross(
        omega, data.xipos[body] - data.xpos[body]
    )
    m, g, dt = 1.0, 9.81, float(model.opt.timestep)
    v0, v_end = 1.0, float(v_com @ ix.direction)  # held at t = 0 without rotation
    expected = m * (v0 - v_end) + m * g * steps * dt
    assert impulse == pytest.approx(expected, rel=MOMENTUM_TOL[offset])


# -- the control period --

#: FACTS: physics at 0.25 ms with control every 1 ms moves PI 10/30 and MPI 20/30 by under
#: 1e-5 against control = physics = 1 ms (the error is the control period's). Measured
#: here: MNF equal to 1e-9, TSD at most 3.6e-6 (MPI 20/30). A run that stops within 35 ms
#: (MPI 55/140, TSD 17 mm) moves by 7.5e-5: its stop is resolved to the physics step.
PERIOD_TOL = 1e-5
PERIOD_TOL_FAST_STOP = 1e-4


def test_control_every_fourth_step_matches_control_at_the_physics_step():
    kp, ki = np.array([10.0, 20.0, 55.0]), np.array([30.0, 30.0, 140.0])
    tol = np.array([PERIOD_TOL, PERIOD_TOL, PERIOD_TOL_FAST_STOP])
    for kind in ("pi", "mpi"):
        coarse = simulate(kind, kp, ki, duration=1.0, settings=PATCH)
        fine = simulate(
            kind, kp, ki, duration=1.0, settings=PATCH.replace(timestep=2.5e-4, control_period=1e-3)
        )
        assert np.all(np.abs(fine.mnf / coarse.mnf - 1.0) <= tol)
        assert np.all(np.abs(fine.tsd / coarse.tsd - 1.0) <= tol)
        assert fine.extras["control_period"] == pytest.approx(1e-3)


def test_a_control_period_of_one_step_is_the_per_step_loop_bit_for_bit():
    kp, ki = np.array([10.0, 20.0]), np.array([30.0, 30.0])
    a = simulate("mpi", kp, ki, duration=0.5, settings=PATCH)
    b = simulate("mpi", kp, ki, duration=0.5, settings=PATCH.replace(control_period=1e-3))
    np.testing.assert_array_equal(a.mnf, b.mnf)
    np.testing.assert_array_equal(a.tsd, b.tsd)


def test_a_control_period_off_the_step_grid_is_refused_with_one_line():
    with pytest.raises(InputError) as err:
        simulate("pi", 10.0, 30.0, duration=0.1, settings=PATCH.replace(control_period=1.5e-3))
    assert "\n" not in str(err.value)
    assert str(err.value).startswith("control_period: expected a whole multiple")


# -- the finger spring --

#: The pad's static deflection against F / k (F the pad's share of the squeeze): the
#: critically damped spring settles to it; 0.1 % after 0.3 s.
DEFLECTION_TOL = 1e-3


@pytest.mark.parametrize("stiffness, squeeze", [(5e3, 30.0), (2e4, 12.0)])
def test_finger_spring_deflects_by_the_pad_force_over_its_stiffness(stiffness, squeeze):
    loaded = mm.load(settings=PATCH.replace(finger_stiffness=stiffness))
    model, ix = loaded.model, loaded.index
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, ix.keyframe)
    q = [model.joint(f"slipmj_finger_spring_pad_{side}").qposadr[0] for side in ("left", "right")]
    # the keyframe starts deflected for its own 20 N
    np.testing.assert_allclose(data.qpos[q], -10.0 / stiffness, rtol=1e-12)
    data.ctrl[:] = squeeze
    data.act[:] = squeeze
    for _ in range(300):
        mujoco.mj_step(model, data)
        data.qpos[ix.obj_qpos : ix.obj_qpos + 7] = [*ix.start_pos, *ix.start_quat]
        data.qvel[ix.obj_dof : ix.obj_dof + 6] = 0.0
    np.testing.assert_allclose(data.qpos[q], -(squeeze / 2) / stiffness, rtol=DEFLECTION_TOL)


def test_ladder_settings_are_refused_where_the_scene_cannot_carry_them():
    cases = [
        (GripperSettings(slip_sensor="tactile"), "slip_sensor: scene 'bar' declares no tactile"),
        (GripperSettings(com_offset=0.01), "com_offset: scene 'bar' holds its object"),
        (GripperSettings(finger_stiffness=1e4), "finger_stiffness: bar: pad body"),
        (PATCH.replace(finger_stiffness=1e6), "finger_stiffness: patch: 1e+06 N/m"),
    ]
    for settings, start in cases:
        with pytest.raises(InputError) as err:
            mm.load_model(settings=settings)
        assert str(err.value).startswith(start) and "\n" not in str(err.value)
    for bad in (
        {"slip_sensor": "qvel"},
        {"control_period": 0.0},
        {"com_offset": float("nan")},
        {"finger_stiffness": -1.0},
    ):
        with pytest.raises(InputError) as err:
            GripperSettings(**bad)
        assert str(err.value).startswith(next(iter(bad)) + ": expected")


def test_experiment_files_take_the_ladder_settings_into_the_chunk_keys():
    from slipmj.experiments import runner, schema
    from slipmj.experiments.plan import RunPlan

    base = {
        "name": "s",
        "backend": "mujoco",
        "controller": "pi",
        "duration": 0.01,
        "scene": "patch",
        "sweep": {"kp": [10.0], "ki": [30.0]},
        "gripper": {"finger_mass": 0.05},
    }
    ladder = {
        "slip_sensor": "tactile",
        "control_period": 1e-3,
        "com_offset": 0.01,
        "finger_stiffness": 2e4,
    }
    plain = schema.from_mapping(base)
    keys = {"plain": runner.plan(RunPlan.of(plain))[0].key}
    for name, value in ladder.items():
        exp = schema.from_mapping({**base, "gripper": {"finger_mass": 0.05, name: value}})
        assert getattr(RunPlan.of(exp).gripper, name) == value
        keys[name] = runner.plan(RunPlan.of(exp))[0].key
    assert len(set(keys.values())) == 5
    # the defaults, written out, keep the key of a file that does not name them
    defaults = {"slip_sensor": "state", "control_period": None, "com_offset": 0.0}
    same = schema.from_mapping({**base, "gripper": {"finger_mass": 0.05, **defaults}})
    assert runner.plan(RunPlan.of(same))[0].key == keys["plain"]


def test_simulate_command_takes_the_ladder_settings(capsys):
    import json

    from slipmj.cli import main

    argv = ["simulate", "--backend", "mujoco", "--scene", "patch", "--controller", "mpi"]
    argv += ["--kp", "20", "--ki", "30", "--duration", "0.3", "--json"]
    assert main([*argv, "--slip-sensor", "tactile"]) == 0
    out = json.loads(capsys.readouterr().out)
    direct = simulate(
        "mpi", 20.0, 30.0, duration=0.3, settings=PATCH.replace(slip_sensor="tactile")
    )
    assert out["tsd"] == pytest.approx(float(direct.tsd[0]), rel=1e-12)
    assert main([*argv, "--control-period", "1.5e-3"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "control_period: expected a whole multiple" in err
