"""Soft pads (rung L1): the stated stiffness and damping are what MuJoCo's contact does,
and the pads' friction is Coulomb's (contact "soft") or MuJoCo's regularised friction
(contact "soft-regularised").

References: closed forms of a spring-damper pad (slipmj.gripper.soft_contact derives the
solref conversion from MuJoCo's documented constraint model): a static squeeze F per pad
presses it in by F / k; a regularised held bar's friction rows are a damper c times the
effective impratio, so a load W shared by two pads creeps at W / (2 c impratio_eff);
Coulomb's sliding bar under a constant squeeze stops at m v0 / (mu f_n - m g); and the
other model, L0 (rigid pads), on the same gains and step.
"""

import mujoco
import numpy as np
import pytest
import yaml

from slipmj.errors import InputError, ModelError
from slipmj.experiments.plan import RunPlan
from slipmj.experiments.schema import from_mapping
from slipmj.gripper import model as mm
from slipmj.gripper import soft_contact
from slipmj.gripper.loop import V_FROZEN
from slipmj.gripper.settings import GripperSettings
from slipmj.gripper.simulate import simulate

DT = 2.5e-4  # (s): resolves a 1e5 N/m pad on 50 g fingers (omega dt = 0.35)
#: The exact 1-D model's MPI 20/30 on the nominal plant: a constant 20 N squeeze (FACTS).
MPI_20_30_STOP, MPI_20_30_TSD = 0.238663, 0.119332  # (s), (m)


def _squeezed(settings: GripperSettings, force: float, gravity: float, seconds: float):
    loaded = mm.load(settings=settings)
    model = loaded.model
    model.opt.gravity[:] = [0.0, 0.0, -gravity]
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    data.ctrl[:] = force
    data.act[:] = force
    mujoco.mj_step(model, data, nstep=int(round(seconds / DT)))
    return model, data, loaded.index


@pytest.mark.parametrize("contact", ["soft", "soft-regularised"])
@pytest.mark.parametrize("stiffness", [1e4, 1e5])
def test_static_squeeze_presses_each_pad_in_by_force_over_stiffness(stiffness, contact):
    """20 N total (10 N per pad), no gravity, 0.3 s (over 100 pad time constants): the
    penetration is 10 N / k within 1e-6, and the pads press 20 N in total, whichever way
    the friction rows are solved (they do not touch the normal row)."""
    settings = GripperSettings(contact=contact, pad_stiffness=stiffness, timestep=DT)
    _, data, _ = _squeezed(settings, 20.0, 0.0, 0.3)
    depth = np.array([-data.contact[i].dist for i in range(data.ncon)])
    assert data.ncon == 2
    np.testing.assert_allclose(depth, 10.0 / stiffness, rtol=1e-6)
    np.testing.assert_allclose(mm.pad_normal_forces(data).sum(), 20.0, rtol=1e-6)


def test_held_bar_does_not_creep_on_soft_pads():
    """Gravity on, 20 N squeeze (cone 14 N > 9.81 N load), 0.3 s to settle, then 5 s: the
    bar slips less than 0.1 mm/s x 5 s, and ends slower than the loop's "at rest" speed
    V_FROZEN (1e-12 m/s; measured 4e-19), so the settled early end is exact on this
    rung. The regularised contact creeps 34.7 mm/s here (the next test)."""
    model, data, ix = _squeezed(GripperSettings(contact="soft", timestep=DT), 20.0, 9.81, 0.3)
    start = float(data.qpos[ix.obj_qpos])
    mujoco.mj_step(model, data, nstep=int(round(5.0 / DT)))
    assert abs(float(data.qpos[ix.obj_qpos]) - start) < 1e-4 * 5.0
    assert abs(float(data.qvel[ix.obj_dof])) < V_FROZEN


def test_regularised_held_bar_creeps_at_load_over_friction_damping():
    """MuJoCo's regularised friction (contact "soft-regularised"): the bar creeps at
    m g / (2 c), c = 2 sqrt(k m_finger) the default critical damping, impratio_eff 1,
    within 1 % (modeling.rst, "Slow slippage")."""
    settings = GripperSettings(contact="soft-regularised", timestep=DT)
    model, data, _ = _squeezed(settings, 20.0, 9.81, 0.3)
    _, c = settings.pad()
    assert c == pytest.approx(2.0 * np.sqrt(1e5 * 0.05))
    bar_mass = float(model.body("bar").mass[0])
    creep = abs(float(data.qvel[model.joint(mm.BAR_JOINT).dofadr[0]]))
    assert creep == pytest.approx(bar_mass * 9.81 / (2.0 * c), rel=1e-2)


