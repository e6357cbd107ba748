"""``slipmj scenes``: the shipped MuJoCo scenes, one line each (docs/scenes.md)."""

from __future__ import annotations


def register(sub) -> None:
    p = sub.add_parser("scenes", help="list the shipped MuJoCo scenes (for --scene)")
    p.add_argument("scene", nargs="*", metavar="NAME|FILE",
                   help="describe these scenes instead (short names or description files)")
    p.set_defaults(func=run)


def run(args) -> int:
    from slipmj.gripper import scene as sc

    names = args.scene or list(sc.shipped())
    for name in names:
        print(sc.summary(sc.resolve(name)), flush=True)
    return 0
