"""Where a rung's step goes: MuJoCo's own stage timers on one ``MjData``, beside the
batch's rate (``slipmj bench --only ladder`` prints the table).

For each rung, a few gain pairs of the ladder's sub-grid (:data:`GAINS`, PI and MPI, the
paper's nominal plant) are run closed-loop on one ``MjData`` (:class:`~slipmj.gripper.
stepping.SingleStepper`, the loop's own ends on) for ``duration`` simulated seconds, and
every step's time is split by MuJoCo's timers (``MjData.timer``, s):

* ``collision``: collision detection (``mjTIMER_POS_COLLISION``);
* ``constraint_setup``: making and projecting the constraints (``POS_MAKE``,
  ``POS_PROJECT``);
* ``solver``: the main (Newton) constraint solver, and ``noslip``: the noslip sweeps.
  MuJoCo times both in ``mjTIMER_CONSTRAINT``; the main solver alone is timed again on a
  copy of each step's state with noslip off, and noslip is the difference. ``sweeps``:
  noslip's sweeps per step (MuJoCo's ``solver_niter`` less the main solver's);
* ``kinematics_and_sensors``: the rest of the step (kinematics, inertia, velocity and
  actuation stages, sensors, the smooth acceleration, the integration).

All in us per simulation-step of one ``MjData`` on one thread. The loop's own Python work
(controller, friction law, reading the scene) is vectorised over the batch, so its cost
per simulation-step is the batch's (:mod:`slipmj.ladder.bench` measures it beside
MuJoCo's share of the batch step), not one ``MjData``'s.

Units: us, s.
"""

from __future__ import annotations

import time

import mujoco

#: (K_P, K_I) pairs profiled per controller: sub-grid corners and its middle (N s/m, N/m).
GAINS = ((10.0, 10.0), (30.0, 80.0), (55.0, 140.0), (100.0, 500.0))
#: Simulated time per profiled run (s).
PROFILE_DURATION = 0.25  # (s)
#: The stages reported, in order.
STAGES = (
    "collision",
    "constraint_setup",
    "solver",
    "noslip",
    "kinematics_and_sensors",
)


_TIMERS = [mujoco.mjtTimer(i) for i in range(int(mujoco.mjtTimer.mjNTIMER))]


def _timer(data: mujoco.MjData, which) -> float:
    return float(data.timer[int(which)].duration)


def profile_rung(rung, duration: float = PROFILE_DURATION, gains=GAINS) -> dict[str, float]:
    """The rung's per-step time by stage (module doc), us per simulation-step, and
    ``sweeps`` (noslip sweeps per step) and ``steps`` (steps profiled)."""
    from slipmj.gripper import model as mm
    from slipmj.gripper.single_run import single_run

    settings = rung.settings
    total = dict.fromkeys(STAGES, 0.0)
    sweeps = 0.0
    steps = 0
    T = mujoco.mjtTimer
    loaded = mm.load(settings=settings)  # one model: every run has the same plant
    model = loaded.model
    for kind in ("pi", "mpi"):
        for kp, ki in gains:
            run = single_run(settings, kind, kp, ki, duration, loaded=loaded)
            data, loop = run.stepper.data, run.loop
            scratch = mujoco.MjData(model)
            while loop.k < loop.nstep:  # a single run: stepped until it ends
                # the main solver alone, on a copy of the state this step starts from
                mujoco.mj_copyData(scratch, model, data)
                cap = model.opt.noslip_iterations
                model.opt.noslip_iterations = 0
                mujoco.mj_fwdPosition(model, scratch)
                mujoco.mj_fwdVelocity(model, scratch)
                mujoco.mj_fwdActuation(model, scratch)
                mujoco.mj_fwdAcceleration(model, scratch)
                t0 = time.perf_counter()
                mujoco.mj_fwdConstraint(model, scratch)
                main = time.perf_counter() - t0
                main_iterations = int(scratch.solver_niter[0])
                model.opt.noslip_iterations = cap
                before = {w: _timer(data, w) for w in _TIMERS}
                more = loop.advance()
                d = {w: _timer(data, w) - before[w] for w in _TIMERS}
                constraint = d[T.mjTIMER_CONSTRAINT]
                setup = d[T.mjTIMER_POS_MAKE] + d[T.mjTIMER_POS_PROJECT]
                total["collision"] += d[T.mjTIMER_POS_COLLISION]
                total["constraint_setup"] += setup
                total["solver"] += min(main, constraint)
                total["noslip"] += max(constraint - main, 0.0)
                total["kinematics_and_sensors"] += (
                    d[T.mjTIMER_STEP] - d[T.mjTIMER_POS_COLLISION] - setup - constraint
                )
                sweeps += max(int(data.solver_niter[0]) - main_iterations, 0)
                steps += 1
                if not more:
                    break
    out = {k: 1e6 * v / max(steps, 1) for k, v in total.items()}
    out["sweeps"] = sweeps / max(steps, 1)
    out["steps"] = float(steps)
    return out


def profile(duration: float = PROFILE_DURATION) -> dict[str, dict[str, float]]:
    """Every rung's profile (:func:`profile_rung`), by rung name."""
    from slipmj.ladder import rungs

    return {r.name: profile_rung(r, duration) for r in rungs.RUNGS}


def table(profiles: dict[str, dict[str, float]], batch: dict[str, dict[str, float]]) -> str:
    """A Markdown table per rung: the batch's us per simulation-step (all, MuJoCo's step,
    the loop's Python), then MuJoCo's stages of one ``MjData`` as shares of its step and
    noslip's sweeps per step. ``batch``: rung -> ``{"total_us", "mujoco_us"}``."""
    head = ["rung", "batch us/sim-step", "MuJoCo", "Python", *STAGES, "noslip sweeps/step"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for name, row in profiles.items():
        step = sum(row[s] for s in STAGES)
        b = batch.get(name, {})
        total, mj = b.get("total_us", float("nan")), b.get("mujoco_us", float("nan"))
        cells = [f"{100 * row[s] / max(step, 1e-12):.0f} %" for s in STAGES]
        lines.append(
            "| "
            + " | ".join(
                [name, f"{total:.1f}", f"{mj:.1f}", f"{total - mj:.1f}", *cells]
                + [f"{row['sweeps']:.1f}"]
            )
            + " |"
        )
    return "\n".join(lines)