def test_sliding_bar_keeps_the_squeeze_and_stops_at_coulombs_time():
    """MPI 20/30 squeezes a constant 20 N (its PI output peaks at t = 0): on soft pads the
    pads' normal force stays the applied force to 1e-6 rms while the bar slides
    (measured 4e-10; the regularised contact: 0.27, pads off the bar on many steps), and
    the bar stops at the exact model's 0.238663 s within two steps, TSD within 1e-4."""
    r = simulate(
        "mpi", 20.0, 30.0, duration=0.4, settings=GripperSettings(contact="soft", timestep=DT)
    )
    assert float(np.asarray(r.extras["contact_force_rms_dev"])[0]) < 1e-6
    assert bool(r.stopped[0])
    assert float(r.stop_time[0]) == pytest.approx(MPI_20_30_STOP, abs=2 * DT)
    assert float(r.tsd[0]) == pytest.approx(MPI_20_30_TSD, rel=1e-4)


def test_soft_pads_give_rigid_pads_results_at_the_same_step():
    """PI 10/30 (stops at 0.91 s) and 20/30 (never stops) to 1 s, MPI 10/30 (stops at
    0.66 s) and 10/10 (still sliding) to 0.7 s, on soft pads (1e5 N/m) against L0's rigid
    pads at the same 0.25 ms step: the same stops, MNF and TSD within 1e-5 (measured 3e-6
    on every claim gain, 10 s): a pad this stiff changes nothing the claims read."""
    cases = (("pi", [10.0, 20.0], [30.0, 30.0], 1.0), ("mpi", [10.0, 10.0], [30.0, 10.0], 0.7))
    for controller, kp, ki, seconds in cases:
        soft, rigid = (
            simulate(controller, kp, ki, duration=seconds, settings=s)
            for s in (GripperSettings(contact="soft", timestep=DT), GripperSettings(timestep=DT))
        )
        np.testing.assert_array_equal(soft.stopped, rigid.stopped)
        np.testing.assert_allclose(soft.stop_time, rigid.stop_time, atol=2 * DT)
        np.testing.assert_allclose(soft.mnf, rigid.mnf, rtol=1e-5)
        np.testing.assert_allclose(soft.tsd, rigid.tsd, rtol=1e-5)


def test_conversion_formula_by_hand():
    """solref = (-k (1 - d) A_hat, -c (1 - d) A_hat), A_hat = 1 / 0.05 + 1 / 1 kg^-1
    for a 50 g finger against the 1 kg bar, each on one slide joint; contact "soft" gives
    the pairs' friction rows b = 1 / dt (solreffriction (0, -d / dt), b = damping / d_w),
    "soft-regularised" the normal row's b: c (1 - d) A_hat dt / d = 14.1 per step."""
    a_hat = 1 / 0.05 + 1 / 1.0
    d = soft_contact.IMPEDANCE
    c = 2.0 * np.sqrt(1e5 * 0.05)
    for contact in ("soft", "soft-regularised"):
        model = mm.load_model(settings=GripperSettings(contact=contact, timestep=DT))
        for p in range(model.npair):
            np.testing.assert_allclose(
                model.pair_solref[p], [-1e5 * (1 - d) * a_hat, -c * (1 - d) * a_hat]
            )
            np.testing.assert_allclose(model.pair_solimp[p][:2], [d, d])
            b = -model.pair_solreffriction[p][1] / model.pair_solimp[p][1]
            if contact == "soft":
                assert b * DT == pytest.approx(1.0, rel=1e-12)
            else:
                assert b == 0.0  # MuJoCo then uses solref: b = c (1 - d) A_hat / d
        assert model.opt.noslip_iterations == (1 if contact == "soft" else 0)
    b_dt = soft_contact.friction_damping_per_step(c, a_hat, DT, d)
    assert b_dt == pytest.approx(c * 0.95 * 21.0 * DT / 0.05) and 14.0 < b_dt < 14.2


