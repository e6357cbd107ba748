"""``slipmj crossval``: MuJoCo against the 1-D model on a gain grid, per paper variation,
and per finger mass (``--finger-mass``) with any of the gripper's settings (``--contact``,
...; :func:`slipmj.cli.options.add_gripper_options`)."""

from __future__ import annotations

import dataclasses
import json

import yaml

from slipmj.analysis.crossval import (
    DEFAULT_KI,
    DEFAULT_KP,
    PAPER_VARIATIONS,
    crossval_variants,
    finger_label,
    format_table,
    summary_rows,
)
from slipmj.cli.options import (
    add_force_option,
    add_gripper_options,
    add_scene_option,
    gripper_from_args,
    nonnegative,
    positive,
)
from slipmj.core.plant import NOMINAL_DURATION, Plant
from slipmj.experiments.store import CONFIG, RunFolder
from slipmj.gripper.settings import GripperSettings

#: What slipmj report reads from the crossval folder.
CROSSVAL_FILE = "crossval.json"


def register(sub) -> None:
    p = sub.add_parser("crossval", help="MuJoCo vs the 1-D model on a gain grid")
    p.add_argument("--controller", nargs="+", choices=["pi", "mpi"], default=["pi", "mpi"])
    p.add_argument(
        "--kp",
        nargs="+",
        type=nonnegative,
        default=list(DEFAULT_KP),
        help="K_P values, N s/m (%(default)s)",
    )
    p.add_argument(
        "--ki",
        nargs="+",
        type=nonnegative,
        default=list(DEFAULT_KI),
        help="K_I values, N/m (%(default)s)",
    )
    p.add_argument(
        "--variations",
        action="store_true",
        help="also every variation of the paper (v0, lag, mass, friction, noise)",
    )
    p.add_argument("--duration", type=positive, default=NOMINAL_DURATION, help="s (%(default)s)")
    add_gripper_options(
        p,
        several=("finger_mass",),
        title="MuJoCo gripper (several --finger-mass values: one table per mass, e.g. "
        "1e-4 1e-3 1e-2 5e-2)",
    )
    add_scene_option(p)
    p.add_argument(
        "--out",
        default="runs/crossval",
        help=f"folder for {CROSSVAL_FILE}, read by slipmj report (%(default)s)",
    )
    p.add_argument("--json", action="store_true", help="print the rows as JSON")
    p.add_argument(
        "--wait",
        action="store_true",
        help="if another run is writing --out, wait for it to end (default: refuse)",
    )
    add_force_option(p)
    p.set_defaults(func=run)


def run(args) -> int:
    plants = PAPER_VARIATIONS if args.variations else {"nominal": Plant()}
    masses = list(dict.fromkeys(args.finger_mass or [GripperSettings().finger_mass]))
    chosen = gripper_from_args(args, finger_mass=masses[0])
    assert chosen is not None  # the finger mass is always given
    for mass in masses:  # every mass checked before an hour of MuJoCo, not after it
        gripper_from_args(args, finger_mass=mass)
    folder = RunFolder(args.out)
    folder.check_writable()  # before an hour of MuJoCo, not after it
    rows = []
    with folder.lock(wait=args.wait, command="crossval"):
        for controller in args.controller:
            results = {}
            for mass in masses:
                settings = chosen.replace(finger_mass=mass)
                part = crossval_variants(
                    controller,
                    args.kp,
                    args.ki,
                    plants,
                    args.duration,
                    timestep=settings.timestep,
                    force=args.force,
                    settings=settings,
                )
                if len(masses) > 1:
                    part = {
                        f"{label}, {finger_label(mass)}"
                        if args.variations
                        else finger_label(mass): r
                        for label, r in part.items()
                    }
                results.update(part)
            rows.extend(summary_rows(results))
            if not args.json:
                print(format_table(results), flush=True)
        config = {
            "name": "crossval",
            "backend": "mujoco vs 1d",
            "controller": args.controller,
            "sweep": {"kp": {"values": list(args.kp)}, "ki": {"values": list(args.ki)}},
            "duration": args.duration,
            "variations": list(plants),
            "gripper": {**dataclasses.asdict(chosen), "finger_mass": masses},
        }
        folder.unseal()  # stopping while writing leaves no manifest, never a mix
        folder.write_config(yaml.safe_dump(config, sort_keys=False))
        folder.write_table(CROSSVAL_FILE, json.dumps({"rows": rows}, indent=1) + "\n")
        folder.write_manifest([CONFIG, CROSSVAL_FILE])
    if args.json:
        print(json.dumps({"rows": rows}))
    else:
        print(f"written to {folder.file(CROSSVAL_FILE)}")
    return 0
