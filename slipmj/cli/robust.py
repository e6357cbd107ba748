"""``slipmj robust``: robust gains beyond a run (docs/robust.md).

* ``slipmj robust study FILE --out FIG.png``: the price of robustness for an experiment
  file with an ``uncertainty:`` set: nominal and robust fronts, one gain pair's cloud of
  members, optionally a controller needing no mu beside them
  (:mod:`slipmj.analysis.robust_study`); the figure and a JSON summary beside it;
* ``slipmj robust verify FILE --gains KP KI``: do chosen gains' worst cases hold in
  MuJoCo too, on the bar or a rung of the realism ladder
  (:mod:`slipmj.analysis.robust_mujoco`); prints the figures as JSON, exit status 1 where
  they do not hold.
"""

from __future__ import annotations

import json

from slipmj.atomic import atomic_write, check_output_file
from slipmj.cli.options import Parser, positive


def _add_file(p) -> None:
    p.add_argument("experiment", help="an experiment file with an uncertainty: key")
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a key of the file, as slipmj run's --set (repeatable)",
    )


def register(sub) -> None:
    p = sub.add_parser(
        "robust", help="robust gains: the price of robustness, worst cases checked in MuJoCo"
    )
    tools = p.add_subparsers(dest="subcommand", required=True, parser_class=Parser, metavar="TOOL")
    s = tools.add_parser(
        "study", help="the price of robustness of a file's set: fronts, cloud, figure and JSON"
    )
    _add_file(s)
    s.add_argument("--adaptive", metavar="PATH.py:CLASS", help="a controller needing no mu")
    s.add_argument(
        "--adaptive-members",
        choices=["all", "corners"],
        default="corners",
        help="members the adaptive controller runs on (%(default)s)",
    )
    s.add_argument("--chosen", nargs=2, type=float, metavar=("KP", "KI"), help="the cloud's pair")
    s.add_argument("--out", required=True, help="the figure (PNG); a .json beside it")
    s.set_defaults(func=study)
    v = tools.add_parser(
        "verify", help="chosen gains in MuJoCo at the set's members: does the worst case hold?"
    )
    _add_file(v)
    v.add_argument(
        "--gains",
        nargs=2,
        type=float,
        action="append",
        required=True,
        metavar=("KP", "KI"),
        help="a gain pair, N s/m and N/m (repeatable)",
    )
    v.add_argument("--rung", help="a realism-ladder rung (default L0: the bar scene)")
    v.add_argument(
        "--members",
        choices=["corners", "all"],
        default="corners",
        help="the set's members to run (%(default)s)",
    )
    v.add_argument("--duration", type=positive, help="s (default: the experiment's)")
    v.add_argument("--out", help="write the JSON here too")
    v.set_defaults(func=verify)


def study(args) -> int:
    from slipmj.analysis.robust_study import study_file
    from slipmj.figures.canvas import image_format
    from slipmj.figures.robust import build_robust, save_figure

    check_output_file(args.out)  # before the sweep, not after it
    image_format(args.out)
    title, studies = study_file(
        args.experiment,
        args.overrides,
        adaptive=args.adaptive,
        adaptive_corners=args.adaptive_members == "corners",
        chosen=args.chosen,
    )
    summaries = [s.summary() for s in studies]
    save_figure(build_robust(studies, title=title), args.out)
    atomic_write(str(args.out).rsplit(".", 1)[0] + ".json", json.dumps(summaries, indent=1))
    print(json.dumps([{k: v for k, v in s.items() if k != "price"} for s in summaries], indent=1))
    return 0


def verify(args) -> int:
    from slipmj.analysis.robust_mujoco import verify_file

    if args.out:
        check_output_file(args.out)
    out = verify_file(
        args.experiment,
        args.overrides,
        args.gains,
        rung=args.rung,
        corners=args.members == "corners",
        duration=args.duration,
    )
    text = json.dumps(out, indent=1)
    if args.out:
        atomic_write(args.out, text + "\n")
    print(text)
    return 0 if all(o["holds"] for o in out) else 1
