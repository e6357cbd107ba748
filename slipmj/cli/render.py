"""``slipmj render``: headless snapshots (and a clip) of one MuJoCo run."""

from __future__ import annotations

import json

from slipmj.cli.options import (
    UsageError,
    add_gain_options,
    add_plant_options,
    plant_from_args,
    positive,
    positive_int,
)


def register(sub) -> None:
    p = sub.add_parser("render", help="offscreen snapshots (and a clip) of a MuJoCo run")
    add_gain_options(p)
    add_plant_options(p)
    p.add_argument("--out", default="snapshots", help="folder for the PNGs (%(default)s)")
    p.add_argument("--camera", nargs="+", help="camera names (default: all of the scene)")
    p.add_argument("--width", type=positive_int, default=640, help="pixels (%(default)s)")
    p.add_argument("--height", type=positive_int, default=480, help="pixels (%(default)s)")
    p.add_argument("--video", metavar="FILE.mp4|FILE.gif", help="also write a clip of the run")
    p.add_argument("--fps", type=positive, default=30.0,
                   help="clip frames per simulated second (%(default)s)")
    p.add_argument("--series", action="store_true",
                   help="also each snapshot beside the run's slip velocity, slip and f_n, "
                        "with a cursor at its instant (*_series.png)")
    p.add_argument("--timestep", type=positive, default=None, help="MuJoCo timestep, s")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args) -> int:
    from slipmj.gripper.gl import select_gl_library

    plant = plant_from_args(args)
    if args.video and not args.video.lower().endswith((".mp4", ".gif")):
        raise UsageError(f"{args.prog}: error: argument --video: expected a .mp4 or .gif file "
                         f"name, got {args.video!r}")
    gl_library = select_gl_library()  # before mujoco is imported
    from slipmj.gripper.render import render_run

    beside = None
    if args.series:
        from slipmj.figures.grasp import frame_beside_series as beside
    out = render_run(args.controller, args.kp, args.ki, plant, args.duration, args.out,
                     cameras=args.camera, width=args.width, height=args.height,
                     video=args.video, fps=args.fps, timestep=args.timestep, beside=beside)
    summary = out.result.summary(0)
    report = {
        "gl_library": gl_library,
        "snapshots": [str(p) for p in out.snapshots],
        "video": str(out.clip) if out.clip else None,
        "video_frames": out.clip_frames,
        "fps": args.fps,
        "mnf": summary["mnf"],
        "tsd": summary["tsd"],
        "stop_time": summary["stop_time"],
    }
    if args.json:
        print(json.dumps(report))
    else:
        print(f"{len(out.snapshots)} snapshots in {args.out} (MUJOCO_GL={gl_library}); "
              f"TSD {summary['tsd']:.4g} m, MNF {summary['mnf']:.4g} N")
        if out.clip:
            print(f"clip: {out.clip}, {out.clip_frames} frames at {args.fps:g} fps")
    return 0
