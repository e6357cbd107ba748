"""Closed-loop PI / MPI slip control on the MuJoCo gripper, many gain pairs at once.

One simulation per gain pair. :func:`simulate` runs them all in one
``mujoco.batch.Batch`` (threads across simulations, GIL released) and drives every
simulation's actuator from one vectorised :class:`~slipmj.controllers.PIController`
between ``batch.step()`` calls; :func:`simulate_single` runs one gain pair with a plain
``mj_step`` loop on one ``MjData`` and gives the same numbers bit for bit (both paths run
the same :class:`_Loop`; a test checks it); :func:`view` drives MuJoCo's passive viewer
with that loop.

Every control step (= every physics step, ``timestep``), for each simulation:

1. read the slip velocity v (the ``bar_slide`` qvel, which is what the ``slip_vel``
   sensor reports; reading the state avoids an extra forward pass), the applied force
   and the measured pad normal forces of the step just taken;
2. the plant's Coulomb law (paper eq. 5-7): the bar's friction limit for the next step is
   ``mu_eff * N`` with N the measured sum of pad normal forces and ``mu_eff`` = mu while
   sliding, mu_static while stuck (stuck: |v| < ``V_STICK`` and friction below its limit;
   it slides again once friction reaches its limit), written to the per-simulation
   ``dof_frictionloss``;
3. the controller sees ``v + w(t)`` (band-limited white noise, one realisation shared
   by every simulation) and its output becomes ``ctrl``, the requested total normal force.

Start of the grasp (t = 0): the bar slips at v0 and the fingers already squeeze with the
controller's first output ``u0 = K_P (v0 + w(0))``: actuator activation = u0, and before
t = 0 the contact is settled for ``SETTLE_TIME`` with the bar held at slip 0, velocity
v0, so the pad penetration, the contact force (= u0) and the solver's warm start are
those of the sliding grasp. The clock and the slip are then set to 0.

MNF is defined on the *applied* normal force: the actuator force after its lag, the
paper's f_n (equal to the command when tau = 0). ``extras`` adds ``mnf_command`` (max of
the controller's output), ``mnf_contact`` (max of the measured pad normal force sum,
from the contact sensors) and ``dropped`` (the bar slipped past the pads).
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from dataclasses import dataclass
from typing import Callable, Sequence

import mujoco
import numpy as np

from slipmj import mujoco_model as mm
from slipmj.backends import RECORD_DT  # one spacing of recorded samples for both models
from slipmj.controllers import ControllerKind, PIController
from slipmj.noise import BandLimitedWhiteNoise
from slipmj.plant import NOMINAL_DURATION, Plant
from slipmj.results import RunResult

#: Contact settling before t = 0 (s): 100 contact time constants at the default step.
SETTLE_TIME = 0.02  # (s)
#: Below this slip speed, with friction under its limit, the bar counts as stuck.
V_STICK = 1e-4  # (m/s)
#: Friction within this fraction of its limit counts as saturated (sliding).
SATURATION_TOL = 1e-3  # (-)
#: Speeds above this are a blown-up simulation.
V_DIVERGED = 1e3  # (m/s)
#: A deterministic run (no noise) whose every simulation has been stuck this long, with
#: the actuator force settled on its (then constant) command, can change no more: the
#: batch ends there instead of stepping on to ``duration``. Creep of a held bar is 0 with
#: noslip (README), so the metrics are those at ``duration``.
SETTLED_HOLD = 0.02  # (s)
#: Simulations per batch of a large sweep (sorted by expected stop time, see
#: ``_by_expected_stop``); large enough that mujoco.batch runs at full speed.
SUB_BATCH = 1024
#: The actuator force counts as settled within this fraction of the command.
SETTLED_FORCE_TOL = 1e-9  # (-)

_BAD_WARNINGS = tuple(int(w) for w in (
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQACC,
))


def default_nthread() -> int:
    """Threads for a batch: min(2, CPUs), as the project's machines have 2 cores."""
    return max(1, min(2, os.cpu_count() or 1))


