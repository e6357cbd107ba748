"""The MuJoCo gripper: model hygiene, determinism, batch == single, grasp start."""

import mujoco
import numpy as np
import pytest

from slipmj.core.plant import Plant
from slipmj.gripper import friction
from slipmj.gripper import model as mm
from slipmj.gripper import scene as sc
from slipmj.gripper.settings import GripperSettings
from slipmj.gripper.simulate import PlantArrays, simulate, simulate_single, simulate_variants
from slipmj.onedim import piecewise_exact

#: Every MJCF file of every shipped scene (the scene and the gripper it includes).
MJCF = sorted(
    {p for name in sc.shipped() for p in sc.resolve(name).model_files() if p.suffix == ".xml"}
)


def _name(path) -> str:
    return f"{path.parent.name}/{path.name}"


#: Files that do not pass yet, and what they do (measured, mujoco 4.1.0): in the jaws
#: scene, unequal random squeezes (up to 200 N per jaw) throw the free crate out of the
#: jaws by t = 0.4 s, spinning at 125 rad/s about its long axis (inertia 2.1e-4 against
#: 0.85 kg m^2 about the others); Euler's explicit step of that free rotation at 1 ms
#: grows until MuJoCo reports a huge acceleration (DOF 6, t = 1.747 s) and resets the
#: data. At a 0.25 ms step it stays bounded over the 2 s. Strict: the day it passes,
#: this entry must go.
UNSTABLE = {"jaws/scene.xml"}


@pytest.mark.parametrize(
    "path",
    [
        pytest.param(
            p,
            marks=pytest.mark.xfail(
                _name(p) in UNSTABLE, reason="unstable under random controls", strict=True
            ),
        )
        for p in MJCF
    ],
    ids=_name,
)
def test_every_mjcf_compiles_and_steps_under_random_controls_without_warnings(path):
    """MuJoCo alone (no slipmj edits): each file compiles, and 2,000 steps of random
    squeezes from its first keyframe raise no MuJoCo warning."""
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    if model.nkey:
        mujoco.mj_resetDataKeyframe(model, data, 0)
    rng = np.random.default_rng(0)
    low, high = model.actuator_ctrlrange.T
    for _ in range(20):
        data.ctrl[:] = rng.uniform(low, np.minimum(high, 200.0))  # up to 200 N squeeze
        mujoco.mj_step(model, data, nstep=100)
    counts = {mujoco.mjtWarning(i).name: data.warning[i].number for i in range(len(data.warning))}
    assert not any(counts.values()), f"MuJoCo warnings in {_name(path)}: {counts}"
    assert np.all(np.isfinite(data.qpos))


def _unnamed(model) -> list[str]:
    kinds = {
        "body": (model.nbody, mujoco.mjtObj.mjOBJ_BODY, 1),  # body 0 is the world
        "joint": (model.njnt, mujoco.mjtObj.mjOBJ_JOINT, 0),
        "geom": (model.ngeom, mujoco.mjtObj.mjOBJ_GEOM, 0),
        "site": (model.nsite, mujoco.mjtObj.mjOBJ_SITE, 0),
        "sensor": (model.nsensor, mujoco.mjtObj.mjOBJ_SENSOR, 0),
        "actuator": (model.nu, mujoco.mjtObj.mjOBJ_ACTUATOR, 0),
        "tendon": (model.ntendon, mujoco.mjtObj.mjOBJ_TENDON, 0),
        "camera": (model.ncam, mujoco.mjtObj.mjOBJ_CAMERA, 0),
        "light": (model.nlight, mujoco.mjtObj.mjOBJ_LIGHT, 0),
        "pair": (model.npair, mujoco.mjtObj.mjOBJ_PAIR, 0),
        "keyframe": (model.nkey, mujoco.mjtObj.mjOBJ_KEY, 0),
    }
    return [
        f"{kind} {i}"
        for kind, (count, objtype, first) in kinds.items()
        for i in range(first, count)
        if not mujoco.mj_id2name(model, objtype, i)
    ]


