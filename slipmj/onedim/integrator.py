"""Numerical solution of the 1-D model for the general case: lag, noise, disturbance.

Fixed-step classical Runge-Kutta (RK4) over all simulations at once, with the
stick-slip transitions located exactly (to round-off of the integrator) instead of
by a velocity threshold:

* a sliding body whose velocity crosses 0 inside a step is integrated to the
  crossing (root of the event function found by bisection on re-integrated partial
  steps), then sticks if ``mu_static f_n >= |m g + f_d|`` and otherwise slides off
  in the direction of ``m g + f_d``;
* a stuck body whose static friction limit ``mu_static f_n`` falls below
  ``|m g + f_d|`` (possible with lag or noise) breaks away at the located instant.

The step is aligned with the noise samples, so the noise is constant inside each
step and the right-hand side is smooth between events (apart from the MPI maximum,
whose kink is at a smooth peak).

State per simulation: slip distance x (m), velocity v (m/s), controller integral h
(m; integral of the *measured* velocity), applied force f_n (N; only with lag),
MPI peak (N) and mode (0 stuck, +1/-1 sliding down/up). With lag, f_n(0) follows
``plant.lag_start``: 0 ("zero") or the first command ("command").
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from slipmj.core.budget import FLOAT, Estimate
from slipmj.core.controllers import Controller
from slipmj.core.noise import BandLimitedWhiteNoise, sample_count
from slipmj.core.plant import NOMINAL_DURATION, Plant
from slipmj.core.results import RunResult
from slipmj.errors import InputError

#: Default integration step, s. RK4 at 1 ms matches the closed form to < 1e-6
#: relative over the paper's grid (benchmark: ``slipmj bench --only 1d``).
DEFAULT_DT = 1e-3
#: Default step of a user's (sampled) controller: its control period, s. 0.1 ms, ten
#: times finer than the MuJoCo scene's 1 ms step, so that the 1-D reference of a user's
#: law stays within 1e-4 of the law in continuous time (README).
SAMPLED_DT = 1e-4
#: Bisection iterations for an event time: 2^-40 of a step, far below round-off.
_EVENT_ITERATIONS = 40
#: A run whose force or velocity leaves this range is reported as diverged.
_RUNAWAY = 1e12


@dataclass
class _State:
    """Per-simulation state arrays, all of shape (k,) for the k simulations held."""

    x: np.ndarray
    v: np.ndarray
    h: np.ndarray
    fn: np.ndarray
    peak: np.ndarray
    mode: np.ndarray

    def take(self, idx) -> _State:
        return _State(*(a[idx] for a in self.arrays()))

    def put(self, idx, other: _State) -> None:
        for mine, theirs in zip(self.arrays(), other.arrays()):
            mine[idx] = theirs

    def arrays(self):
        return (self.x, self.v, self.h, self.fn, self.peak, self.mode)


class _Dynamics:
    """Right-hand side and event functions for a subset of simulations.

    ``sampled``: the controller is a :class:`~slipmj.core.controllers.SlipController`
    stepped once per integration step (a sampled-data loop, as in MuJoCo); its command is
    held over the step in the state's ``peak`` slot. Otherwise the built-in PI/MPI law is
    evaluated continuously.
    """

    def __init__(self, controller, plant: Plant, *, sampled: bool = False):
        self.ctrl = controller
        self.plant = plant
        self.lag = plant.tau > 0
        self.force_drive = plant.driving_force
        self.sampled = sampled

    def gains(self, idx) -> tuple[np.ndarray, np.ndarray]:
        return self.ctrl.kp[idx], self.ctrl.ki[idx]

    def commanded(self, kp, ki, s: _State, w):
        if self.sampled:  # the command of the last control step, held
            return np.maximum(s.peak, 0.0), s.peak
        raw = ki * s.h + kp * (s.v + w)
        if self.ctrl.monotonic:
            raw = np.maximum(raw, s.peak)
        return np.maximum(raw, 0.0), raw

    def applied(self, kp, ki, s: _State, w):
        """Applied normal force f_n (N) and the raw PI output (N)."""
        u, raw = self.commanded(kp, ki, s, w)
        return (s.fn if self.lag else u), u, raw

    def derivative(self, kp, ki, s: _State, w):
        p = self.plant
        f, u, _ = self.applied(kp, ki, s, w)
        sliding = s.mode != 0
        friction = p.sliding_friction(np.abs(s.v), f)  # Coulomb, Stribeck, + viscous
        dv = np.where(sliding, (self.force_drive - s.mode * friction) / p.mass, 0.0)
        dfn = (u - s.fn) / p.tau if self.lag else np.zeros_like(f)
        return s.v, dv, s.v + w, dfn

    def rk4(self, kp, ki, s: _State, w, h) -> _State:
        """One RK4 step of length h (scalar or (k,)); the MPI peak is updated after."""

        def shifted(k, c):
            return _State(
                s.x + c * k[0], s.v + c * k[1], s.h + c * k[2], s.fn + c * k[3], s.peak, s.mode
            )

        k1 = self.derivative(kp, ki, s, w)
        k2 = self.derivative(kp, ki, shifted(k1, 0.5 * h), w)
        k3 = self.derivative(kp, ki, shifted(k2, 0.5 * h), w)
        k4 = self.derivative(kp, ki, shifted(k3, h), w)
        comb = [(a + 2 * b + 2 * c + d) / 6 for a, b, c, d in zip(k1, k2, k3, k4)]
        out = shifted(comb, h)
        stuck = out.mode == 0
        out.v = np.where(stuck, 0.0, out.v)
        _, raw = self.commanded(kp, ki, out, w)
        out.peak = np.maximum(out.peak, raw)
        return out

    def mode_ended(self, kp, ki, s: _State, w):
        """True where the current mode can no longer hold, (k,) bool.

        Sliding ends when the velocity reaches 0 (or changes sign); sticking ends when
        static friction ``mu_static f_n`` drops strictly below ``|m g + f_d|``.
        """
        f, _, _ = self.applied(kp, ki, s, w)
        slips_free = self.plant.mu_static * f < abs(self.force_drive)
        return np.where(s.mode != 0, s.mode * s.v <= 0, slips_free)

    def transition(self, kp, ki, s: _State, w) -> None:
        """At an event: stick if static friction can hold the body, else slide off."""
        s.v = np.zeros_like(s.v)
        f, _, _ = self.applied(kp, ki, s, w)
        holds = self.plant.mu_static * f >= abs(self.force_drive)
        s.mode = np.where(holds, 0, np.sign(self.force_drive)).astype(s.mode.dtype)


#: Compute time of one step: a fixed cost, and a cost per simulation held (s), measured on
#: the project's shared 2-core machine (see :mod:`slipmj.core.budget`).
_SECONDS_PER_STEP = 1e-4
_SECONDS_PER_SIMULATION_STEP = 2e-7
#: Float arrays of length n alive at once in a step (state, RK4 stages, events).
_ARRAYS_PER_SIMULATION = 60


def step_size(plant: Plant, dt: float = DEFAULT_DT) -> float:
    """The step the integrator takes for ``plant`` when asked for ``dt``, s.

    At most tau / 4 (RK4 resolves the lag's own time scale only with a few steps per
    tau), and with noise a whole fraction of its sample time, so that the noise is
    constant within each step.
    """
    if plant.tau > 0:
        dt = min(dt, plant.tau / 4)
    if plant.noise_psd > 0:
        per_sample = max(1, math.ceil(plant.noise_dt / dt - 1e-9))
        dt = plant.noise_dt / per_sample
    return dt


#: dt over the loop's fastest time constant (:func:`loop_ratio`) past which the
#: integrator warns: the law evaluated continuously (RK4 with located events) and a
#: user's class stepped every dt (a sampled-data loop, one step late like MuJoCo's).
#: Measured against the closed form on a 10 x 10 grid of the paper's gains, PI and MPI,
#: v0 = 1 and 3 m/s, dt 1 ms .. 0.5 s: RK4's worst MNF/TSD error stays below 0.5 % up
#: to r = 0.3 (0.46 %), and is about 6 r^2 up to r = 1 (5.2 % at r < 1, 65 % at r < 3);
#: the sampled loop's is about 0.4 r (examples/user_pi.py, 6 x 6 grid, dt 0.3 ms ..
#: 0.1 s), like MuJoCo's (slipmj.gripper.sanity.LOOP_WARN).
RK4_WARN = 0.3  # (-)
RK4_ERROR_PER_RATIO2 = 0.06  # (-)
SAMPLED_WARN = 0.1  # (-)
SAMPLED_ERROR_PER_RATIO = 0.4  # (-)


def loop_ratio(kp, ki, plant: Plant, dt: float) -> np.ndarray:
    """dt over the loop's fastest time constant, ``(n,)`` (-): the larger of
    ``dt mu K_P / m`` (the slip's decay) and ``dt sqrt(mu K_I / m)`` (its oscillation)."""
    rate = np.maximum(
        plant.mu * np.abs(np.asarray(kp, float)) / plant.mass,
        np.sqrt(plant.mu * np.abs(np.asarray(ki, float)) / plant.mass),
    )
    return dt * np.atleast_1d(rate)


def check_step(kp, ki, plant: Plant, dt: float, *, sampled: bool) -> None:
    """Warns where the step ``dt`` (s) is too coarse for the loop (see :data:`RK4_WARN`),
    with the error to expect and the step that would do."""
    r = loop_ratio(kp, ki, plant, dt)
    limit = SAMPLED_WARN if sampled else RK4_WARN
    coarse = r > limit
    if not coarse.any():
        return
    worst = float(r.max())
    error = SAMPLED_ERROR_PER_RATIO * worst if sampled else RK4_ERROR_PER_RATIO2 * worst**2
    what = (
        "the answer may be wrong by tens of percent or more"
        if error > 0.3
        else f"expect MNF and TSD errors up to about {100 * error:.2g} %"
    )
    warnings.warn(
        f"{int(coarse.sum())} simulation(s) have a control loop too fast for the 1-D "
        f"integrator's step dt = {dt:g} s: dt mu K_P / m (or dt sqrt(mu K_I / m)) up to "
        f"{worst:.3g} (> {limit:g}); {what}; use a step (--dt, an experiment's dt) below "
        f"{dt * limit / worst:.2g} s",
        stacklevel=3,
    )


def step_count(duration: float, dt: float) -> int:
    """Steps to cover ``duration`` s: at least one, however short the run."""
    return max(1, math.ceil(duration / dt - 1e-9))


def estimate(
    n: int,
    plant: Plant = Plant(),
    duration: float = NOMINAL_DURATION,
    *,
    dt: float = DEFAULT_DT,
    record: bool = False,
    record_dt: float | None = None,
) -> Estimate:
    """Time and memory of :func:`simulate` for ``n`` gain pairs (no work is done)."""
    h = step_size(plant, dt)
    steps = step_count(duration, h)
    memory = _ARRAYS_PER_SIMULATION * FLOAT * n
    if plant.noise_psd > 0:
        memory += FLOAT * sample_count(plant.noise_dt, duration)
    if record:  # a list of per-step copies, then stacked: twice the series
        every = 1 if record_dt is None else max(1, int(round(record_dt / h)))
        memory += 2 * 3 * FLOAT * n * (steps // every + 2)
    seconds = steps * (_SECONDS_PER_STEP + _SECONDS_PER_SIMULATION_STEP * n)
    what = f"{n:,} simulation(s) x {steps:.3g} steps (1-D RK4, dt {h:g} s over {duration:g} s)"
    return Estimate(what, seconds, memory)


def simulate(
    controller: Controller | str,
    kp,
    ki,
    plant: Plant = Plant(),
    duration: float = NOMINAL_DURATION,
    *,
    dt: float = DEFAULT_DT,
    record: bool = False,
    record_dt: float | None = None,
    progress=None,
) -> RunResult:
    """Integrates the 1-D model for every gain pair.

    Args:
      controller: PI or MPI (the law evaluated continuously), or a
        :class:`~slipmj.core.controllers.Controller` of a user's class (or its name),
        stepped once every ``dt`` with the measured velocity at the step's start and its
        command held over the step (a sampled-data loop; see ``SAMPLED_DT``).
      kp, ki: gains, N s/m and N/m, scalars or ``(n,)``.
      plant: body, friction, actuator lag and sensor noise.
      duration: length of the run, s.
      dt: integration step, s; shortened to at most tau / 4 and so that it divides
        the noise sample time.
      record: also return the time series (velocity, slip, force), ``(n, nt)``.
      record_dt: spacing of the recorded samples, s (default: every step).
      progress: optional callable ``progress(fraction_done)``.
    """
    controller = Controller.of(controller)
    sampled = not controller.builtin
    law = controller.build(kp, ki)
    n = law.n
    if dt <= 0 or duration <= 0:
        raise InputError(f"dt and duration: expected values > 0 s, got {dt!r} and {duration!r}")
    dt = step_size(plant, dt)
    check_step(kp, ki, plant, dt, sampled=sampled)
    steps = step_count(duration, dt)  # the last step is shortened to end at duration
    noise = BandLimitedWhiteNoise(plant.noise_psd, plant.noise_dt, duration, plant.seed)
    dyn = _Dynamics(law, plant, sampled=sampled)

    v0 = np.full(n, float(plant.v0))
    u0 = np.maximum(law.reset(v0 + noise(0.0)), 0.0)  # the first command, at t = 0
    # With lag the applied force starts from plant.lag_start: 0, or charged with u0.
    fn0 = np.zeros(n) if dyn.lag and plant.lag_start == "zero" else u0.copy()
    state = _State(  # float arrays throughout: put() must never truncate
        x=np.zeros(n),
        v=v0.copy(),
        h=np.zeros(n),
        fn=fn0,
        peak=u0.copy() if sampled else law.peak.copy(),
        mode=np.ones(n, dtype=np.int8),
    )
    stop_time = np.full(n, np.nan)
    if plant.v0 == 0:  # starts at rest: does static friction hold it?
        dyn.transition(law.kp, law.ki, state, noise(0.0))
        stop_time[state.mode == 0] = 0.0
    mnf = dyn.applied(law.kp, law.ki, state, noise(0.0))[0].copy()
    diverged = ~np.isfinite(mnf) | (np.abs(mnf) > _RUNAWAY)

    every = 1 if record_dt is None else max(1, int(round(record_dt / dt)))
    rec_t, rec = [0.0], [(state.v.copy(), state.x.copy(), mnf.copy())] if record else None

    # Simulations that can no longer change (stuck, no noise, no lag) are set aside; a
    # user's controller may change its command while stuck, so it sees every simulation.
    can_freeze = plant.noise_psd == 0 and not dyn.lag and not sampled
    active = np.flatnonzero(~diverged)
    work = state.take(active)
    t = 0.0
    w_prev = float(noise(0.0))
    for step in range(steps):
        if len(active) == 0:
            break
        h = min(dt, duration - t)
        w = float(noise(t + 0.5 * h))
        kp_a, ki_a = dyn.gains(active)
        if w != w_prev and not sampled:  # a new sample: the PI output jumps by K_P dw now
            _, raw = dyn.commanded(kp_a, ki_a, work, w)
            work.peak = np.maximum(work.peak, raw)  # MPI holds the value right after the jump
            mnf[active] = np.fmax(mnf[active], dyn.applied(kp_a, ki_a, work, w)[0])
            w_prev = w
        work, events_at = _advance(dyn, kp_a, ki_a, work, w, h, t)
        for local, t_event, new_mode in events_at:
            gi = active[local]
            stop_time[gi] = np.where(new_mode == 0, t_event, np.nan)
        t = t + h
        f, _, _ = dyn.applied(kp_a, ki_a, work, w)
        bad = ~np.isfinite(f) | ~np.isfinite(work.v) | (np.abs(f) > _RUNAWAY)
        if bad.any():
            diverged[active[bad]] = True
            f = np.where(bad, np.nan, f)
        mnf[active] = np.fmax(mnf[active], f)
        if sampled and step < steps - 1:  # the next control step, on every simulation
            state.put(active, work)
            u = law.step(state.v + float(noise(t)), h)
            work.peak = u[active]
            mnf[active] = np.fmax(mnf[active], dyn.applied(kp_a, ki_a, work, w)[0])
        if record and ((step + 1) % every == 0 or step == steps - 1):
            state.put(active, work)
            f_all = mnf * np.nan
            f_all[active] = f
            if len(active) < n:
                frozen = np.setdiff1d(np.arange(n), active)
                f_all[frozen] = dyn.applied(*dyn.gains(frozen), state.take(frozen), w)[0]
            assert rec is not None  # recorded from the start when ``record``
            rec_t.append(t)
            rec.append((state.v.copy(), state.x.copy(), f_all))
        drop = bad | ((work.mode == 0) if can_freeze else np.zeros(len(active), bool))
        if drop.any():
            state.put(active, work)
            keep = ~drop
            active, work = active[keep], work.take(keep)
        if progress is not None and step % 100 == 0:
            progress((step + 1) / steps)
    state.put(active, work)
    if progress is not None:
        progress(1.0)

    stop_time[state.mode != 0] = np.nan
    tsd = np.where(diverged, np.nan, state.x)
    mnf = np.where(diverged, np.nan, mnf)
    stopped = np.isfinite(stop_time)
    finite = (stopped | (law.ki > 0)) & ~diverged
    # Any: unpacked into RunResult's keyword arguments, which mypy cannot match by key.
    series: dict[str, Any] = {}
    if record:
        assert rec is not None  # recorded from the start when ``record``
        if len(rec_t) < steps + 1 and len(active) == 0:  # all frozen early: hold the last values
            end_t = np.arange(len(rec_t), steps // every + 1) * dt * every
            rec_t.extend(np.minimum(end_t, duration))
            rec.extend([rec[-1]] * len(end_t))
        series = {
            "t": np.asarray(rec_t),
            "velocity": np.stack([r[0] for r in rec], axis=1),
            "slip": np.stack([r[1] for r in rec], axis=1),
            "normal_force": np.stack([r[2] for r in rec], axis=1),
        }
    return RunResult(
        controller=controller,
        kp=law.kp,
        ki=law.ki,
        mnf=mnf,
        tsd=tsd,
        stop_time=stop_time,
        finite_slip=finite,
        diverged=diverged,
        method=f"rk4 dt={dt:g}s" + (" sampled" if sampled else ""),
        duration=float(duration),
        **series,
    )


def _advance(dyn: _Dynamics, kp, ki, s: _State, w: float, h: float, t0: float):
    """Advances all held simulations by h seconds, resolving every event on the way.

    Returns the new state and a list of (local indices, event times, new modes).
    """
    remaining = np.full(s.x.shape, h)
    elapsed = np.zeros(s.x.shape)
    events = []
    todo = np.arange(s.x.shape[0])
    out = s
    for _ in range(8):  # more than a few events inside one step would be pathological
        sub = out.take(todo)
        kp_s, ki_s = kp[todo], ki[todo]
        h_s = remaining[todo]
        trial = dyn.rk4(kp_s, ki_s, sub, w, h_s)
        hit = dyn.mode_ended(kp_s, ki_s, trial, w)
        hit &= ~((sub.mode != 0) & (sub.v == 0) & (trial.mode * trial.v >= 0))  # sliding off rest
        ok = ~hit
        out.put(todo[ok], trial.take(ok))
        if not hit.any():
            break
        idx = todo[hit]
        base = sub.take(hit)
        kp_e, ki_e, h_e = kp_s[hit], ki_s[hit], h_s[hit]
        lo, hi = np.zeros(len(idx)), np.ones(len(idx))
        for _ in range(_EVENT_ITERATIONS):
            mid = 0.5 * (lo + hi)
            before = ~dyn.mode_ended(kp_e, ki_e, dyn.rk4(kp_e, ki_e, base, w, mid * h_e), w)
            lo = np.where(before, mid, lo)
            hi = np.where(before, hi, mid)
        at_event = dyn.rk4(kp_e, ki_e, base, w, hi * h_e)
        dyn.transition(kp_e, ki_e, at_event, w)
        out.put(idx, at_event)
        elapsed[idx] += hi * h_e
        remaining[idx] = h_e * (1 - hi)
        events.append((idx, t0 + elapsed[idx], at_event.mode.copy()))
        todo = idx[remaining[idx] > 1e-15 * h]
        if len(todo) == 0:
            break
    return out, events
