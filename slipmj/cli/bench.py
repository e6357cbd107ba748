"""``slipmj bench``: speed figures of both models, measured side by side in one run."""

from __future__ import annotations

import json

from slipmj.cli.options import positive_int


def register(sub) -> None:
    p = sub.add_parser("bench", help="speed figures of both models")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--only", choices=["1d", "mujoco"], help="benchmark one model only")
    p.add_argument("--quick", action="store_true",
                   help="integrator on a strided grid instead of the full paper grid")
    p.add_argument("--nsim", type=positive_int, default=1000,
                   help="MuJoCo simulations per batch (%(default)s)")
    p.set_defaults(func=run)


def run(args) -> int:
    from slipmj.analysis import bench

    figures = bench.run(only=args.only, quick=args.quick, nsim=args.nsim)
    if args.json:
        print(json.dumps(figures))
    else:
        for key, value in figures.items():
            print(f"{key:32s} {value}")
    return 0
