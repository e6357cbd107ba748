"""Feasible gains (paper Sec. V, Fig. 15).

Bounds on the normal force the gripper may apply (``max_force``, N) and on the slip
the body can afford (``max_slip``, its length, m) form a rectangle in the MNF/TSD
plane. Every Pareto-optimal gain pair whose (MNF, TSD) lies inside is feasible; if no
point of the front is inside, slip suppression is impossible for those bounds (for
this initial velocity, mass and friction), since a point of the front dominates every
other gain pair.

"Best first" orders the feasible pairs by their margin
``max(MNF / max_force, TSD / max_slip)``: the pair that leaves the largest fraction
of both budgets unused comes first. When the front misses the rectangle, the
smallest such ratio over the front (> 1) says by which common factor both bounds
would have to grow.
"""

from __future__ import annotations

import json
import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class Feasibility:
    """Result of :func:`analyse` for one Pareto front.

    Attributes:
      feasible: True if some front point satisfies both bounds.
      gains: the feasible points, best first: dicts with kp, ki, mnf, tsd, margin.
      scale: min over the front of max(MNF/max_force, TSD/max_slip); <= 1 iff feasible.
      nearest: the front point achieving ``scale`` (dict as in ``gains``), None if empty.
      force_needed: smallest MNF on the front with TSD <= max_slip, N (None: none reaches it).
      slip_needed: smallest TSD on the front with MNF <= max_force, m (None: none reaches it).
    """

    max_force: float
    max_slip: float
    feasible: bool
    gains: list = field(default_factory=list)
    scale: float | None = None
    nearest: dict | None = None
    force_needed: float | None = None
    slip_needed: float | None = None

    def to_dict(self) -> dict:
        return asdict(self)


def analyse(kp, ki, mnf, tsd, *, max_force: float, max_slip: float) -> Feasibility:
    """Feasible Pareto-optimal gains inside MNF <= max_force, TSD <= max_slip.

    Args:
      kp, ki, mnf, tsd: the front (or any set of gain pairs), each ``(n,)``; rows with
        a NaN are ignored.
      max_force: bound on MNF, N (> 0).
      max_slip: bound on TSD, m (> 0).
    """
    if not (max_force > 0 and max_slip > 0):
        raise ValueError("max_force and max_slip must be > 0")
    kp, ki, mnf, tsd = (np.asarray(a, dtype=float) for a in (kp, ki, mnf, tsd))
    ok = np.isfinite(mnf) & np.isfinite(tsd)
    kp, ki, mnf, tsd = kp[ok], ki[ok], mnf[ok], tsd[ok]
    if mnf.size == 0:
        return Feasibility(max_force, max_slip, False)
    margin = np.maximum(mnf / max_force, tsd / max_slip)

    def row(i):
        return {"kp": float(kp[i]), "ki": float(ki[i]), "mnf": float(mnf[i]),
                "tsd": float(tsd[i]), "margin": float(margin[i])}

    inside = np.flatnonzero((mnf <= max_force) & (tsd <= max_slip))
    inside = inside[np.lexsort((mnf[inside], margin[inside]))]
    best = int(np.lexsort((mnf, margin))[0])
    slip_ok, force_ok = tsd <= max_slip, mnf <= max_force
    return Feasibility(
        max_force, max_slip, bool(inside.size), [row(i) for i in inside],
        float(margin[best]), row(best),
        float(mnf[slip_ok].min()) if slip_ok.any() else None,
        float(tsd[force_ok].min()) if force_ok.any() else None,
    )


def describe(f: Feasibility, title: str = "", *, limit: int | None = None) -> str:
    """The plain-language verdict, several lines; at most ``limit`` gain rows."""
    bounds = f"MNF <= {f.max_force:g} N and TSD <= {f.max_slip:g} m"
    head = f"{title}: " if title else ""
    if f.feasible:
        rows = _same_run_groups(f.gains)
        lines = [f"{head}{len(f.gains)} Pareto-optimal gain pair(s) inside {bounds}, best first"
                 f" (K_I ranges: every K_I listed gives the same MNF and TSD):",
                 f"  {'K_P (N s/m)':>12} {'K_I (N/m)':>14} {'MNF (N)':>10} {'TSD (m)':>11} "
                 f"{'margin':>7}"]
        for g, kis in rows[:limit]:
            ki = f"{kis[0]:g}" if len(kis) == 1 else f"{kis[0]:g}-{kis[-1]:g} ({len(kis)})"
            lines.append(f"  {g['kp']:12g} {ki:>14} {g['mnf']:10.6g} {g['tsd']:11.6g} "
                         f"{g['margin']:7.3f}")
        if limit is not None and len(rows) > limit:
            lines.append(f"  ... and {len(rows) - limit} more rows (--limit 0 lists all)")
        return "\n".join(lines)
    if f.nearest is None:
        return f"{head}slip suppression is impossible: no finite MNF/TSD point to judge"
    n = f.nearest
    lines = [
        f"{head}slip suppression is impossible for {bounds}: the Pareto front misses the "
        f"feasible rectangle.",
        f"  closest point: K_P = {n['kp']:g} N s/m, K_I = {n['ki']:g} N/m with MNF "
        f"{n['mnf']:.4g} N and TSD {n['tsd']:.4g} m; both bounds would have to grow "
        f"x{f.scale:.3g}.",
    ]
    lines.append(f"  with TSD <= {f.max_slip:g} m the front needs MNF >= {f.force_needed:.4g} N"
                 if f.force_needed is not None else
                 f"  no gain pair on the grid reaches TSD <= {f.max_slip:g} m")
    lines.append(f"  with MNF <= {f.max_force:g} N the front slips at least "
                 f"TSD = {f.slip_needed:.4g} m" if f.slip_needed is not None else
                 f"  every gain pair on the grid needs MNF > {f.max_force:g} N")
    return "\n".join(lines)


