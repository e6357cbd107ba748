"""What a figure's caption says about the run it shows, read from the run's own config.

A caption must let a reader tell two runs apart whose figures would otherwise look
alike: Fig. 11 with the actuator lag starting from zero force and with it charged with
the first command gives fronts that differ by a factor of three, under the same title.
So every setting that changes a figure's numbers is stated here from the experiment
(and, where given, the results that were computed), never as a fixed phrase:

* the model and how it was solved (the 1-D solver or its step; the MuJoCo scene,
  contact mode and timestep);
* the plant: mass, friction coefficients and law, initial velocity, disturbance, with
  the values of the varied field listed in the figure's order;
* the actuator (ideal, or the lag and where it starts);
* the sensor noise: what the paper gives (band-limited Gaussian white noise of zero mean
  and a PSD) and what slipmj chose beyond it (the hold time and the seed);
* the length of a run.

Text is matplotlib mathtext; :func:`plain` turns it into plain text for HTML.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from slipmj.core.plant import DEFAULT_NOISE_DT, Plant
from slipmj.figures.view import RunView

#: How a 1-D result's ``method`` is described: no exact solver has a time step.
_SOLVERS = {
    "closed-form": "the piecewise closed form (exact, no time step)",
    "piecewise-exact": "the piecewise-exact solver (exact, event-driven, no time step)",
}


def _num(v: float | str) -> str:
    return v if isinstance(v, str) else f"{v:g}"


def _values(plants: Sequence[Plant], name: str) -> list:
    """The distinct values of plant field ``name``, in the cases' order."""
    return list(dict.fromkeys(getattr(p, name) for p in plants))


def _state(plants: Sequence[Plant], name: str, symbol: str, unit: str = "") -> str:
    """``m = 1 kg``, or ``m = 0.8, 1, 1.2 kg`` when the cases vary it."""
    vals = _values(plants, name)
    unit = f" {unit}" if unit else ""
    return f"{symbol} = {', '.join(_num(v) for v in vals)}{unit}"


def solver(run: RunView, groups: Sequence = (), cases: Sequence = ()) -> str:
    """Which model ran and how it was stepped, e.g. "1-D model solved by ...";
    ``cases``: the run's (default: those of ``groups``), whose own gripper settings (a
    rung's) win over the experiment's."""
    if run.backend == "1d":
        # which cases each solver ran, so a reader knows which front is exact
        by_method: dict[str, list[str]] = {}
        for g in groups:
            by_method.setdefault(g.result.method, [])
            label = g.label or "nominal"
            if label not in by_method[g.result.method]:
                by_method[g.result.method].append(label)
        if not by_method:
            by_method = {run.method: []}
        said = []
        for m, cases in by_method.items():
            if m.startswith("search:") and m.count(":") >= 2:  # "search:SAMPLER:METHOD":
                m = m.split(":", 2)[2]  # the search itself is the caption's gains' text
            if m in _SOLVERS:
                text = _SOLVERS[m]
            elif m.startswith("rk4"):  # "rk4 dt=0.0001s [sampled]"
                step = m.split("dt=", 1)[1].split("s", 1)[0] if "dt=" in m else "?"
                text = f"the RK4 integrator with step {step} s (exact events)"
            else:
                text = f"method {m}"
            said.append(text + (f" ({', '.join(cases)})" if len(by_method) > 1 else ""))
        return "Solved by " + " and ".join(said) + "."
    cases = list(cases) or list({g.case.index: g.case for g in groups}.values())
    if any(c.settings is not None for c in cases):  # each rung its own scene and solver
        by_text: dict[str, list[str]] = {}  # rungs with the same scene and solver share a line
        for c in cases:
            s = c.settings or run.gripper
            text = _mujoco_solver(
                getattr(s, "scene", None) or run.scene or "bar",
                getattr(s, "contact", "noslip"),
                getattr(s, "timestep", None) or run.dt,
                [g for g in groups if g.case.index == c.index],
            )
            by_text.setdefault(text, []).append(c.label)
        return (
            "MuJoCo, per rung: "
            + "; ".join(f"{', '.join(n)}: {s}" for s, n in by_text.items())
            + "."
        )
    settings = run.gripper
    scene = run.scene or "bar (the default)"
    contact = settings.contact if settings is not None else "noslip"
    timestep = run.dt or (settings.timestep if settings is not None else None)
    return f"MuJoCo {_mujoco_solver(scene, contact, timestep, groups)}."