@dataclass(frozen=True)
class PlantArrays:
    """Per-simulation plant parameters, each of shape ``(n,)``, plus shared ones.

    mass (kg), mu, mu_static (-), v0 (m/s), tau (s) and disturbance (N) may differ
    between simulations of one batch; gravity and the noise (psd, dt, seed) are shared,
    because the noise realisation is common to the sweep.
    """

    mass: np.ndarray
    mu: np.ndarray
    mu_static: np.ndarray
    v0: np.ndarray
    tau: np.ndarray
    disturbance: np.ndarray
    gravity: float
    noise_psd: float
    noise_dt: float
    seed: int

    PER_SIM = ("mass", "mu", "mu_static", "v0", "tau", "disturbance")
    SHARED = ("gravity", "noise_psd", "noise_dt", "seed")

    @classmethod
    def of(cls, plants: Plant | Sequence[Plant], n: int) -> "PlantArrays":
        """From one Plant (every simulation) or ``n`` Plants (one each)."""
        plants = [plants] if isinstance(plants, Plant) else list(plants)
        if len(plants) not in (1, n):
            raise ValueError(f"plants: expected 1 or {n} Plant objects, got {len(plants)}")
        first = plants[0]
        for p in plants:
            for key in cls.SHARED:
                if getattr(p, key) != getattr(first, key):
                    raise ValueError(
                        f"plants: {key} must be the same for every simulation of a batch "
                        f"({getattr(first, key)!r} != {getattr(p, key)!r})"
                    )
        arrays = {
            key: np.broadcast_to(np.array([getattr(p, key) for p in plants], float), (n,)).copy()
            for key in cls.PER_SIM
        }
        return cls(**arrays, **{key: getattr(first, key) for key in cls.SHARED})


# -- the two ways of stepping: a batch of simulations, or one MjData ----------------------


class _BatchBackend:
    """n simulations in one ``mujoco.batch.Batch``; fields are live (n, ...) arrays."""

    def __init__(self, model: mujoco.MjModel, params: PlantArrays, n: int, nthread: int):
        from mujoco import batch as mjbatch

        self.index = mm.GripperIndex.of(model)
        self.batch = b = mjbatch.Batch(model, n, nthread=nthread)
        ix = self.index
        b.body(mm.BAR_BODY).mass = params.mass[:, None]
        b.set_const()  # body_mass feeds invweight0, hence the constraint softness
        b.expand("actuator_dynprm")[:, ix.grip, 0] = params.tau
        self.frictionloss = b.expand("dof_frictionloss")[:, ix.bar_dof]
        b.reset(keyframe=model.key("home").id)
        qpos, qvel = b.bind("qpos"), b.bind("qvel")
        self.slip, self.velocity = qpos[:, ix.bar_qpos], qvel[:, ix.bar_dof]
        self._time = b.bind("time")
        self.ctrl, self.act = b.bind("ctrl")[:, ix.grip], b.bind("act")[:, ix.grip]
        self.applied = b.bind("qfrc_applied")[:, ix.bar_dof]
        self.force = b.bind("actuator_force")[:, ix.grip]
        self.friction = b.bind("qfrc_constraint")[:, ix.bar_dof]
        sd = b.bind("sensordata")
        self.normal_l, self.normal_r = (sd[:, a + 1] for a in ix.pad_sensor_adr)
        self.failed = np.zeros(n, bool)

    def reset_clock(self):
        self._time[:] = 0.0

    def step(self):
        from mujoco import batch as mjbatch

        try:
            if self.failed.any():
                self.batch.step(ids=np.flatnonzero(~self.failed))
            else:
                self.batch.step()
        except mjbatch.SimulationError as error:  # those keep their state; mark them
            self.failed[np.asarray(error.ids, int)] = True

    def bad_warnings(self) -> np.ndarray:
        w = np.asarray(self.batch.warning)
        return (w[:, list(_BAD_WARNINGS), 1] > 0).any(axis=1) | self.failed


