"""Cross-validation of the MuJoCo gripper against the exact 1-D closed form.

For a grid of gains, runs :func:`slipmj.mujoco_sim.simulate` and
:func:`slipmj.closed_form.solve` on the same plant and compares MNF and TSD:

    rel = MuJoCo / exact - 1        (signed relative difference)

The closed form needs tau = 0 and no noise; with lag or noise there is no exact
reference (compare with the 1-D integrator instead).
"""

from __future__ import annotations

import numpy as np

from slipmj import closed_form
from slipmj.controllers import ControllerKind
from slipmj.mujoco_sim import simulate
from slipmj.plant import NOMINAL_DURATION, Plant

_METRICS = ("mnf", "tsd")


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
    """Relative differences of MNF and TSD, MuJoCo vs closed form, on a gain grid.

    Args:
      kind: "pi" or "mpi".
      kp_grid: K_P values, N s/m, ``(a,)``; ki_grid: K_I values, N/m, ``(b,)``. Every
        pair of the ``a x b`` grid is simulated.
      plant: must satisfy :func:`slipmj.closed_form.check_applicable`.
      duration, timestep, nthread: passed to :func:`slipmj.mujoco_sim.simulate`.

    Returns:
      A dict: ``kind``, ``kp``, ``ki`` (the pairs, ``(n,)``), for m in (mnf, tsd):
      ``m_mujoco``, ``m_exact``, ``rel_m`` (``(n,)``), ``median_m`` and ``worst_m``
      (of |rel|), ``worst_m_at`` ((kp, ki) of the worst), and ``stop_time_mujoco``,
      ``stop_time_exact``, ``dropped``, ``diverged``, ``timestep``, ``duration``.
    """
    kind = ControllerKind(kind)
    closed_form.check_applicable(plant, np.asarray(ki_grid, float))
    kp, ki = np.meshgrid(np.asarray(kp_grid, float), np.asarray(ki_grid, float), indexing="ij")
    kp, ki = kp.ravel(), ki.ravel()
    sim = simulate(kind, kp, ki, plant, duration, timestep=timestep, nthread=nthread)
    exact = closed_form.solve(kind, kp, ki, plant, duration)
    out = {"kind": kind.value, "kp": kp, "ki": ki, "timestep": sim.extras["timestep"],
           "duration": float(duration)}
    for m in _METRICS:
        a, b = getattr(sim, m), getattr(exact, m)
        rel = a / b - 1.0
        worst = int(np.nanargmax(np.abs(rel)))
        out.update({
            f"{m}_mujoco": a, f"{m}_exact": b, f"rel_{m}": rel,
            f"median_{m}": float(np.median(np.abs(rel))),
            f"worst_{m}": float(np.abs(rel[worst])),
            f"worst_{m}_at": (float(kp[worst]), float(ki[worst])),
        })
    out.update({"stop_time_mujoco": sim.stop_time, "stop_time_exact": exact.stop_time,
                "dropped": sim.extras["dropped"], "diverged": sim.diverged})
    return out


def format_table(results) -> str:
    """A plain-text table of one or several :func:`crossval` results."""
    results = [results] if isinstance(results, dict) else list(results)
    head = (f"{'kind':<5} {'n':>4} {'dt (s)':>8} {'metric':<6} {'median |rel|':>12} "
            f"{'worst |rel|':>11} {'worst at (K_P, K_I)':>20}")
    lines = [head, "-" * len(head)]
    for r in results:
        for m in _METRICS:
            kp, ki = r[f"worst_{m}_at"]
            lines.append(
                f"{r['kind']:<5} {len(r['kp']):>4} {r['timestep']:>8.1e} {m.upper():<6} "
                f"{100 * r[f'median_{m}']:>11.3f}% {100 * r[f'worst_{m}']:>10.3f}% "
                f"{f'({kp:g}, {ki:g})':>20}"
            )
    return "\n".join(lines)
