"""Cross-validation of the MuJoCo gripper against the 1-D Coulomb model.

For a grid of gains, runs :func:`slipmj.gripper.simulate.simulate_variants` and the 1-D
model (:func:`slipmj.simulation.simulate`: the exact closed form where it applies, the
event-exact integrator with lag or noise) on the same plants and compares MNF and TSD:

    rel = MuJoCo / 1-D - 1        (signed relative difference)

:data:`PAPER_VARIATIONS` are the plants of the paper's robustness study (Figs. 10-14);
``slipmj crossval`` prints the table for all of them.
"""

from __future__ import annotations

import numpy as np

from slipmj import simulation
from slipmj.core import budget
from slipmj.core.budget import Estimate
from slipmj.core.controllers import ControllerKind
from slipmj.core.grids import gain_grid
from slipmj.core.plant import NOMINAL_DURATION, Plant

_METRICS = ("mnf", "tsd")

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
    kind: ControllerKind | str,
    kp_grid,
    ki_grid,
    plant: Plant = Plant(),
    duration: float = NOMINAL_DURATION,
    *,
    timestep: float | None = None,
    nthread: int | None = None,
) -> dict:
    """Relative differences of MNF and TSD, MuJoCo vs the 1-D model, on a gain grid.

    Args:
      kind: "pi" or "mpi".
      kp_grid: K_P values, N s/m, ``(a,)``; ki_grid: K_I values, N/m, ``(b,)``. Every
        pair of the ``a x b`` grid is simulated.
      plant: the plant of both models.
      duration, timestep, nthread: passed to :func:`slipmj.gripper.simulate.simulate`.

    Returns:
      A dict: ``kind``, ``reference`` (the 1-D method), ``kp``, ``ki`` (the pairs,
      ``(n,)``), for m in (mnf, tsd): ``m_mujoco``, ``m_exact`` (the 1-D value),
      ``rel_m`` (``(n,)``), ``median_m`` and ``worst_m`` (of |rel|), ``worst_m_at``
      ((kp, ki) of the worst); and ``stop_time_mujoco``, ``stop_time_exact``,
      ``dropped``, ``diverged``, ``timestep``, ``duration``.
    """
    return crossval_variants(kind, kp_grid, ki_grid, {"": plant}, duration,
                             timestep=timestep, nthread=nthread)[""]


def _batches(plants: dict) -> list[list[str]]:
    """Labels of the plants that can share one MuJoCo batch (same gravity and noise)."""
    batches: dict[tuple, list[str]] = {}
    for label, p in plants.items():
        batches.setdefault((p.gravity, p.noise_psd, p.noise_dt, p.seed), []).append(label)
    return list(batches.values())


def estimate(kp_grid, ki_grid, plants: dict, duration=NOMINAL_DURATION, *,
             timestep=None) -> Estimate:
    """Time and memory of :func:`crossval_variants` (both models), without running it."""
    n = len(kp_grid) * len(ki_grid)
    est = Estimate("")
    for group in _batches(plants):
        one = simulation.estimate("mujoco", n * len(group), plants[group[0]], duration,
                                  dt=timestep)
        est = est.then(one, est.what or one.what)
    for plant in plants.values():
        est = est.then(simulation.estimate("1d", n, plant, duration, ki=np.asarray(ki_grid)))
    what = (f"cross-validation of {len(kp_grid)} x {len(ki_grid)} gain pairs x "
            f"{len(plants)} plant(s), in batches of {est.what},")
    return Estimate(what, est.seconds, est.memory_bytes)


