"""``slipmj feasible``: Pareto-optimal gains inside force / slip bounds (paper Sec. V)."""

from __future__ import annotations

import json

from slipmj.cli.options import UsageError, positive
from slipmj.core.feasible import analyse_fronts, describe
from slipmj.errors import DamagedFileError, RunFolderError
from slipmj.experiments.robust_tables import judged_front
from slipmj.experiments.store import CONFIG, PARETO, RunFolder


def register(sub) -> None:
    p = sub.add_parser(
        "feasible",
        help="Pareto-optimal gains inside force/slip bounds",
        description="Lists the Pareto-optimal gain pairs of a finished run folder whose MNF "
        "and TSD lie inside MNF <= --max-force and TSD <= --max-slip (paper Sec. V), or says "
        "how far the front misses. The margin column is max(MNF / max_force, TSD / "
        "max_slip): the larger of the two shares of its budgets a pair uses (at most 1 "
        "inside the bounds); rows are listed by increasing margin, so the pair that leaves "
        "the most of both budgets unused comes first.",
    )
    p.add_argument("run_dir", metavar="RUN_DIR", help="a folder written by slipmj run")
    p.add_argument(
        "--max-force",
        type=positive,
        help="largest allowed MNF, N (default: bounds.max_force of the run's config)",
    )
    p.add_argument(
        "--max-slip",
        type=positive,
        help="largest allowed TSD (body length), m (default: bounds.max_slip of the run's config)",
    )
    p.add_argument("--controller", choices=["pi", "mpi"], help="only this controller's fronts")
    p.add_argument("--label", help="only the front of this variation label")
    p.add_argument(
        "--limit",
        type=int,
        default=20,
        help="gain rows listed per front, 0 = all (%(default)s; --json lists all)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args) -> int:
    folder = RunFolder(args.run_dir)
    folder.require_folder()
    if not folder.has(PARETO):
        raise RunFolderError(f"{folder.path}: no {PARETO} (not a finished slipmj run folder)")
    # Both files are read through the manifest: a config beside tables it did not make,
    # or a cut pareto.csv, is an error naming the file, never a quiet answer.
    config = folder.config(missing_ok=True)
    # A robust run (uncertainty:) is judged by its worst case over the set.
    rows, members = judged_front(folder)
    bounds = config.get("bounds") or {}
    if not isinstance(bounds, dict):
        raise DamagedFileError(folder.file(CONFIG), "bounds: expected a mapping")
    max_force = args.max_force if args.max_force is not None else bounds.get("max_force")
    max_slip = args.max_slip if args.max_slip is not None else bounds.get("max_slip")
    for value, option, key in (
        (max_force, "--max-force", "max_force"),
        (max_slip, "--max-slip", "max_slip"),
    ):
        if value is None:
            raise UsageError(
                f"{args.prog}: error: argument {option}: required (the run's config has no bounds)"
            )
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
            raise DamagedFileError(
                folder.file(CONFIG), f"bounds.{key}: expected a number > 0, got {value!r}"
            )
    assert max_force is not None and max_slip is not None  # the loop above raised otherwise
    results = analyse_fronts(
        rows,
        max_force=float(max_force),
        max_slip=float(max_slip),
        controller=args.controller,
        label=args.label,
    )
    if not results:
        raise UsageError(
            f"{args.prog}: error: no Pareto front in {folder.path} matches --controller/--label"
        )
    if args.json:
        print(
            json.dumps(
                {
                    "run_dir": str(folder.path),
                    "name": config.get("name"),
                    "backend": config.get("backend"),
                    "max_force": float(max_force),
                    "max_slip": float(max_slip),
                    "robust_members": members,
                    "feasible": any(f.feasible for _, f in results),
                    "fronts": [{**g, **f.to_dict()} for g, f in results],
                }
            )
        )
        return 0
    blocks = []
    for g, f in results:
        title = g["controller"].upper() + (f" ({g['label']})" if g["label"] else "")
        blocks.append(
            describe(f, title, limit=args.limit if args.limit > 0 else None, members=members)
        )
    print("\n".join(blocks))
    return 0
