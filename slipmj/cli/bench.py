"""``slipmj bench``: speed figures of both models, measured side by side in one run."""

from __future__ import annotations

import json

from slipmj import simulation
from slipmj.cli.options import add_force_option, positive_int
from slipmj.core import budget

#: Simulated time per MuJoCo run of the stepping benchmark (slipmj.gripper.bench's
#: default), s.
BENCH_DURATION = 0.5


def register(sub) -> None:
    p = sub.add_parser("bench", help="speed figures of both models")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument(
        "--only",
        choices=["1d", "robust", "mujoco", "search", "ladder", "grid"],
        help="one model only (robust: the two robust speed sets, the 5 x 5 x 5 "
        "closed-form set and the 81-member set with T_act), or the search's "
        "quality against the 1-D paper grid (epsilon, hypervolume; not run by "
        "default), or each rung of the realism ladder: its cost per step and its "
        "experiment's projected time (docs/ladder.md; not run by default), or the "
        "paper's whole grid in MuJoCo, PI and MPI: the steps the physics needs against "
        "those stepped, seconds, and the ratio to mujoco.rollout's rate (not run by "
        "default; --quick: every 7th pair)",
    )
    p.add_argument(
        "--seeds", type=positive_int, default=1, help="--only search: seeds 0 to N-1 (%(default)s)"
    )
    p.add_argument(
        "--samplers",
        type=_sampler_list,
        default=None,
        metavar="LIST",
        help="--only search: comma-separated samplers (default: the kept one, tpe-fill, and "
        "the random sample of its budget; also tpe, nsga2, pymoo-nsga2)",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="integrator on a strided grid instead of the full paper grid, "
        "MuJoCo's sweep on 951 pairs instead of 6,383, the uncertainty "
        "set on every 41st pair instead of every 9th",
    )
    p.add_argument(
        "--nsim", type=positive_int, default=1000, help="MuJoCo simulations per batch (%(default)s)"
    )
    add_force_option(p)
    p.set_defaults(func=run)


def _sampler_list(text: str) -> list[str]:
    import argparse

    from slipmj.search.samplers import SAMPLERS

    names = [n.strip() for n in text.split(",") if n.strip()]
    bad = [n for n in names if n not in SAMPLERS]
    if bad or not names:
        raise argparse.ArgumentTypeError(
            f"expected names among {', '.join(SAMPLERS)}, got {text!r}"
        )
    return names


def run(args) -> int:
    from slipmj.analysis import bench

    if args.only not in ("1d", "robust", "search", "ladder", "grid"):
        # Three ways of stepping --nsim simulations; the batch and the rollout each hold
        # all of them at once (MjData, and the rollout's controls for every step).
        one = simulation.estimate("mujoco", args.nsim, duration=BENCH_DURATION)
        steps = max(1, round(BENCH_DURATION / simulation.mujoco_timestep()))
        memory = 2 * args.nsim * (simulation.MJ_BYTES_PER_SIMULATION + budget.FLOAT * steps)
        budget.check(
            budget.Estimate(f"a benchmark of {one.what}", 3 * one.seconds, memory), force=args.force
        )
    figures = bench.run(
        only=args.only,
        quick=args.quick,
        nsim=args.nsim,
        seeds=tuple(range(args.seeds)),
        samplers=args.samplers,
    )
    if args.json:
        print(json.dumps(figures))
    else:
        for key, value in figures.items():
            print(f"{key:40s} {value}")
    return 0
