"""``slipmj render``: headless snapshots (and a clip) of one MuJoCo run."""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path

from slipmj import simulation
from slipmj.atomic import check_output_file, check_output_folder
from slipmj.cli.options import (
    UsageError,
    add_force_option,
    add_gain_options,
    add_gripper_options,
    add_plant_options,
    add_scene_option,
    gripper_from_args,
    plant_from_args,
    positive,
    positive_int,
)
from slipmj.core import budget


def register(sub) -> None:
    p = sub.add_parser("render", help="offscreen snapshots (and a clip) of a MuJoCo run")
    add_gain_options(p)
    add_plant_options(p)
    p.add_argument("--out", default="snapshots", help="folder for the PNGs (%(default)s)")
    p.add_argument("--camera", nargs="+", help="camera names (default: all of the scene)")
    p.add_argument("--width", type=positive_int, default=640, help="pixels (%(default)s)")
    p.add_argument("--height", type=positive_int, default=480, help="pixels (%(default)s)")
    p.add_argument("--video", metavar="FILE.mp4|FILE.gif", help="also write a clip of the run")
    p.add_argument(
        "--fps", type=positive, default=30.0, help="clip frames per simulated second (%(default)s)"
    )
    p.add_argument(
        "--series",
        action="store_true",
        help="also each snapshot beside the run's slip velocity, slip and f_n, "
        "with a cursor at its instant (*_series.png)",
    )
    add_scene_option(p)
    add_gripper_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_force_option(p)
    p.set_defaults(func=run)


def estimate(args, plant, settings=None) -> budget.Estimate:
    """The run, recorded, and every frame of the clip held in memory before it is encoded
    (``settings``: the gripper's settings, whose scene's own step counts)."""
    est = simulation.estimate(
        "mujoco", 1, plant, args.duration, record=True, dt=args.timestep, gripper=settings
    )
    if not args.video:
        return est
    frames = math.floor(args.duration * args.fps + 1e-9) + 1
    what = f"a clip of {frames:,} frames of {args.width} x {args.height} pixels"
    return est.then(
        budget.Estimate(what, memory_bytes=3.0 * frames * args.width * args.height), what
    )


def run(args) -> int:
    from slipmj.gripper.gl import select_gl_library

    plant = plant_from_args(args)
    if args.video and not args.video.lower().endswith((".mp4", ".gif")):
        raise UsageError(
            f"{args.prog}: error: argument --video: expected a .mp4 or .gif file "
            f"name, got {args.video!r}"
        )
    # Before anything is rendered: outputs that cannot be written, and work past a limit.
    check_output_folder(args.out)
    if args.video:
        check_output_file(args.video)
    gl_library = select_gl_library()  # before mujoco is imported (the estimate imports it)
    settings = gripper_from_args(args)  # a scene imports mujoco: after the GL library
    budget.check(estimate(args, plant, settings), force=args.force)
    from slipmj.gripper.render import render_run

    beside: Callable[..., Path] | None = None  # draws a frame beside the series, writes a PNG
    if args.series:
        from slipmj.figures.grasp import frame_beside_series as beside
    out = render_run(
        args.controller,
        args.kp,
        args.ki,
        plant,
        args.duration,
        args.out,
        cameras=args.camera,
        width=args.width,
        height=args.height,
        video=args.video,
        fps=args.fps,
        timestep=args.timestep,
        beside=beside,
        settings=settings,
    )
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
        print(
            f"{len(out.snapshots)} snapshots in {args.out} (MUJOCO_GL={gl_library}); "
            f"TSD {summary['tsd']:.4g} m, MNF {summary['mnf']:.4g} N"
        )
        if out.clip:
            print(f"clip: {out.clip}, {out.clip_frames} frames at {args.fps:g} fps")
    return 0
