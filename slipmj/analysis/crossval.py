"""Cross-validation of the MuJoCo gripper against the 1-D Coulomb model.

For a grid of gains, runs both models through :func:`slipmj.simulation.simulate` (MuJoCo
with one plant per simulation, so several plants share a batch; the 1-D model by its
exact closed form where it applies, the piecewise-exact solver with lag or noise) on the
same plants and compares MNF and TSD:

    rel = MuJoCo / 1-D - 1        (signed relative difference)

TSD is the trapezoid rule of MuJoCo's slip-velocity samples (what MuJoCo runs report,
:mod:`slipmj.gripper.loop`); ``tsd_euler``, MuJoCo's own slip (Euler, short by about
v0 dt / 2), is compared too. Stops: whether
both models say the body stopped within the run, and how far apart the stop times are.

:data:`PAPER_VARIATIONS` are the plants of the paper's robustness study (Figs. 10-14);
``slipmj crossval`` prints the table for all of them, and for several finger masses
(:func:`finger_mass_study`) with either contact solver.
"""

from __future__ import annotations

import numpy as np

from slipmj import simulation
from slipmj.core import budget
from slipmj.core.budget import Estimate
from slipmj.core.controllers import Controller, builtin
from slipmj.core.grids import gain_grid
from slipmj.core.plant import NOMINAL_DURATION, Plant
from slipmj.gripper.settings import GripperSettings

_METRICS = ("mnf", "tsd", "tsd_euler")

#: The test grid: the paper's corners plus the two checked gain pairs of FACTS.md.
DEFAULT_KP = (10.0, 20.0, 55.0, 100.0)  # (N s/m)
DEFAULT_KI = (10.0, 30.0, 140.0, 500.0)  # (N/m)

_NOMINAL = Plant()
#: label -> plant: the nominal plant and each variation of the paper (Figs. 10-14).
PAPER_VARIATIONS = {
    "nominal": _NOMINAL,
    "v0 = 2 m/s": _NOMINAL.replace(v0=2.0),
    "v0 = 3 m/s": _NOMINAL.replace(v0=3.0),
    "T_act = 0.05 s": _NOMINAL.replace(tau=0.05),
    "T_act = 0.1 s": _NOMINAL.replace(tau=0.1),
    "m = 0.8 kg": _NOMINAL.replace(mass=0.8),
    "m = 1.2 kg": _NOMINAL.replace(mass=1.2),
    "friction -20 %": _NOMINAL.scaled_friction(0.8),
    "friction +20 %": _NOMINAL.scaled_friction(1.2),
    "noise PSD 1e-5": _NOMINAL.replace(noise_psd=1e-5),
    "noise PSD 1e-4": _NOMINAL.replace(noise_psd=1e-4),
}