def test_dynamic_contacts_resolve_their_friction_through_the_impedance():
    """The jaws' pads touch through dynamic contacts (no solreffriction): contact "soft"
    sets d / (1 - d) = c A_hat dt, so the shared b = damping' / d_w is 1 / dt while
    stiffness' and damping' still make k and c (solref = (-k (1 - d) A_hat, -c (1 - d)
    A_hat)); an undamped pad cannot do that and is refused in one line."""
    settings = GripperSettings(scene="jaws", contact="soft", timestep=DT)
    loaded = mm.load(settings=settings)
    model, ix = loaded.model, loaded.index
    k, c = settings.pad()
    for g in ix.pad_geoms:
        a_hat = soft_contact.inverse_weight(model, int(model.geom_bodyid[g]), ix.object_body)
        d = model.geom_solimp[g][0]
        assert d / (1 - d) == pytest.approx(c * a_hat * DT, rel=1e-12)
        assert -model.geom_solref[g][1] / model.geom_solimp[g][1] * DT == pytest.approx(1.0)
        np.testing.assert_allclose(
            model.geom_solref[g], [-k * (1 - d) * a_hat, -c * (1 - d) * a_hat]
        )
    with pytest.raises(ModelError, match=r"^pad_damping: .*damping > 0 N s/m"):
        mm.load_model(settings=settings.replace(pad_damping=0.0))


def test_soft_jaws_give_the_rigid_jaws_results():
    """MPI 20/30 and 100/30 on the jaws gripper, 0.4 s at 0.25 ms: soft pads against its
    rigid (noslip) pads at the same step, the same stops, MNF and TSD within 1e-5
    (measured 2e-6 on PI and MPI, 5 gains, 3 s)."""
    kp, ki = [20.0, 100.0], [30.0, 30.0]
    soft = simulate(
        "mpi",
        kp,
        ki,
        duration=0.4,
        settings=GripperSettings(scene="jaws", contact="soft", timestep=DT),
    )
    rigid = simulate(
        "mpi", kp, ki, duration=0.4, settings=GripperSettings(scene="jaws", timestep=DT)
    )
    np.testing.assert_array_equal(soft.stopped, rigid.stopped)
    np.testing.assert_allclose(soft.mnf, rigid.mnf, rtol=1e-5)
    np.testing.assert_allclose(soft.tsd, rigid.tsd, rtol=1e-5)


def test_refusals_are_one_line():
    with pytest.raises(InputError, match="pad_stiffness: expected only with contact soft"):
        GripperSettings(pad_stiffness=1e5)
    with pytest.raises(InputError, match="pad_damping: expected a value >= 0 N s/m"):
        GripperSettings(contact="soft", pad_damping=-1.0)
    for contact in ("soft", "soft-regularised"):
        with pytest.raises(ModelError, match=r"needs a timestep <= 0.000354 s"):
            mm.load_model(settings=GripperSettings(contact=contact, timestep=1e-3))


def test_experiment_gripper_block_takes_the_pads():
    text = """
name: soft_check
backend: mujoco
controller: pi
sweep: {kp: [10], ki: [30]}
gripper: {contact: soft, pad_stiffness: 2.0e+4, timestep: 2.5e-4}
"""
    settings = RunPlan.of(from_mapping(yaml.safe_load(text))).gripper
    assert (settings.contact, settings.pad_stiffness, settings.pad_damping) == ("soft", 2e4, None)
    regularised = RunPlan.of(
        from_mapping(yaml.safe_load(text.replace("contact: soft", "contact: soft-regularised")))
    ).gripper
    assert regularised.contact == "soft-regularised" and regularised.pad_stiffness == 2e4
    with pytest.raises(Exception, match="pad_stiffness"):
        from_mapping(yaml.safe_load(text.replace("contact: soft", "contact: noslip")))


CLAIM_GAINS = [(10, 30), (20, 30), (30, 30), (55, 30), (100, 30), (10, 10), (10, 20)]


@pytest.mark.slow
def test_rung_l1_gives_l0s_claims_on_every_claim_gain():
    """Every gain the stop claims read (Figs. 3, 4, 7), PI and MPI, 10 s: rung L1 (soft
    pads, 0.25 ms) against L0 (rigid pads, 1 ms) gives the same stops, MNF within 0.05 %
    and TSD within 0.15 % (measured 0.035 % and 0.099 %); against L0 at L1's own step
    within 1e-5 (measured 3e-6): the step, not the pad, is what moves them."""
    kp = [float(g[0]) for g in CLAIM_GAINS]
    ki = [float(g[1]) for g in CLAIM_GAINS]
    for controller in ("pi", "mpi"):
        l1 = simulate(controller, kp, ki, settings=GripperSettings(contact="soft", timestep=DT))
        for settings, mnf_tol, tsd_tol in (
            (GripperSettings(), 5e-4, 1.5e-3),
            (GripperSettings(timestep=DT), 1e-5, 1e-5),
        ):
            l0 = simulate(controller, kp, ki, settings=settings)
            np.testing.assert_array_equal(l1.stopped, l0.stopped)
            np.testing.assert_allclose(l1.mnf, l0.mnf, rtol=mnf_tol)
            np.testing.assert_allclose(l1.tsd, l0.tsd, rtol=tsd_tol)