def _same_run_groups(gains: list) -> list:
    """Consecutive gain rows with the same K_P, MNF and TSD as ``(first row, [K_I...])``.

    MPI whose PI output peaks at t = 0 holds K_P v0 whatever K_I is, so a whole range of
    K_I gives one and the same run.
    """
    groups = []
    for g in gains:
        if groups and all(groups[-1][0][k] == g[k] for k in ("kp", "mnf", "tsd")):
            groups[-1][1].append(g["ki"])
        else:
            groups.append((g, [g["ki"]]))
    return groups


def analyse_run(run_dir, *, max_force: float, max_slip: float, controller=None, label=None):
    """Feasibility of each (variation, controller) front of a run folder.

    Returns a list of ``(group_dict, Feasibility)``; ``group_dict`` has case, label,
    controller.
    """
    from slipmj.experiment_runner import read_table

    rows = read_table(Path(run_dir) / "pareto.csv")
    keys = []
    for r in rows:
        k = (r["case"], r["label"], r["controller"])
        if k not in keys:
            keys.append(k)
    out = []
    for case, lab, ctrl in keys:
        if controller is not None and ctrl != controller:
            continue
        if label is not None and lab != label:
            continue
        sel = [r for r in rows if (r["case"], r["label"], r["controller"]) == (case, lab, ctrl)]
        f = analyse([r["kp"] for r in sel], [r["ki"] for r in sel], [r["mnf"] for r in sel],
                    [r["tsd"] for r in sel], max_force=max_force, max_slip=max_slip)
        out.append(({"case": case, "label": lab, "controller": ctrl}, f))
    return out


# -- command line ---------------------------------------------------------------------


def register(subparsers) -> None:
    """Adds ``slipmj feasible`` to the CLI."""
    from slipmj.cli import _positive

    p = subparsers.add_parser("feasible", help="Pareto-optimal gains inside force/slip bounds")
    p.add_argument("run_dir", metavar="RUN_DIR", help="a folder written by slipmj run")
    p.add_argument("--max-force", type=_positive, help="largest allowed MNF, N "
                   "(default: bounds.max_force of the run's config)")
    p.add_argument("--max-slip", type=_positive, help="largest allowed TSD (body length), m "
                   "(default: bounds.max_slip of the run's config)")
    p.add_argument("--controller", choices=["pi", "mpi"], help="only this controller's fronts")
    p.add_argument("--label", help="only the front of this variation label")
    p.add_argument("--limit", type=int, default=20,
                   help="gain rows listed per front, 0 = all (%(default)s; --json lists all)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_feasible)


def _cmd_feasible(args) -> int:
    import yaml

    from slipmj.cli import UsageError

    run_dir = Path(args.run_dir)
    if not (run_dir / "pareto.csv").is_file():
        raise UsageError(f"{args.prog}: error: {run_dir}: no pareto.csv (not a finished "
                         "slipmj run folder)")
    config = {}
    if (run_dir / "config.yaml").is_file():
        config = yaml.safe_load((run_dir / "config.yaml").read_text()) or {}
    bounds = config.get("bounds") or {}
    max_force = args.max_force if args.max_force is not None else bounds.get("max_force")
    max_slip = args.max_slip if args.max_slip is not None else bounds.get("max_slip")
    for value, option in ((max_force, "--max-force"), (max_slip, "--max-slip")):
        if value is None:
            raise UsageError(f"{args.prog}: error: argument {option}: required (the run's "
                             "config has no bounds)")
    results = analyse_run(run_dir, max_force=float(max_force), max_slip=float(max_slip),
                          controller=args.controller, label=args.label)
    if not results:
        raise UsageError(f"{args.prog}: error: no Pareto front in {run_dir} matches "
                         "--controller/--label")
    if args.json:
        print(json.dumps({
            "run_dir": str(run_dir), "name": config.get("name"), "backend": config.get("backend"),
            "max_force": float(max_force), "max_slip": float(max_slip),
            "feasible": any(f.feasible for _, f in results),
            "fronts": [{**g, **f.to_dict()} for g, f in results],
        }))
        return 0
    blocks = []
    for g, f in results:
        title = g["controller"].upper() + (f" ({g['label']})" if g["label"] else "")
        blocks.append(describe(f, title, limit=args.limit if args.limit > 0 else None))
    print("\n".join(blocks), file=sys.stdout)
    return 0