def crossval(
    controller: Controller | str,
    kp_grid,
    ki_grid,
    plant: Plant = Plant(),
    duration: float = NOMINAL_DURATION,
    *,
    timestep: float | None = None,
    nthread: int | None = None,
    settings=None,
) -> dict:
    """Relative differences of MNF and TSD, MuJoCo vs the 1-D model, on a gain grid.

    Args:
      controller: PI or MPI (:mod:`slipmj.core.controllers`), or "pi", "mpi".
      kp_grid: K_P values, N s/m, ``(a,)``; ki_grid: K_I values, N/m, ``(b,)``. Every
        pair of the ``a x b`` grid is simulated.
      plant: the plant of both models.
      duration, timestep, nthread, settings: passed to MuJoCo's
        :func:`slipmj.simulation.simulate` as ``duration``, ``dt``, ``nthread`` and
        ``gripper`` (a :class:`~slipmj.gripper.settings.GripperSettings`, finger mass and
        contact solver).

    Returns:
      A dict: ``controller`` (its name), ``reference`` (the 1-D method), ``kp``,
      ``ki`` (the pairs, ``(n,)``), for m in (mnf, tsd, tsd_euler): ``m_mujoco``,
      ``m_exact`` (the 1-D value; the 1-D TSD for both TSDs), ``rel_m`` (``(n,)``), ``median_m`` and
      ``worst_m`` (of |rel|), ``worst_m_at`` ((kp, ki) of the worst); stops:
      ``stop_time_mujoco``, ``stop_time_exact``, ``stops_agree`` (how many pairs have
      the same stop / no-stop answer), ``stop_error_max``, ``stop_error_median`` (s, over
      the pairs where both stop; NaN if none); ``contact_force_rms_dev`` (``(n,)``, how
      much MuJoCo's contact force chatters, see :mod:`slipmj.gripper.loop`);
      ``pad_force_rel`` (``(n,)``: the pads' measured peak normal force, their contact
      sensors' ``mnf_contact``, relative to the MNF reported, minus 1), ``worst_pad_force``
      (of its |value|) and ``worst_pad_force_at``; ``dropped``, ``diverged``, ``timestep``,
      ``duration``, ``finger_mass``, ``contact``.
    """
    return crossval_variants(
        controller,
        kp_grid,
        ki_grid,
        {"": plant},
        duration,
        timestep=timestep,
        nthread=nthread,
        settings=settings,
    )[""]


def _batches(plants: dict) -> list[list[str]]:
    """Labels of the plants that can share one MuJoCo batch (same gravity and noise)."""
    batches: dict[tuple, list[str]] = {}
    for label, p in plants.items():
        batches.setdefault((p.gravity, p.noise_psd, p.noise_dt, p.seed), []).append(label)
    return list(batches.values())


def estimate(
    kp_grid, ki_grid, plants: dict, duration=NOMINAL_DURATION, *, timestep=None, settings=None
) -> Estimate:
    """Time and memory of :func:`crossval_variants` (both models), without running it
    (``settings``: the gripper's, whose scene's own step counts)."""
    n = len(kp_grid) * len(ki_grid)
    est = Estimate("")
    for group in _batches(plants):
        tiled = [plants[label] for label in group for _ in range(n)]
        one = simulation.estimate(
            "mujoco", len(tiled), tiled, duration, dt=timestep, gripper=settings
        )
        est = est.then(one, est.what or one.what)
    for plant in plants.values():
        est = est.then(simulation.estimate("1d", n, plant, duration, ki=np.asarray(ki_grid)))
    what = (
        f"cross-validation of {len(kp_grid)} x {len(ki_grid)} gain pairs x "
        f"{len(plants)} plant(s), in batches of {est.what},"
    )
    return Estimate(what, est.seconds, est.memory_bytes)