class _SingleBackend:
    """One simulation on one MjData with ``mj_step``; fields are (1,) views."""

    def __init__(self, model: mujoco.MjModel, params: PlantArrays, callback=None):
        self.index = ix = mm.GripperIndex.of(model)
        self.model = m = model
        m.body(mm.BAR_BODY).mass[:] = params.mass[0]
        self.data = d = mujoco.MjData(m)
        mujoco.mj_setConst(m, d)
        m.actuator_dynprm[ix.grip, 0] = params.tau[0]
        self.frictionloss = m.dof_frictionloss[ix.bar_dof : ix.bar_dof + 1]
        mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
        mujoco.mj_forward(m, d)  # as Batch.reset's default stage
        one = lambda array, i: array[i : i + 1]  # noqa: E731  (a writable (1,) view)
        self.slip, self.velocity = one(d.qpos, ix.bar_qpos), one(d.qvel, ix.bar_dof)
        self.ctrl, self.act = one(d.ctrl, ix.grip), one(d.act, ix.grip)
        self.applied = one(d.qfrc_applied, ix.bar_dof)
        self.force = one(d.actuator_force, ix.grip)
        self.friction = one(d.qfrc_constraint, ix.bar_dof)
        self.normal_l, self.normal_r = (one(d.sensordata, a + 1) for a in ix.pad_sensor_adr)
        self.callback = callback

    def reset_clock(self):
        self.data.time = 0.0

    def step(self):
        mujoco.mj_step(self.model, self.data)
        if self.callback is not None:
            self.callback(self.model, self.data)

    def bad_warnings(self) -> np.ndarray:
        return np.array([any(self.data.warning[w].number > 0 for w in _BAD_WARNINGS)])


# -- the control loop, shared by both backends -------------------------------------------