def crossval_variants(kind, kp_grid, ki_grid, plants: dict, duration=NOMINAL_DURATION, *,
                      timestep=None, nthread=None, progress=None, force=False) -> dict:
    """:func:`crossval` for several plants, ``{label: Plant}`` -> ``{label: result}``.

    Plants that share their noise settings run in one MuJoCo batch. ``force``: run even
    past the limits of :mod:`slipmj.core.budget` (:func:`estimate`).
    """
    budget.check(estimate(kp_grid, ki_grid, plants, duration, timestep=timestep), force=force)
    from slipmj.gripper.simulate import simulate_variants  # imports mujoco

    kind = ControllerKind(kind)
    kp, ki = gain_grid(kp_grid, ki_grid)
    n = kp.size
    labels = list(plants)
    batches = _batches(plants)
    sims = {}
    for group in batches:
        tiled = [plants[label] for label in group for _ in range(n)]
        result = simulate_variants(
            kind, np.tile(kp, len(group)), np.tile(ki, len(group)), tiled, duration,
            timestep=timestep, nthread=nthread)
        for j, label in enumerate(group):
            part = slice(j * n, (j + 1) * n)
            sims[label] = {
                "mnf": result.mnf[part], "tsd": result.tsd[part],
                "stop_time": result.stop_time[part], "dropped": result.extras["dropped"][part],
                "diverged": result.diverged[part], "timestep": result.extras["timestep"],
            }
        if progress is not None:
            progress(len(sims) / len(labels))
    out = {}
    for label in labels:
        plant, sim = plants[label], sims[label]
        ref = simulation.simulate("1d", kind, kp, ki, plant, duration, force=True)
        row = {"kind": kind.value, "reference": ref.method, "kp": kp, "ki": ki,
               "timestep": sim["timestep"], "duration": float(duration)}
        for m in _METRICS:
            a, b = sim[m], getattr(ref, m)
            rel = a / b - 1.0
            worst = int(np.nanargmax(np.abs(rel)))
            row.update({
                f"{m}_mujoco": a, f"{m}_exact": b, f"rel_{m}": rel,
                f"median_{m}": float(np.nanmedian(np.abs(rel))),
                f"worst_{m}": float(np.abs(rel[worst])),
                f"worst_{m}_at": (float(kp[worst]), float(ki[worst])),
            })
        row.update({"stop_time_mujoco": sim["stop_time"], "stop_time_exact": ref.stop_time,
                    "dropped": sim["dropped"], "diverged": sim["diverged"]})
        out[label] = row
    return out


def summary_rows(results: dict) -> list[dict]:
    """One flat, JSON-ready row per (variation, metric) of ``{label: crossval result}``."""
    rows = []
    for label, r in results.items():
        for m in _METRICS:
            kp, ki = r[f"worst_{m}_at"]
            rows.append({
                "variation": label or "nominal", "controller": r["kind"], "metric": m.upper(),
                "n": int(len(r["kp"])), "reference": r["reference"],
                "median_rel_pct": round(100 * r[f"median_{m}"], 4),
                "worst_rel_pct": round(100 * r[f"worst_{m}"], 4),
                "worst_at_kp": kp, "worst_at_ki": ki,
            })
    return rows


def format_table(results) -> str:
    """A plain-text table of one or several :func:`crossval` results (or a dict of them)."""
    if isinstance(results, dict) and "kind" in results:
        results = {"": results}
    elif not isinstance(results, dict):
        results = {"": results[0]} if len(results) == 1 else {
            f"#{i}": r for i, r in enumerate(results)}
    rows = summary_rows(results)
    head = (f"{'variation':<16} {'kind':<4} {'n':>4} {'metric':<6} {'median |rel|':>12} "
            f"{'worst |rel|':>11} {'worst at (K_P, K_I)':>20}  1-D reference")
    lines = [head, "-" * len(head)]
    for r in rows:
        at = f"({r['worst_at_kp']:g}, {r['worst_at_ki']:g})"
        lines.append(
            f"{r['variation']:<16} {r['controller']:<4} {r['n']:>4} {r['metric']:<6} "
            f"{r['median_rel_pct']:>11.3f}% {r['worst_rel_pct']:>10.3f}% {at:>20}  "
            f"{r['reference']}")
    return "\n".join(lines)
