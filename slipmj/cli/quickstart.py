"""``slipmj quickstart``: the main job. Paper Fig. 8 in the exact model and in MuJoCo, a
picture of the grasp, and one HTML report; prints where the report is."""

from __future__ import annotations

import time

from slipmj.cli.options import positive_int
from slipmj.cli.progress import ProgressBar


def register(sub) -> None:
    from slipmj.analysis.quickstart import KI_STEP, KP_STEP

    p = sub.add_parser(
        "quickstart",
        help="the main job: paper Fig. 8 in both models, a snapshot, one HTML report (about 25 s)",
    )
    p.add_argument("--out", default="runs/quickstart", help="folder (%(default)s)")
    p.add_argument(
        "--kp-step",
        type=positive_int,
        default=KP_STEP,
        help="MuJoCo sample: every N-th K_P of the paper grid (%(default)s)",
    )
    p.add_argument(
        "--ki-step",
        type=positive_int,
        default=KI_STEP,
        help="MuJoCo sample: every N-th K_I of the paper grid (%(default)s)",
    )
    p.add_argument("--no-snapshot", action="store_true", help="no picture of the grasp")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args) -> int:
    from slipmj.analysis import quickstart

    t0 = time.perf_counter()
    bars: dict[str, ProgressBar] = {}

    def progress(stage, done, total):
        if stage not in bars:
            for bar in bars.values():
                bar.close()
            bars[stage] = ProgressBar(total, stage, enabled=False if args.quiet else None)
        bars[stage].update(done)

    def say(line):
        for bar in bars.values():
            bar.close()
        bars.clear()
        print(line, flush=True)

    out = quickstart.run(
        args.out,
        kp_step=args.kp_step,
        ki_step=args.ki_step,
        snapshot=not args.no_snapshot,
        progress=progress,
        say=say,
    )
    print(f"done in {time.perf_counter() - t0:.0f} s; report: {out.report}")
    return 0