def _mujoco_solver(scene: str, contact: str, timestep: float | None, groups: Sequence) -> str:
    """``scene S, contact mode C, timestep H s``: the step the runs of ``groups`` used
    (MuJoCo results record it), else the one asked for, else the scene's."""
    used = sorted({float(np.ravel(g.result.extras["timestep"])[0]) for g in groups
                   if "timestep" in g.result.extras})  # fmt: skip
    if used:
        step_text = f"timestep {', '.join(f'{h:g}' for h in used)} s"
        if timestep is None:
            step_text += " (the scene's)"
    elif timestep is None:
        step_text = "the scene's timestep"
    else:
        step_text = f"timestep {timestep:g} s"
    return f"scene {scene}, contact mode {contact}, {step_text}"


def plant(plants: Sequence[Plant]) -> str:
    """Body and friction, with the varied values in the cases' order."""
    parts = [
        _state(plants, "mass", "$m$", "kg"),
        _state(plants, "mu", r"$\mu$"),
        _state(plants, "mu_static", r"$\mu_{st}$"),
        _state(plants, "v0", "$v_0$", "m/s"),
    ]
    if any(p.disturbance != 0 for p in plants):
        parts.append(_state(plants, "disturbance", "$f_d$", "N"))
    laws = _values(plants, "friction")
    law = " / ".join(
        "Coulomb friction (the paper's)"
        if w == "coulomb"
        else "Stribeck friction ("
        + _state([p for p in plants if p.friction == w], "v_stribeck", "$v_s$", "m/s")
        + ")"
        for w in laws
    )
    if any(p.viscous > 0 for p in plants):
        law += ", viscous " + _state(plants, "viscous", r"$\sigma_2$", "N s/m")
    return "Plant: " + ", ".join(parts) + "; " + law + "."


def actuator(plants: Sequence[Plant]) -> str:
    """Ideal, or the lag's time constants and where it starts (this decides Fig. 11)."""
    if all(p.tau == 0 for p in plants):
        return r"Ideal actuator ($T_{act}$ = 0, $f_n = u$)."
    start = plants[0].lag_start  # one per experiment: vary cannot change it
    where = (
        "starting from zero force ($f_n(0) = 0$, lag_start: zero): the body first falls "
        "while the force builds up"
        if start == "zero"
        else "starting charged with the first command ($f_n(0) = u(0) = K_P v_0$, "
        "lag_start: command): the lag only filters later changes"
    )
    return f"Actuator lag {_state(plants, 'tau', '$T_{act}$', 's')}, {where}."


def noise(plants: Sequence[Plant]) -> str:
    """What the paper says of the noise, and what slipmj chose beyond it."""
    if all(p.noise_psd == 0 for p in plants):
        return "No sensor noise."
    noisy = [p for p in plants if p.noise_psd > 0]
    holds = _values(noisy, "noise_dt")
    seeds = _values(noisy, "seed")
    hold_note = (
        f"slipmj's default {DEFAULT_NOISE_DT:g} s"
        if holds == [DEFAULT_NOISE_DT]
        else "slipmj's choice, one per noisy front in the legend's order"
    )
    return (
        "Sensor noise: the paper gives band-limited Gaussian white noise of zero mean and "
        f"a PSD (here {_state(plants, 'noise_psd', 'PSD', '(m/s)$^2$/Hz')}), no sample time "
        "and no seed. slipmj holds each sample for "
        f"{_state(noisy, 'noise_dt', '$T_s$', 's')} ({hold_note}; sample std "
        "$\\sqrt{PSD/T_s}$) and draws it with "
        f"{'seed' if len(seeds) == 1 else 'seeds'} {', '.join(str(s) for s in seeds)}: "
        "one realisation per front, shared by all its gain pairs."
    )


def headline(plant: Plant) -> str:
    """The plant in a title's few words: what differs from the paper's nominal run is
    said, lag and noise always when present (``simulate --plot``'s title)."""
    parts = [f"v0 = {plant.v0:g} m/s", f"m = {plant.mass:g} kg", f"mu = {plant.mu:g}"]
    if plant.friction != "coulomb":
        parts.append(f"{plant.friction} friction (v_s = {plant.v_stribeck:g} m/s)")
    if plant.viscous:
        parts.append(f"viscous {plant.viscous:g} N s/m")
    if plant.disturbance:
        parts.append(f"f_d = {plant.disturbance:g} N")
    start = "zero force" if plant.lag_start == "zero" else "the first command"
    parts.append(f"lag T_act = {plant.tau:g} s from {start}" if plant.tau > 0 else "no lag")
    parts.append(
        f"noise PSD {plant.noise_psd:g} held {plant.noise_dt:g} s, seed {plant.seed}"
        if plant.noise_psd > 0
        else "no noise"
    )
    return ", ".join(parts)


def settings(
    run: RunView, plants: Sequence[Plant], groups: Sequence = (), cases: Sequence = ()
) -> str:
    """Every setting that changes this run's numbers (module doc), as caption text;
    ``plants``: the run's (one per case); ``cases``: as :func:`solver` takes them."""
    return " ".join(
        [
            solver(run, groups, cases),
            plant(plants),
            actuator(plants),
            noise(plants),
            f"Each run lasts {run.duration:g} s.",
        ]
    )