class _Loop:
    """Settles the grasp, then advances plant logic + controller one step at a time."""

    def __init__(self, backend, kind, kp, ki, params: PlantArrays, duration: float,
                 dt: float, record: bool):
        self.be, self.p, self.dt = backend, params, dt
        self.controller = PIController.of_kind(kind, kp, ki)
        n = self.controller.n
        self.nstep = int(round(duration / dt))
        noise = BandLimitedWhiteNoise(params.noise_psd, params.noise_dt, duration, params.seed)
        self.noise = noise(np.arange(self.nstep + 1) * dt)  # w(t_k), shared, (nstep+1,)
        self.k = 0
        self.stuck = np.zeros(n, bool)
        self.stuck_since = np.full(n, np.nan)
        self.dropped = np.zeros(n, bool)
        self.runaway = np.zeros(n, bool)
        self.record_every = max(1, int(round(RECORD_DT / dt)))
        self.series = None
        self.qpos = None  # (nt, nq) joint positions, recorded on a single MjData for rendering
        self.ended_at = duration
        if record:
            nt = self.nstep // self.record_every + 1
            self.series = {k: np.zeros((n, nt)) for k in ("velocity", "slip", "force", "contact")}
            self.t = np.arange(nt) * self.record_every * dt
            if isinstance(backend, _SingleBackend):
                self.qpos = np.zeros((nt, backend.model.nq))
        self._settle()

    def _normal(self):
        return np.abs(self.be.normal_l) + np.abs(self.be.normal_r)

    def _settle(self):
        be, p = self.be, self.p
        u0 = self.controller.reset(p.v0 + self.noise[0])
        be.ctrl[:] = u0
        be.act[:] = u0  # the actuator force is already built (no lag transient)
        be.applied[:] = p.disturbance
        be.frictionloss[:] = p.mu * u0
        for _ in range(max(1, int(round(SETTLE_TIME / self.dt)))):
            be.slip[:] = 0.0
            be.velocity[:] = p.v0
            be.step()
        be.slip[:] = 0.0
        be.velocity[:] = p.v0
        be.reset_clock()
        self.normal = self._normal()
        self.mnf = u0.copy()
        self.mnf_command = u0.copy()
        self.mnf_contact = self.normal.copy()
        self._record(0, p.v0, np.zeros_like(u0), u0, self.normal)

    def _record(self, i, v, x, f, n):
        if self.series is not None:
            s = self.series
            s["velocity"][:, i], s["slip"][:, i], s["force"][:, i], s["contact"][:, i] = v, x, f, n
        if self.qpos is not None:
            self.qpos[i] = self.be.data.qpos

    def advance(self) -> bool:
        """One control + physics step; False once the run is over."""
        if self.k >= self.nstep:
            return False
        be, p = self.be, self.p
        limit = np.where(self.stuck, p.mu_static, p.mu) * self.normal
        be.frictionloss[:] = limit
        be.step()
        self.k += 1
        t = self.k * self.dt
        v, x = be.velocity.copy(), be.slip.copy()
        force = be.force.copy()  # applied during the step just taken
        self.normal = self._normal()
        saturated = np.abs(be.friction) >= (1.0 - SATURATION_TOL) * limit
        slow = np.abs(v) < V_STICK
        enter = ~self.stuck & slow & ~saturated
        leave = self.stuck & saturated
        self.stuck = (self.stuck | enter) & ~leave
        self.stuck_since = np.where(enter, t, np.where(leave, np.nan, self.stuck_since))
        u = self.controller.step(v + self.noise[self.k], self.dt)
        be.ctrl[:] = u
        np.maximum(self.mnf, force, out=self.mnf)
        np.maximum(self.mnf_command, u, out=self.mnf_command)
        np.maximum(self.mnf_contact, self.normal, out=self.mnf_contact)
        self.dropped |= x > be.index.usable_slip
        self.runaway |= ~np.isfinite(v) | (np.abs(v) > V_DIVERGED)
        if self.series is not None and self.k % self.record_every == 0:
            self._record(self.k // self.record_every, v, x, force, self.normal)
        if self.k % self.record_every == 0 and self._settled(t, force, u):
            self._hold_to_end()
            return False
        return True

    def _settled(self, t, force, u) -> bool:
        """True once nothing can change any more (see ``SETTLED_HOLD``)."""
        if self.p.noise_psd > 0 or not self.stuck.all():
            return False
        held = t - self.stuck_since >= SETTLED_HOLD
        steady = np.abs(force - u) <= SETTLED_FORCE_TOL * np.maximum(u, 1.0)
        return bool(np.all(held & steady))

    def _hold_to_end(self):
        """Ends the run early: the recorded series keep their last values to the end."""
        if self.series is not None:
            last = self.k // self.record_every
            for values in self.series.values():
                values[:, last + 1 :] = values[:, last : last + 1]
            if self.qpos is not None:
                self.qpos[last + 1 :] = self.qpos[last]
        self.ended_at = self.k * self.dt
        self.k = self.nstep

    def result(self, kind, method: str, duration: float) -> RunResult:
        c, be = self.controller, self.be
        diverged = self.runaway | be.bad_warnings()
        tsd = np.where(diverged, np.nan, be.slip.copy())
        mnf = np.where(diverged, np.nan, self.mnf)
        stop = np.where(self.stuck & ~diverged & ~self.dropped, self.stuck_since, np.nan)
        finite = (np.isfinite(stop) | (c.ki > 0)) & ~self.dropped & ~diverged
        extras = {
            "mnf_command": self.mnf_command.copy(),
            "mnf_contact": self.mnf_contact.copy(),
            "dropped": self.dropped.copy(),
            "timestep": self.dt,
            "simulated_until": self.ended_at,  # s; < duration if every run had settled
        }
        series = {}
        if self.series is not None:
            s = self.series
            series = dict(t=self.t, velocity=s["velocity"], slip=s["slip"], normal_force=s["force"])
            extras["contact_normal_force"] = s["contact"]
        if self.qpos is not None:
            extras["qpos"] = self.qpos
        return RunResult(
            controller=ControllerKind(kind), kp=c.kp.copy(), ki=c.ki.copy(), mnf=mnf, tsd=tsd,
            stop_time=stop, finite_slip=finite, diverged=diverged, method=method,
            duration=float(duration), extras=extras, **series,
        )


# -- public API ------------------------------------------------------------------------------


def _prepare(kp, ki, plants, timestep, duration):
    kp = np.atleast_1d(np.asarray(kp, dtype=float))
    ki = np.atleast_1d(np.asarray(ki, dtype=float))
    kp, ki = (np.array(g) for g in np.broadcast_arrays(kp, ki))
    if kp.ndim != 1:
        raise ValueError(f"gains must be scalars or 1-D arrays, got shape {kp.shape}")
    if not (duration > 0 and math.isfinite(duration)):
        raise ValueError(f"duration: expected a number > 0 s, got {duration!r}")
    params = PlantArrays.of(plants, kp.shape[0])
    model = mm.load_model(timestep=timestep)
    model.opt.gravity[:] = (0.0, 0.0, -params.gravity)
    return kp, ki, params, model


def simulate_variants(
    kind: ControllerKind | str,
    kp,
    ki,
    plants: Plant | Sequence[Plant],
    duration: float = NOMINAL_DURATION,
    *,
    record: bool = False,
    nthread: int | None = None,
    timestep: float | None = None,
    progress: Callable[[float], None] | None = None,
) -> RunResult:
    """Like :func:`simulate`, with a plant per simulation.

    Args:
      plants: one Plant for all, or ``n`` Plants (one per gain pair): mass, mu,
        mu_static, v0, tau and disturbance may differ; gravity, noise_psd, noise_dt and
        seed must be equal (ValueError otherwise).
    """
    kp, ki, params, model = _prepare(kp, ki, plants, timestep, duration)
    nthread = default_nthread() if nthread is None else int(nthread)
    order = _by_expected_stop(kind, kp, ki, params, duration)
    parts = [order[i : i + SUB_BATCH] for i in range(0, order.size, SUB_BATCH)]
    results = []
    for j, idx in enumerate(parts):
        sub = _subset(params, idx)
        backend = _BatchBackend(model, sub, idx.size, nthread)
        loop = _Loop(backend, kind, kp[idx], ki[idx], sub, duration, model.opt.timestep, record)
        every = max(1, loop.nstep // 100)
        while loop.advance():
            if progress is not None and loop.k % every == 0:
                progress((j + loop.k / loop.nstep) / len(parts))
        results.append(loop.result(kind, "mujoco-batch", duration))
    result = _merge(results, np.concatenate(parts), duration)
    result.extras.update({k: getattr(params, k) for k in PlantArrays.PER_SIM})
    result.extras["nthread"] = nthread
    return result


def _by_expected_stop(kind, kp, ki, params: PlantArrays, duration) -> np.ndarray:
    """Simulation indices sorted by when the 1-D model expects them to stop.

    A batch ends once all its simulations have settled, so sub-batches of simulations
    that stop at similar times end early together; those that never stop (over-damped
    PI) share the full-length batches. The order changes no result, only the run time.
    The closed form (no lag, no noise) is only a guess here; if it does not apply the
    order stays as given.
    """
    n = kp.size
    same = all(np.all(getattr(params, k) == getattr(params, k)[0]) for k in PlantArrays.PER_SIM)
    if n <= SUB_BATCH or not same:
        return np.arange(n)
    from slipmj import closed_form

    plant = Plant(mass=params.mass[0], gravity=params.gravity, mu=params.mu[0],
                  mu_static=params.mu_static[0], v0=params.v0[0],
                  disturbance=params.disturbance[0])
    if not closed_form.applies(plant, ki):
        return np.arange(n)
    guess = closed_form.solve(kind, kp, ki, plant, duration).stop_time
    return np.argsort(np.nan_to_num(guess, nan=np.inf), kind="stable")


def _subset(params: PlantArrays, idx) -> PlantArrays:
    per_sim = {k: getattr(params, k)[idx] for k in PlantArrays.PER_SIM}
    return dataclasses.replace(params, **per_sim)


def _merge(results: list[RunResult], order: np.ndarray, duration: float) -> RunResult:
    """One RunResult from sub-batch results whose rows are ``order`` of the original."""
    if len(results) == 1 and np.array_equal(order, np.arange(order.size)):
        return results[0]
    back = np.empty_like(order)
    back[order] = np.arange(order.size)

    def cat(arrays):
        return np.concatenate(arrays)[back]

    first = results[0]
    fields = {k: cat([getattr(r, k) for r in results])
              for k in ("kp", "ki", "mnf", "tsd", "stop_time", "finite_slip", "diverged")}
    extras = {k: cat([r.extras[k] for r in results])
              for k in first.extras if np.ndim(first.extras[k]) >= 1}
    extras["timestep"] = first.extras["timestep"]
    extras["simulated_until"] = max(r.extras["simulated_until"] for r in results)
    series = {}
    if first.t is not None:
        series = {"t": first.t, **{k: cat([getattr(r, k) for r in results])
                                   for k in ("velocity", "slip", "normal_force")}}
    return RunResult(controller=first.controller, method=first.method, duration=float(duration),
                     extras=extras, **fields, **series)


def simulate(
    kind: ControllerKind | str,
    kp,
    ki,
    plant: Plant = Plant(),
    duration: float = NOMINAL_DURATION,
    *,
    record: bool = False,
    nthread: int | None = None,
    timestep: float | None = None,
    progress: Callable[[float], None] | None = None,
) -> RunResult:
    """PI or MPI on the MuJoCo gripper, one simulation per gain pair, in one batch.

    Args:
      kind: "pi" or "mpi".
      kp, ki: gains, N s/m and N/m, scalars or ``(n,)``.
      plant: the plant (all simulations).
      duration: length of each run, s.
      record: also return t ``(nt,)`` and velocity, slip, normal_force ``(n, nt)``
        sampled every ~``RECORD_DT`` (and ``extras['contact_normal_force']``).
      nthread: batch threads; default min(2, CPUs).
      timestep: physics = control step, s; default that of scene.xml (1e-4 s).
      progress: called with the fraction done, about 100 times.

    Returns:
      A RunResult; ``mnf`` is the max of the applied actuator force (see the module doc),
      ``tsd`` the slip at the end, ``stop_time`` the start of the final stuck interval or
      NaN; extras: ``mnf_command``, ``mnf_contact``, ``dropped`` (all ``(n,)``).
    """
    return simulate_variants(kind, kp, ki, plant, duration, record=record, nthread=nthread,
                             timestep=timestep, progress=progress)


def simulate_single(
    kind: ControllerKind | str,
    kp: float,
    ki: float,
    plant: Plant = Plant(),
    duration: float = NOMINAL_DURATION,
    *,
    record: bool = False,
    timestep: float | None = None,
    callback: Callable[[mujoco.MjModel, mujoco.MjData], None] | None = None,
) -> RunResult:
    """One gain pair with a plain ``mj_step`` loop (same numbers as :func:`simulate`).

    Args:
      callback: called as ``callback(model, data)`` after every physics step, e.g. to
        sync a viewer (the settling steps before t = 0 included).

    With ``record=True``, ``extras['qpos']`` holds the joint positions ``(nt, nq)`` at
    the recorded times (what :mod:`slipmj.render` draws).
    """
    kp, ki, params, model = _prepare(kp, ki, plant, timestep, duration)
    if kp.shape[0] != 1:
        raise ValueError(f"simulate_single runs one gain pair, got {kp.shape[0]}")
    backend = _SingleBackend(model, params, callback)
    loop = _Loop(backend, kind, kp, ki, params, duration, model.opt.timestep, record)
    while loop.advance():
        pass
    return loop.result(kind, "mujoco-single", duration)


def view(
    kind: ControllerKind | str = "mpi",
    kp: float = 20.0,
    ki: float = 30.0,
    plant: Plant = Plant(),
    duration: float = NOMINAL_DURATION,
    *,
    timestep: float | None = None,
    slowdown: float = 1.0,
) -> RunResult:
    """Runs :func:`simulate_single` in MuJoCo's passive viewer (needs a display).

    Args:
      slowdown: wall-clock seconds per simulated second (1 = real time).
    """
    import mujoco.viewer

    state = {"viewer": None, "start": None}

    def sync(model, data):
        viewer = state["viewer"]
        if viewer is None:
            viewer = state["viewer"] = mujoco.viewer.launch_passive(model, data)
            state["start"] = time.perf_counter()
        if not viewer.is_running():
            return
        ahead = data.time * slowdown - (time.perf_counter() - state["start"])
        if ahead > 1 / 60:
            viewer.sync()
            time.sleep(ahead)

    try:
        return simulate_single(kind, kp, ki, plant, duration, timestep=timestep, callback=sync)
    finally:
        if state["viewer"] is not None:
            state["viewer"].close()