@pytest.mark.parametrize("path", MJCF, ids=_name)
def test_everything_is_named(path):
    assert not _unnamed(mujoco.MjModel.from_xml_path(str(path))), _name(path)


@pytest.mark.parametrize("name", sorted(sc.shipped()))
def test_everything_slipmj_adds_is_named_too(name):
    """The model slipmj runs (the scene with its pad sensors and the step sensor)."""
    assert not _unnamed(mm.load_model(scene=name)), name


def test_scene_names_what_slipmj_reads():
    loaded = mm.load()
    model, index = loaded.model, loaded.index
    # the bar's top end (5.0 + 1.55 m) passes the pad spheres' tops (3.5 + 0.005 m)
    assert index.usable_slip == pytest.approx(6.55 - 3.505, abs=1e-9)
    assert index.grip_max == 5000.0
    for cam in mm.CAMERAS:
        model.camera(cam)
    assert model.key("home").id == 0


def test_default_settings_are_what_the_files_say():
    """load_model applies GripperSettings() as MjSpec edits: they must change nothing."""
    files = mujoco.MjSpec.from_string(
        (mm.MODEL_FILES / mm.SCENE_FILE).read_text(),
        include={mm.GRIPPER_FILE: (mm.MODEL_FILES / mm.GRIPPER_FILE).read_bytes()},
    ).compile()
    built = mm.load_model()
    for field in (
        "body_mass",
        "body_inertia",
        "pair_friction",
        "pair_solref",
        "pair_solimp",
        "geom_size",
        "dof_frictionloss",
    ):
        np.testing.assert_array_equal(getattr(built, field), getattr(files, field), err_msg=field)
    for option in ("timestep", "impratio", "noslip_iterations", "cone", "integrator"):
        assert getattr(built.opt, option) == getattr(files.opt, option), option
    assert not built.dof_frictionloss.any()  # the bar is held by the pads alone


def test_settings_reach_the_model():
    """Finger mass, contact solver and time step (with the pairs' 2-step time constant)."""
    model = mm.load_model(
        settings=GripperSettings(finger_mass=1e-3, contact="coupled", timestep=5e-4)
    )
    for body in mm.FINGER_BODIES:
        assert model.body(body).mass[0] == 1e-3
    assert model.opt.impratio == pytest.approx(100 * friction.MU_Y_FACTOR**2)
    assert model.opt.noslip_iterations == 20
    assert model.opt.timestep == 5e-4
    np.testing.assert_array_equal(model.pair_solref[:, 0], [1e-3, 1e-3])
    assert mm.load_model(timestep=2e-4).pair_solref[0, 0] == pytest.approx(4e-4)
    for bad in (dict(finger_mass=0.0), dict(contact="rigid"), dict(timestep=-1.0)):
        with pytest.raises(ValueError, match=next(iter(bad))):
            GripperSettings(**bad)


def test_the_one_entry_point_passes_the_settings_to_mujoco_only():
    from slipmj import simulation

    s = GripperSettings(finger_mass=1e-3, contact="coupled", timestep=2e-4)
    r = simulation.simulate("mujoco", "mpi", 20.0, 30.0, duration=0.01, gripper=s)
    assert (r.extras["finger_mass"], r.extras["contact"], r.extras["timestep"]) == (
        1e-3,
        "coupled",
        2e-4,
    )
    with pytest.raises(ValueError, match="mujoco backend only"):
        simulation.simulate("1d", "mpi", 20.0, 30.0, gripper=s)


def test_the_scene_index_reads_which_pair_coefficient_lies_along_the_slip():
    """The pairs' [mu_y, mu_z] order follows MuJoCo's contact frame: the packaged bar has
    the slip on the second tangent; the bar scene turned 90 degrees about the vertical
    (pads pressing along y) puts it on the first, and the index says so, as the contact
    frames MuJoCo builds at the keyframe show."""
    assert mm.load().index.slip_index == 1
    bar = sc.resolve("bar")
    spec = bar.spec()
    mm.apply_settings(spec, GripperSettings(), bar)
    turn = [np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4)]
    spec.body("palm").quat = turn
    spec.body(mm.BAR_BODY).quat = turn
    model = spec.compile()
    index = sc.SceneIndex.of(model, bar)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, index.keyframe)
    mujoco.mj_forward(model, data)
    assert data.ncon == 2
    for c in data.contact[: data.ncon]:
        frame = np.asarray(c.frame).reshape(3, 3)  # rows: normal, first and second tangent
        assert abs(frame[0] @ [0.0, 1.0, 0.0]) == pytest.approx(1.0)
        assert abs(frame[1 + index.slip_index] @ index.direction) == pytest.approx(1.0)
    assert index.slip_index == 0