def crossval_variants(
    controller,
    kp_grid,
    ki_grid,
    plants: dict,
    duration=NOMINAL_DURATION,
    *,
    timestep=None,
    nthread=None,
    progress=None,
    force=False,
    settings=None,
) -> dict:
    """:func:`crossval` for several plants, ``{label: Plant}`` -> ``{label: result}``.

    Plants that share their noise settings run in one MuJoCo batch. ``force``: run even
    past the limits of :mod:`slipmj.core.budget` (:func:`estimate`).
    """
    budget.check(
        estimate(kp_grid, ki_grid, plants, duration, timestep=timestep, settings=settings),
        force=force,
    )
    controller = builtin(controller)
    kp, ki = gain_grid(kp_grid, ki_grid)
    n = kp.size
    labels = list(plants)
    batches = _batches(plants)
    sims = {}
    for group in batches:
        tiled = [plants[label] for label in group for _ in range(n)]
        result = simulation.simulate(
            "mujoco",
            controller,
            np.tile(kp, len(group)),
            np.tile(ki, len(group)),
            tiled,
            duration,
            dt=timestep,
            nthread=nthread,
            gripper=settings,
            force=True,
        )
        for j, label in enumerate(group):
            sims[label] = result.take(slice(j * n, (j + 1) * n))
        if progress is not None:
            progress(len(sims) / len(labels))
    out = {}
    for label in labels:
        plant, sim = plants[label], sims[label]
        ref = simulation.simulate("1d", controller, kp, ki, plant, duration, force=True)
        row = {
            "controller": controller.name,
            "reference": ref.method,
            "kp": kp,
            "ki": ki,
            "duration": float(duration),
            **{k: sim.extras[k] for k in ("timestep", "finger_mass", "contact")},
        }
        measured = {"mnf": sim.mnf, "tsd": sim.tsd, "tsd_euler": sim.extras["tsd_euler"]}
        for m in _METRICS:
            a, b = measured[m], getattr(ref, "tsd" if m == "tsd_euler" else m)
            rel = a / b - 1.0
            worst = int(np.nanargmax(np.abs(rel)))
            row.update(
                {
                    f"{m}_mujoco": a,
                    f"{m}_exact": b,
                    f"rel_{m}": rel,
                    f"median_{m}": float(np.nanmedian(np.abs(rel))),
                    f"worst_{m}": float(np.abs(rel[worst])),
                    f"worst_{m}_at": (float(kp[worst]), float(ki[worst])),
                }
            )
        row.update(_stops(sim.stop_time, ref.stop_time))
        # what the pads' contact sensors measured against the MNF reported (the force map's)
        pads = sim.extras["mnf_contact"] / sim.mnf - 1.0
        worst = int(np.nanargmax(np.abs(pads))) if np.isfinite(pads).any() else 0
        row.update(
            pad_force_rel=pads,
            worst_pad_force=float(np.abs(pads[worst])),
            worst_pad_force_at=(float(kp[worst]), float(ki[worst])),
            contact_force_rms_dev=sim.extras["contact_force_rms_dev"],
            dropped=sim.extras["dropped"],
            diverged=sim.diverged,
        )
        out[label] = row
    return out


def _stops(mujoco_stop, exact_stop) -> dict:
    """Stop / no-stop agreement and the stop-time error (s) where both stop."""
    both = np.isfinite(mujoco_stop) & np.isfinite(exact_stop)
    error = np.abs(mujoco_stop - exact_stop)[both]
    return {
        "stop_time_mujoco": mujoco_stop,
        "stop_time_exact": exact_stop,
        "stops_agree": int(np.sum(np.isfinite(mujoco_stop) == np.isfinite(exact_stop))),
        "stops_both": int(both.sum()),
        "stop_error_max": float(error.max()) if error.size else float("nan"),
        "stop_error_median": float(np.median(error)) if error.size else float("nan"),
    }


def finger_mass_study(
    controller,
    kp_grid,
    ki_grid,
    finger_masses,
    *,
    contact="noslip",
    plant: Plant = Plant(),
    duration=NOMINAL_DURATION,
    timestep=None,
    nthread=None,
    force=False,
) -> dict:
    """:func:`crossval` at the plant for each finger mass (kg), one contact solver:
    ``{"finger 0.1 g": result, ...}``. With ``contact="coupled"`` it shows how far
    MuJoCo's standard contact friction departs from Coulomb's as the finger grows."""
    out = {}
    for mass in finger_masses:
        settings = GripperSettings(finger_mass=mass, contact=contact, timestep=timestep)
        result = crossval_variants(
            controller,
            kp_grid,
            ki_grid,
            {"": plant},
            duration,
            timestep=timestep,
            nthread=nthread,
            force=force,
            settings=settings,
        )[""]
        out[finger_label(mass)] = result
    return out


def finger_label(mass: float) -> str:
    """``finger 0.1 g`` for 1e-4 kg."""
    return f"finger {mass * 1e3:g} g"


def _pct(x) -> float | None:
    return round(100 * float(x), 4) if np.isfinite(x) else None


def _ms(x) -> float | None:
    return round(1e3 * float(x), 3) if np.isfinite(x) else None


