"""``slipmj ladder``: the realism ladder's tools (docs/ladder.md).

* ``slipmj ladder report RUN [--csv]``: the claims table of a finished ladder run,
  recomputed from its results.csv (the run itself writes claims.md and claims.csv,
  :mod:`slipmj.ladder.run_tables`);
* ``slipmj ladder cost``: each ladder mechanism's cost per simulation-step against the
  bar scene, measured side by side in one run (:mod:`slipmj.analysis.ladder_cost`);
* ``slipmj ladder rungs``: the rungs and their settings (:mod:`slipmj.ladder.rungs`);
* ``slipmj ladder physics``: the measured quantities behind the free-object rungs'
  findings, each against its closed form (:mod:`slipmj.analysis.grasp_physics`).
"""

from __future__ import annotations

import json

from slipmj.cli.options import Parser, positive, positive_int


def register(sub) -> None:
    p = sub.add_parser(
        "ladder", help="the realism ladder: a run's claims, its mechanisms' cost and physics"
    )
    tools = p.add_subparsers(dest="subcommand", required=True, parser_class=Parser, metavar="TOOL")
    r = tools.add_parser(
        "report", help="the claims table of a finished ladder run, from its results.csv"
    )
    r.add_argument("run", help="a finished ladder run's folder")
    r.add_argument("--csv", action="store_true", help="CSV instead of Markdown")
    r.set_defaults(func=report)
    c = tools.add_parser(
        "cost",
        help="each ladder mechanism's cost per simulation-step against the bar's, "
        "measured side by side (docs/ladder-physics.md, Cost)",
    )
    c.add_argument(
        "--nsim", type=positive_int, default=64, help="MPI grasps per configuration (%(default)s)"
    )
    c.add_argument(
        "--duration", type=positive, default=0.3, help="simulated s per grasp (%(default)s)"
    )
    c.add_argument(
        "--rounds", type=positive_int, default=2, help="rounds; each keeps its best (%(default)s)"
    )
    c.add_argument("--json", action="store_true", help="print one JSON object")
    c.set_defaults(func=cost)
    g = tools.add_parser(
        "physics",
        help="the free objects' torsion, twist, tactile sensing and grasp face, each "
        "measured against its closed form (docs/ladder-physics.md)",
    )
    g.add_argument("--json", action="store_true", help="print one JSON object")
    g.set_defaults(func=physics)
    t = tools.add_parser("rungs", help="the rungs and the gripper settings of each")
    t.set_defaults(func=rungs)


def rungs(args) -> int:
    from slipmj.ladder.rungs import table

    print(table(), end="")
    return 0


def report(args) -> int:
    from slipmj.analysis.ladder_report import report_of_folder

    csv_text, md_text = report_of_folder(args.run)
    print(csv_text if args.csv else md_text, end="")
    return 0


def cost(args) -> int:
    from slipmj.analysis.ladder_cost import measure

    rows = measure(args.nsim, args.duration, args.rounds)
    if args.json:
        print(json.dumps(rows))
        return 0
    print(f"{'configuration':56s} {'MuJoCo us':>10s} {'x bar':>6s} {'total us':>9s} {'x bar':>6s}")
    for name, r in rows.items():
        print(
            f"{name:56s} {r['mujoco_us']:10.2f} {r['mujoco_vs_bar']:6.2f} "
            f"{r['total_us']:9.2f} {r['total_vs_bar']:6.2f}"
        )
    return 0


def physics(args) -> int:
    from slipmj.analysis import grasp_physics

    figures = grasp_physics.measure()
    if args.json:
        print(json.dumps(figures))
        return 0
    print("\n".join(grasp_physics.lines(figures)))
    return 0