def plain(text: str) -> str:
    """Caption mathtext as plain text: ``$\\mu_{st}f_n$`` -> ``mu_st f_n``."""
    greek = {
        r"\mu": "mu",
        r"\sigma": "sigma",
        r"\delta": "delta",
        r"\tau": "tau",
        r"\geq": ">=",
        r"\leq": "<=",
        r"\cap": "∩",
        r"\cup": "∪",
        r"\infty": "inf",
    }
    out = text
    for k, v in greek.items():
        out = out.replace(k, v)
    out = re.sub(r"\\sqrt\{([^{}]*)\}", r"sqrt(\1)", out)
    out = re.sub(r"\\[a-zA-Z]+", "", out)  # \, \geq ... : spacing and the rest
    out = out.replace(r"\,", " ").replace("$", "").replace("{", "").replace("}", "")
    out = out.replace("^2", "²")
    return re.sub(r"[ \t]+", " ", out)


def letters(titles: Iterable[str]) -> list[str]:
    """The panel tags (``a``, ``b2``) of ``titles`` that start with one, in order."""
    return [m.group(1) for t in titles if (m := re.match(r"^([a-z]\d*)\) ", t))]


# -- a claim of the paper that the figure does not bear out --------------------------


@dataclass(frozen=True)
class PIFloor:
    """Where a PI front ends: TSD cannot fall below ``floor`` (m) on this grid, and the
    front reaches it (within :data:`FLOOR_TOLERANCE`) from MNF ``mnf`` (N) on."""

    controller: str
    label: str
    floor: float  # (m)
    ki_max: float  # (N/m)
    mnf: float  # (N); NaN if the front never gets that close
    tsd_min: float  # (m), the front's least TSD


#: A front point "is at" the floor when its TSD is within this fraction of it.
FLOOR_TOLERANCE = 1e-3  # (-)


def pi_floors(groups: Sequence) -> list[PIFloor]:
    """The TSD floor of every PI group whose plant makes it exact (module doc of
    :func:`pi_floor_text`): Coulomb friction, no lag, no noise."""
    out = []
    for g in groups:
        p = g.case.plant
        if g.controller.name != "pi" or not (p.is_coulomb and p.tau == 0 and p.noise_psd == 0):
            continue
        ki_max = float(np.max(g.result.ki))
        if not (ki_max > 0 and p.driving_force > 0 and g.front.size):
            continue
        floor = p.driving_force / (p.mu * ki_max)
        tsd, mnf = g.result.tsd[g.front], g.result.mnf[g.front]
        near = np.abs(tsd - floor) <= FLOOR_TOLERANCE * floor
        out.append(
            PIFloor(
                g.controller.label,
                g.label,
                floor,
                ki_max,
                float(mnf[near].min()) if near.any() else float("nan"),
                float(tsd.min()),
            )
        )
    return out


def pi_floor_text(floors: Sequence[PIFloor]) -> str:
    """Why the PI front ends short of TSD = 0, which the paper's text says it approaches.

    While the body slides, ``m v' = m g - mu f_n`` with PI's ``f_n = K_P v + K_I delta``.
    If ``v`` fell to 0 at a slip ``delta < m g / (mu K_I)``, then ``f_n = K_I delta`` there
    and ``v' = g - mu K_I delta / m > 0``: ``v`` would be rising, not reaching 0. So the
    slip of every PI run reaches at least ``m g / (mu K_I)`` (approaching it when ``v``
    decays without a stop), whatever ``K_P``: on a grid with ``K_I <= K_I,max`` the front
    cannot go below ``m g / (mu K_I,max)``, and past the MNF where it gets there a larger
    ``K_P`` only adds force. (With ``f_d``, ``m g`` reads ``m g + f_d``.)
    """
    if not floors:
        return ""
    said = []
    for f in floors:
        who = f.controller + (f" ({f.label})" if f.label else "")
        at = f" from MNF = {f.mnf:.3g} N on" if np.isfinite(f.mnf) else ""
        said.append(
            f"the {who} front ends at TSD = $m g/(\\mu K_{{I,max}})$ = {1000 * f.floor:.2f} mm"
            f"{at} ($K_{{I,max}}$ = {f.ki_max:g} N/m)"
        )
    return (
        "The paper says PI's TSD approaches zero as MNF grows; on this grid "
        + "; ".join(said)
        + r". Reason: a sliding PI run has $f_n = K_P v + K_I \delta$, so $v$ cannot reach "
        r"0 before $\mu K_I \delta = m g$ (it would still be accelerating): "
        r"TSD $\geq m g/(\mu K_I)$ whatever $K_P$, and a larger $K_P$ only adds force. "
        "TSD tends to zero only as $K_I$ grows without bound."
    )