def summary_rows(results: dict) -> list[dict]:
    """One flat, JSON-ready row per variation of ``{label: crossval result}``: median and
    worst |rel| (%) of MNF, TSD and MuJoCo's Euler slip, where the worst are, the stops'
    agreement and time error (ms), the pads' measured peak force against the MNF reported
    (worst |rel|, %) and the contact force's chatter."""
    rows = []
    for label, r in results.items():
        row = {
            "variation": label or "nominal",
            "controller": r["controller"],
            "contact": r["contact"],
            "finger_mass_g": round(1e3 * r["finger_mass"], 6),
            "n": int(len(r["kp"])),
            "reference": r["reference"],
        }
        for m in _METRICS:
            kp, ki = r[f"worst_{m}_at"]
            row.update(
                {
                    f"{m}_median_pct": _pct(r[f"median_{m}"]),
                    f"{m}_worst_pct": _pct(r[f"worst_{m}"]),
                    f"{m}_worst_at": [kp, ki],
                }
            )
        row.update(
            {
                "stops_agree": r["stops_agree"],
                "stops_both": r["stops_both"],
                "stop_error_max_ms": _ms(r["stop_error_max"]),
                "stop_error_median_ms": _ms(r["stop_error_median"]),
                "pad_force_worst_pct": _pct(r["worst_pad_force"]),
                "pad_force_worst_at": list(r["worst_pad_force_at"]),
                "contact_force_rms_dev_median": float(np.median(r["contact_force_rms_dev"])),
                "dropped": int(np.sum(r["dropped"])),
                "diverged": int(np.sum(r["diverged"])),
            }
        )
        rows.append(row)
    return rows


def format_table(results) -> str:
    """A plain-text table of one or several :func:`crossval` results (or a dict of them):
    one line per variation, |rel| in %, stops as agreeing / all and the largest stop-time
    error, the worst |rel| of the pads' measured peak force against the MNF reported (%),
    the median rms chatter of the contact force relative to the applied force."""
    if isinstance(results, dict) and "controller" in results:
        results = {"": results}
    elif not isinstance(results, dict):
        results = (
            {"": results[0]} if len(results) == 1 else {f"#{i}": r for i, r in enumerate(results)}
        )
    rows = summary_rows(results)
    width = max([16] + [len(r["variation"]) for r in rows])
    # a user's controller is named by its file path: the column is as wide as its name
    cw = max([len("controller")] + [len(r["controller"]) for r in rows])
    head = (
        f"{'variation':<{width}} {'controller':<{cw}} {'n':>3}  {'MNF med / worst %':>17}  "
        f"{'TSD med / worst %':>17} {'(at K_P, K_I)':>13}  {'Euler slip %':>15}  "
        f"{'stops':>5} {'err ms':>6}  {'pads %':>6}  {'chatter':>7}  1-D reference"
    )
    lines = [head, "-" * len(head)]

    def pair(row, m):
        return f"{row[f'{m}_median_pct']:.3f} / {row[f'{m}_worst_pct']:.3f}"

    for r in rows:
        at = "({:g}, {:g})".format(*r["tsd_worst_at"])
        err = "-" if r["stop_error_max_ms"] is None else f"{r['stop_error_max_ms']:.2f}"
        pads = "-" if r["pad_force_worst_pct"] is None else f"{r['pad_force_worst_pct']:.3f}"
        flags = "".join(f"  {r[k]} {k}" for k in ("dropped", "diverged") if r[k])
        lines.append(
            f"{r['variation']:<{width}} {r['controller']:<{cw}} {r['n']:>3}  "
            f"{pair(r, 'mnf'):>17}  {pair(r, 'tsd'):>17} {at:>13}  "
            f"{pair(r, 'tsd_euler'):>15}  {r['stops_agree']:>2}/{r['n']:<2} {err:>6}  {pads:>6}  "
            f"{r['contact_force_rms_dev_median']:>7.2g}  {r['reference']}{flags}"
        )
    return "\n".join(lines)
