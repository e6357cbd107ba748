"""``slipmj import``: a gripper MJCF as published, made a slipmj scene (docs/menagerie.md)."""

from __future__ import annotations

from slipmj.cli.options import positive


def register(sub) -> None:
    p = sub.add_parser(
        "import",
        help="wrap a gripper MJCF as published (e.g. from MuJoCo Menagerie) into a scene",
        description=(
            "Reads a gripper MJCF as published (meshdir, default classes, unnamed geoms, "
            "position servos), lists its actuators and the geoms that could be pads, and "
            "writes OUT/scene.xml (a wrapper that attaches the file as it is and adds the "
            "held object, its joint, the grasp keyframe, sensors and cameras) and "
            "OUT/scene.yaml (its description). The gripper's file is neither copied nor "
            "changed. Then: slipmj scenes OUT/scene.yaml."
        ),
    )
    p.add_argument("gripper", metavar="GRIPPER.xml", help="the gripper's MJCF file")
    p.add_argument(
        "--out", required=True, metavar="DIR", help="folder for scene.xml and scene.yaml"
    )
    p.add_argument(
        "--name",
        default=None,
        help="the scene's short name (lower case, digits, - and _; default: the folder's name)",
    )
    p.add_argument(
        "--width",
        type=positive,
        default=None,
        metavar="M",
        help="the held object's width between the pads, m (default: half the open gap)",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    import pathlib
    import re

    from slipmj.errors import InputError
    from slipmj.gripper import importer

    out = pathlib.Path(args.out)
    name = args.name or re.sub(r"[^a-z0-9_-]+", "-", out.resolve().name.lower()).strip("-_")
    if not re.fullmatch(r"[a-z0-9][a-z0-9_-]*", name or ""):
        raise InputError(f"--name: expected lower case letters, digits, - and _, got {name!r}")
    importer.check_out(out)  # before the work: a user's own scene files are not replaced
    plan = importer.inspect(args.gripper, width=args.width)
    for line in importer.write(plan, out, name):
        print(line, flush=True)
    return 0