def test_home_keyframe_holds_the_bar_without_creep():
    """The pads' contact friction holds the bar at rest: measured creep 1.7e-19 m/s (the
    bound, 1e-15 m/s, is 1e-12 mm/s); the pads carry 10 N each and friction m g in total."""
    model = mm.load_model()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    half_second = int(round(0.5 / model.opt.timestep))
    mujoco.mj_step(model, data, nstep=half_second)
    x0 = mm.slip(data)
    mujoco.mj_step(model, data, nstep=half_second)
    creep = (mm.slip(data) - x0) / 0.5
    assert abs(creep) < 1e-15, f"creep {creep * 1e3:.3g} mm/s"
    assert mm.pad_normal_forces(data) == pytest.approx([10.0, 10.0], rel=1e-6)
    assert mm.friction_force(data) == pytest.approx(9.81, rel=1e-9)  # holds m g, upwards


def test_grasp_starts_settled():
    """At t = 0 the pads already push K_P v0 in total, the bar slips at v0; the contact
    force has settled on it to 1.5e-5 (measured at the 1 ms step: 20 settling steps, 10
    contact time constants)."""
    r = simulate("pi", [10.0, 100.0], [30.0, 500.0], Plant(v0=2.0), duration=0.01, record=True)
    assert r.velocity[:, 0] == pytest.approx([2.0, 2.0])
    assert r.slip[:, 0] == pytest.approx([0.0, 0.0])
    assert r.normal_force[:, 0] == pytest.approx([20.0, 200.0])
    contact = r.extras["contact_normal_force"]
    assert contact[:, 0] == pytest.approx([20.0, 200.0], rel=1e-4)


NOISY = Plant(tau=0.05, noise_psd=1e-4, noise_dt=0.01, seed=3)


def test_same_seed_same_trajectory_and_another_seed_differs():
    a = simulate("mpi", [20.0], [30.0], NOISY, duration=0.5, record=True)
    b = simulate("mpi", [20.0], [30.0], NOISY, duration=0.5, record=True)
    c = simulate("mpi", [20.0], [30.0], NOISY.replace(seed=4), duration=0.5, record=True)
    np.testing.assert_array_equal(a.velocity, b.velocity)
    np.testing.assert_array_equal(a.normal_force, b.normal_force)
    assert not np.array_equal(a.velocity, c.velocity)


@pytest.mark.parametrize("kind", ["pi", "mpi"])
def test_batch_equals_single_run_bit_for_bit(kind):
    kp, ki = np.array([20.0, 60.0]), np.array([30.0, 400.0])
    batch = simulate(kind, kp, ki, NOISY, duration=0.5, record=True, nthread=2)
    for i in range(2):
        single = simulate_single(kind, kp[i], ki[i], NOISY, duration=0.5, record=True)
        for key in ("mnf", "tsd", "stop_time"):
            np.testing.assert_array_equal(getattr(single, key), getattr(batch, key)[i : i + 1])
        np.testing.assert_array_equal(single.velocity[0], batch.velocity[i])
        np.testing.assert_array_equal(single.normal_force[0], batch.normal_force[i])


def test_per_simulation_plants_equal_separate_runs():
    plants = [Plant(mass=0.8, tau=0.0), Plant(mass=1.2, mu=0.56, mu_static=0.8, tau=0.1, v0=3.0)]
    both = simulate_variants("mpi", [20.0, 20.0], [30.0, 30.0], plants, duration=0.3)
    for i, plant in enumerate(plants):
        alone = simulate("mpi", 20.0, 30.0, plant, duration=0.3)
        assert alone.tsd[0] == both.tsd[i] and alone.mnf[0] == both.mnf[i]
    assert both.extras["mass"].tolist() == [0.8, 1.2]


