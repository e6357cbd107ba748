"""``slipmj scenes``: the shipped MuJoCo scenes, one line each (docs/scenes.md)."""

from __future__ import annotations


def register(sub) -> None:
    p = sub.add_parser("scenes", help="list the shipped MuJoCo scenes (for --scene)")
    p.add_argument(
        "scene",
        nargs="*",
        metavar="NAME|FILE",
        help="describe these scenes instead (short names or description files)",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    from slipmj.gripper import scene as sc

    names = args.scene or list(sc.shipped())
    for name in names:
        print(summary(sc.resolve(name)), flush=True)
    return 0


def summary(scene) -> str:
    """One line for ``slipmj scenes``: short name, gripper, held object and joint, contact
    and sensing settings."""
    import mujoco

    from slipmj.gripper import model as mm

    d = scene.description
    loaded = mm.load(scene=scene)
    model, index = loaded.model, loaded.index
    joint = "free" if index.free else "slide"
    kinds = sorted(
        {mujoco.mjtGeom(int(model.geom_type[g])).name[7:].lower() for g in index.object_geoms}
    )
    solver = scene.solver("noslip")
    stuck = f", stuck {solver.impratio_stuck:g}" if solver.impratio_stuck else ""
    counts = index.contact_points
    return (
        f"{d.name:<13} {d.gripper}; object {d.object.body!r} ({'/'.join(kinds)}, {joint} "
        f"joint, slip {_vec(index.direction)}, usable {index.usable_slip:.3f} m); "
        f"contacts {d.contacts} ({'+'.join(str(c) for c in counts)} points, "
        f"{model.opt.cone and 'elliptic' or 'pyramidal'} cone, impratio "
        f"{solver.impratio:g}{stuck}, noslip {solver.noslip_iterations}, friction across "
        f"slip {d.cross_slip_friction}); grip {_grip(index)}; fingers "
        f"{'/'.join(f'{1e3 * m:.4g}' for m in sorted(set(index.finger_masses)))} g "
        "(the model's own); "
        f"sensing: {'free-joint velocity' if index.free else 'slide qvel'} along the slip, "
        "pad netforce sensors"
        + (
            f", {len(index.tactile)} tactile sensors "
            f"({'+'.join(str(c) for _, c in index.tactile)} taxels)"
            if index.tactile
            else ""
        )
    )


def _grip(index) -> str:
    """The grip actuators, how each is driven, and the force map where it is not the
    identity (the pads' force per unit of actuator force, the springs' offset)."""
    d = index.scene.description
    parts = [
        f"{e.actuator} ({law.describe()}; drive {e.drive})" for e, law in zip(d.grip, index.laws)
    ]
    text = " + ".join(parts)
    if index.mapped:
        computed = index.computed_map
        gains = "/".join(f"{g:.5g}" for g in computed.effort_gain)
        text += (
            f", pads press {gains} N per unit of force + {computed.offset:.4g} N, "
            f"{index.grip_min:.4g}..{index.grip_max:.4g} N"
        )
    return text


def _vec(v) -> str:
    return "[" + " ".join(f"{x:g}" for x in v) + "]"
