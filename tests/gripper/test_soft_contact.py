"""Rung L1's soft pads: the stated stiffness and damping are what MuJoCo's contact does.

References are closed forms of a spring-damper pad (slipmj.gripper.soft_contact derives
the solref conversion from MuJoCo's documented constraint model): a static squeeze F per
pad presses it in by F / k; a held bar's friction rows are a damper c times the effective
impratio, so a load W shared by two pads creeps at W / (2 c impratio_eff).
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
from slipmj.gripper.settings import GripperSettings

DT = 2.5e-4  # (s): resolves a 1e5 N/m pad on 50 g fingers (omega dt = 0.35)


def _squeezed(settings: GripperSettings, force: float, gravity: float, seconds: float):
    model = mm.load_model(settings=settings)
    model.opt.gravity[:] = [0.0, 0.0, -gravity]
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    data.ctrl[:] = force
    data.act[:] = force
    mujoco.mj_step(model, data, nstep=int(round(seconds / DT)))
    return model, data


@pytest.mark.parametrize("stiffness", [1e4, 1e5])
def test_static_squeeze_presses_each_pad_in_by_force_over_stiffness(stiffness):
    """20 N total (10 N per pad), no gravity, 0.3 s (over 100 pad time constants): the
    penetration is 10 N / k within 1e-6, and the pads press 20 N in total."""
    settings = GripperSettings(contact="soft", pad_stiffness=stiffness, timestep=DT)
    _, data = _squeezed(settings, 20.0, 0.0, 0.3)
    depth = np.array([-data.contact[i].dist for i in range(data.ncon)])
    assert data.ncon == 2
    np.testing.assert_allclose(depth, 10.0 / stiffness, rtol=1e-6)
    np.testing.assert_allclose(mm.pad_normal_forces(data).sum(), 20.0, rtol=1e-6)


def test_held_bar_creeps_at_load_over_friction_damping():
    """Gravity on, 20 N squeeze (cone 14 N > 9.81 N load): the bar creeps at
    m g / (2 c), c = 2 sqrt(k m_finger) the default critical damping, impratio_eff 1,
    within 1 %."""
    settings = GripperSettings(contact="soft", timestep=DT)
    model, data = _squeezed(settings, 20.0, 9.81, 0.3)
    _, c = settings.pad()
    assert c == pytest.approx(2.0 * np.sqrt(1e5 * 0.05))
    bar_mass = float(model.body("bar").mass[0])
    creep = abs(float(data.qvel[model.joint(mm.BAR_JOINT).dofadr[0]]))
    assert creep == pytest.approx(bar_mass * 9.81 / (2.0 * c), rel=1e-2)


def test_conversion_formula_by_hand():
    """solref = (-k (1 - d) A_hat, -c (1 - d) A_hat), A_hat = 1 / 0.05 + 1 / 1 kg^-1
    for a 50 g finger against the 1 kg bar, each on one slide joint."""
    model = mm.load_model(settings=GripperSettings(contact="soft", timestep=DT))
    a_hat = 1 / 0.05 + 1 / 1.0
    d = soft_contact.IMPEDANCE
    c = 2.0 * np.sqrt(1e5 * 0.05)
    for p in range(model.npair):
        np.testing.assert_allclose(
            model.pair_solref[p], [-1e5 * (1 - d) * a_hat, -c * (1 - d) * a_hat]
        )
        np.testing.assert_allclose(model.pair_solimp[p][:2], [d, d])
    assert model.opt.noslip_iterations == 0


def test_refusals_are_one_line():
    with pytest.raises(InputError, match="pad_stiffness: expected only with contact soft"):
        GripperSettings(pad_stiffness=1e5)
    with pytest.raises(InputError, match="pad_damping: expected a value >= 0 N s/m"):
        GripperSettings(contact="soft", pad_damping=-1.0)
    with pytest.raises(ModelError, match=r"needs a timestep <= 0.000354 s"):
        mm.load_model(settings=GripperSettings(contact="soft", timestep=1e-3))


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
    with pytest.raises(Exception, match="pad_stiffness"):
        from_mapping(yaml.safe_load(text.replace("contact: soft", "contact: noslip")))
