"""The figures slipmj/models/gripper/README.md states about the contact, measured again.

``python3 docs/measure_gripper.py`` (about a minute) prints each figure with the MuJoCo
version, on the shipped model at its own step unless a line says otherwise. The
cross-validation tables come from ``slipmj crossval`` itself (the README names the
commands); this script measures what crossval does not: the contact of a bar held sliding
at a set speed, the solver options' effect, the held bar, the penetration.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # measure this checkout

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import yaml  # noqa: E402

from slipmj.core.plant import Plant  # noqa: E402
from slipmj.gripper import friction, sanity  # noqa: E402
from slipmj.gripper import model as mm  # noqa: E402
from slipmj.gripper import scene as sc  # noqa: E402
from slipmj.gripper import simulate as gsim  # noqa: E402
from slipmj.gripper.settings import GripperSettings  # noqa: E402
from slipmj.onedim import closed_form  # noqa: E402


def _bar_with_noslip_iterations(iterations: int, folder: Path) -> str:
    """A scene description in ``folder``: the bar's, its noslip solver with ``iterations``
    passes (a scene's solvers are its description's, slipmj.gripper.scene)."""
    bar = sc.resolve("bar")
    raw = yaml.safe_load(bar.path.read_text())
    raw["name"] = f"bar-noslip-{iterations}"
    raw["model"] = str(bar.model_path)
    raw["solvers"]["noslip"]["noslip_iterations"] = iterations
    path = folder / f"bar_noslip_{iterations}.yaml"
    path.write_text(yaml.safe_dump(raw))
    return str(path)


def _home(model, force=20.0):
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    data.ctrl[:] = force
    data.act[:] = force
    return data


def sliding(model, speed, steps=300, force=20.0):
    """A bar held sliding at ``speed`` m/s under ``force`` N: friction / normal (mean over
    the last half), the normal force's per-step std / mean, steps without contact, the
    fingers' largest outward speed and the largest total normal force."""
    data = _home(model, force)
    bar = model.jnt_dofadr[model.joint(mm.BAR_JOINT).id]
    fingers = [model.jnt_dofadr[model.joint(j).id] for j in mm.FINGER_JOINTS]
    ratio, normal, lost, out_speed = [], [], 0, 0.0
    for i in range(steps):
        data.qvel[bar] = speed
        mujoco.mj_step(model, data)
        n = float(np.sum(mm.pad_normal_forces(data)))
        if i >= steps // 2:
            normal.append(n)
            if n > 0:
                ratio.append(mm.friction_force(data) / n)
        lost += n <= 0.0
        out_speed = max(out_speed, -min(data.qvel[f] for f in fingers))
    normal = np.array(normal)
    return (
        float(np.mean(ratio)) if ratio else float("nan"),
        float(normal.std() / normal.mean()),
        lost,
        out_speed,
        float(normal.max()),
    )


def held(model, seconds=0.5):
    """The bar at ``home`` (20 N squeeze): creep (m/s) over ``seconds`` after as long
    again, each pad's friction (N), the finger's penetration (m)."""
    data = _home(model)
    n = int(round(seconds / model.opt.timestep))
    mujoco.mj_step(model, data, nstep=n)
    x0 = mm.slip(data)
    mujoco.mj_step(model, data, nstep=n)
    creep = (mm.slip(data) - x0) / seconds
    left = model.jnt_qposadr[model.joint(mm.FINGER_JOINTS[0]).id]
    return creep, mm.pad_friction_forces(data), float(data.qpos[left]), data