def test_weak_grip_drops_the_bar():
    r = simulate("pi", 10.0, 10.0, Plant(mu=0.01, mu_static=0.01), duration=1.2)
    assert r.extras["dropped"][0] and not r.finite_slip[0]
    assert np.isnan(r.stop_time[0])


def test_bad_inputs_raise_clear_errors():
    with pytest.raises(ValueError, match="shape mismatch|broadcast"):
        simulate("pi", [1.0, 2.0], [1.0, 2.0, 3.0], duration=0.01)
    with pytest.raises(ValueError, match="noise_psd must be the same"):
        PlantArrays.of([Plant(), Plant(noise_psd=1e-5)], 2)
    with pytest.raises(ValueError, match="duration"):
        simulate("pi", 1.0, 1.0, duration=0.0)
    with pytest.raises(ValueError, match="timestep"):
        mm.load_model(timestep=-1.0)


def test_bench_reports_all_four_rates():
    from slipmj.gripper.bench import bench

    out = bench(nsim=4, duration=0.01, nthread=1, loop_sims=2)
    for key in (
        "batch_steps_per_s",
        "rollout_steps_per_s",
        "loop_steps_per_s",
        "loop_scalar_steps_per_s",
    ):
        assert np.isfinite(out[key]) and out[key] > 0, key


def test_sweep_bench_counts_what_it_ran(monkeypatch):
    """The sweep bench's figures are consistent with each other and with its sample:
    brute force's time is pairs x steps / the rollout's rate, the projection scales the
    sample's time by 44,681 / pairs."""
    from slipmj.gripper import bench

    monkeypatch.setattr(bench, "PAPER_DURATION", 0.2)
    out = bench.bench_sweep(stride=4001, nthread=1, rollout_nsim=4, rollout_duration=0.01)
    assert out["sweep_pi_pairs"] == out["sweep_mpi_pairs"] == 12
    for kind in ("pi", "mpi"):
        seconds = out[f"sweep_{kind}_seconds"]
        assert out[f"sweep_{kind}_projected_grid_min"] == pytest.approx(44681 * seconds / 12 / 60)
        assert 0 < out[f"sweep_{kind}_python_share"] < 1
        assert 0 < out[f"sweep_{kind}_mean_simulated_s"] <= 0.2 + 1e-12
        assert out[f"sweep_{kind}_speedup_vs_brute_force"] == pytest.approx(
            out["brute_force_grid_min"] / out[f"sweep_{kind}_projected_grid_min"]
        )
    steps = 0.2 / 1e-3 + 20  # the runs and the settling, at the scene's 1 ms
    assert out["brute_force_grid_min"] == pytest.approx(
        44681 * steps / out["brute_force_rollout_steps_per_s"] / 60
    )


def test_mujoco_actuator_starts_from_zero_force():
    """MuJoCo's lag state follows lag_start: 0 N at t = 0 and rising, or the first command
    (at 0.1 ms, where the controller's one-step delay stays below the 0.05 N compared)."""
    plants = [Plant(tau=0.1), Plant(tau=0.1, lag_start="command")]
    r = simulate_variants(
        "mpi", [30.0, 30.0], [300.0, 300.0], plants, 0.02, record=True, timestep=1e-4
    )
    f = r.normal_force
    assert f[0, 0] == 0.0 and 0 < f[0, 10] < 30.0 * 0.2 and np.all(np.diff(f[0]) >= 0)
    assert f[1, 0] == pytest.approx(30.0) and f[1, -1] == pytest.approx(30.0, rel=1e-6)
    exact = piecewise_exact.solve("mpi", 30.0, 300.0, plants[0], 0.02, t_eval=r.t)
    np.testing.assert_allclose(f[0], exact.normal_force[0], rtol=0, atol=0.05)