def main() -> None:
    print(f"mujoco {mujoco.__version__}, timestep {mm.load_model().opt.timestep:g} s")
    model = mm.load_model()
    for v in (0.01, 0.1, 1.0, 3.0):
        r, chatter, lost, _, _ = sliding(model, v)
        print(
            f"noslip, sliding at {v:g} m/s: friction / normal {r:.5f}, normal std/mean "
            f"{chatter:.2g}, steps without contact {lost}"
        )
    for eff in (1e-1, 1e-2, 1e-3, 1e-4, 1e-6, 1e-8):
        m = mm.load_model()
        m.opt.impratio = eff * friction.MU_Y_FACTOR**2
        r, chatter, lost, _, _ = sliding(m, 3.0)
        print(
            f"impratio_eff {eff:g} at 3 m/s: friction / normal {r:.4f}, normal std/mean "
            f"{chatter:.3g}, steps without contact {lost}"
        )
    coupled = mm.load_model(settings=GripperSettings(contact="coupled"))
    for v in (1.0,):
        r, chatter, lost, out, peak = sliding(coupled, v, steps=300)
        print(
            f"coupled (impratio_eff 100), 50 g fingers, sliding at {v:g} m/s: fingers thrown "
            f"out at up to {out:.3g} m/s, peak normal {peak:.4g} N against 20 N, "
            f"{lost} of 300 steps without contact, friction / normal {r:.4f}"
        )
    # a lag started from zero force: the first steps of the contact (MPI 20/30, T 0.05 s)
    r = gsim.simulate("mpi", 20.0, 30.0, Plant(tau=0.05), duration=0.05, record=True)
    contact, applied = r.extras["contact_normal_force"][0], r.normal_force[0]
    print(
        "lag from zero, MPI 20/30, first 6 ms: applied "
        f"{applied[:7].round(3).tolist()} N, contact {contact[:7].round(3).tolist()} N"
    )
    rel = np.abs(contact[1:] - applied[1:]) / applied[1:]
    print(
        f"  |contact - applied| / applied: steps 1-5 up to {rel[:5].max():.2g}, from 10 ms "
        f"on up to {rel[10:].max():.2g}"
    )
    # the held bar
    creep, pads, pen, data = held(model)
    print(
        f"home: creep {creep:.2g} m/s, pad friction {pads.round(3).tolist()} N "
        f"(sum {pads.sum():.4f}), finger penetration {pen:.3g} m at 10 N per pad "
        f"({pen / 10:.3g} m per N)"
    )
    for dt in (1e-4, 5e-4):
        _, _, pen_dt, _ = held(mm.load_model(timestep=dt))
        print(f"home at dt = {dt:g} s: finger penetration {pen_dt:.3g} m at 10 N per pad")
    efc = data.efc_R[:6]
    print(f"home: efc_R of the contact rows (normal, y, z per pad) {efc.round(4).tolist()}")
    m = mm.load_model()
    m.opt.noslip_iterations = 0
    creep0, *_ = held(m)
    print(f"noslip_iterations 0: the held bar creeps at {creep0:.3g} m/s")
    m = mm.load_model()
    for i in range(m.npair):
        m.pair_friction[i, :2] = [0.7, 0.7]  # mu_y = mu: noslip's 2-D solve gives up
    m.opt.impratio = 1e-6  # the same effective softness as the shipped 1e-4 with mu_y = 10 mu
    creep_y, *_ = held(m)
    print(f"mu_y = mu (impratio 1e-6): the held bar creeps at {creep_y:.3g} m/s")
    # simulations with changed options (the loop, the stick rule)
    runs = [("mpi", 20.0, 30.0), ("pi", 10.0, 20.0), ("pi", 100.0, 500.0)]
    base = [gsim.simulate(k, kp, ki, duration=3.0) for k, kp, ki in runs]
    print(
        "shipped: "
        + ", ".join(
            f"{k} {kp:g}/{ki:g} TSD {b.tsd[0]:.6f} MNF {b.mnf[0]:.5f} stop {b.stop_time[0]:.4f}"
            for (k, kp, ki), b in zip(runs, base)
        )
    )
    with tempfile.TemporaryDirectory() as folder:
        for iters in (3, 10, 20):
            settings = GripperSettings(scene=_bar_with_noslip_iterations(iters, Path(folder)))
            got = [gsim.simulate(k, kp, ki, duration=3.0, settings=settings) for k, kp, ki in runs]
            assert mm.load_model(settings=settings).opt.noslip_iterations == iters
            worst = max(abs(g.tsd[0] / b.tsd[0] - 1) for g, b in zip(got, base))
            print(f"noslip_iterations {iters}: largest TSD change {worst:.2g}")
    for tol in (1e-9, 1e-3):
        friction.CONE_TOL = tol
        r = gsim.simulate("pi", 10.0, 20.0, duration=3.0)
        print(f"CONE_TOL {tol:g}: PI 10/20 stop {r.stop_time[0]:.4f} s")
    friction.CONE_TOL = 1e-6
    r = gsim.simulate("pi", 10.0, 20.0, duration=3.0)
    print(f"CONE_TOL 1e-6 (shipped): PI 10/20 stop {r.stop_time[0]:.4f} s")
    for steps in (4.0, 10.0):
        mm.TIMECONST_STEPS = steps
        got = [gsim.simulate(k, kp, ki, duration=3.0) for k, kp, ki in runs]
        worst = max(
            max(abs(g.tsd[0] / b.tsd[0] - 1), abs(g.mnf[0] / b.mnf[0] - 1))
            for g, b in zip(got, base)
        )
        print(f"solref time constant {steps:g} dt: largest TSD or MNF change {worst:.2g}")
    mm.TIMECONST_STEPS = 2.0
    # after a dynamic stop the bar stays put
    r = gsim.simulate("mpi", 20.0, 30.0, duration=1.0, record=True, end_early=False)
    after = r.t > r.stop_time[0] + 0.02
    print(
        f"MPI 20/30 stops at {r.stop_time[0]:.4f} s; from 20 ms later |v| <= "
        f"{np.abs(r.velocity[0, after]).max():.2g} m/s"
    )
    # light friction: noslip's guard raises mu_y
    low = Plant(mu=0.3)
    r = gsim.simulate("pi", 10.0, 30.0, low, duration=10.0)
    exact = closed_form.solve("pi", np.array([10.0]), np.array([30.0]), low)
    print(
        f"mu = 0.3, PI 10/30: TSD {r.tsd[0]:.6f} m, exact {float(exact.tsd[0]):.6f} m "
        f"(rel {abs(r.tsd[0] / exact.tsd[0] - 1):.2g})"
    )
    # a bar light against its fingers (the check bypassed), gains scaled with the mass so
    # that the dynamics are the nominal ones
    sanity.MIN_BAR_TO_FINGER = 0.0
    for ratio in (170, 500, 1700):
        mass = 0.05 / ratio
        plant = Plant(mass=mass)
        got = gsim.simulate("mpi", 20.0 * mass, 30.0 * mass, plant, duration=1.0, record=True)
        ref = closed_form.solve("mpi", np.array([20.0 * mass]), np.array([30.0 * mass]), plant)
        print(
            f"bar 1/{ratio} of a finger, MPI scaled 20/30: TSD rel "
            f"{got.tsd[0] / float(ref.tsd[0]) - 1:+.3g}, contact rms dev "
            f"{got.extras['contact_force_rms_dev'][0]:.2g}"
        )
    sanity.MIN_BAR_TO_FINGER = 0.01


if __name__ == "__main__":
    main()
