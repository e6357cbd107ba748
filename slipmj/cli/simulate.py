"""``slipmj simulate``: one run of PI or MPI on either model; MNF, TSD, stop time."""

from __future__ import annotations

import dataclasses
import json

from slipmj import simulation
from slipmj.atomic import check_output_file
from slipmj.cli.options import (
    UsageError,
    add_force_option,
    add_gain_options,
    add_gripper_options,
    add_plant_options,
    add_scene_option,
    controller_from_args,
    gripper_from_args,
    plant_from_args,
    plant_option,
    positive,
)
from slipmj.core import budget
from slipmj.core.choices import Backend, Method
from slipmj.errors import NotApplicableError, SimulationError
from slipmj.gripper.settings import SETTINGS, GripperSettings


def register(sub) -> None:
    p = sub.add_parser("simulate", help="one run of PI or MPI; prints MNF, TSD, stop time")
    p.add_argument(
        "--backend", choices=[b.value for b in Backend], default="1d", help="model (%(default)s)"
    )
    add_gain_options(p)
    add_plant_options(p)
    p.add_argument(
        "--method",
        choices=[m.value for m in Method],
        default=None,
        help="1-D only: exact solver where it applies, else the integrator (auto)",
    )
    p.add_argument(
        "--dt", type=positive, default=None, help="integration step (1-D) or MuJoCo timestep, s"
    )
    add_scene_option(p)
    add_gripper_options(
        p, skip=("timestep",), title="MuJoCo gripper (needs --backend mujoco; the step is --dt)"
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", metavar="FILE.png", help="draw v, slip and f_n over time")
    p.add_argument(
        "--view",
        action="store_true",
        help="MuJoCo only: watch the run in MuJoCo's passive viewer (needs a display)",
    )
    add_force_option(p)
    p.set_defaults(func=run)


def _gripper(args) -> GripperSettings | None:
    """The gripper's settings from its options (None: the model's); MuJoCo only."""
    settings = gripper_from_args(args)
    if settings is not None and args.backend != "mujoco":
        given = next(n for n in SETTINGS if getattr(args, n, None) is not None)
        raise UsageError(
            f"{args.prog}: error: argument {plant_option(given)}: needs --backend mujoco"
        )
    return settings


def run(args) -> int:
    plant = plant_from_args(args)
    controller = controller_from_args(args)
    gripper = _gripper(args)
    if args.method is not None and args.backend != "1d":  # the mirror of --finger-mass's
        raise UsageError(
            f"{args.prog}: error: argument --method: needs --backend 1d (MuJoCo "
            "has one solver; its step is --dt)"
        )
    args.method = args.method or Method.AUTO.value
    if args.plot:  # before the run: a plot that cannot be written fails now, not after it
        from slipmj.figures.canvas import image_format

        check_output_file(args.plot)
        image_format(args.plot)
    if args.view:
        if args.backend != "mujoco":
            raise UsageError(f"{args.prog}: error: argument --view: needs --backend mujoco")
        from slipmj.gripper.viewer import view

        budget.check(
            simulation.estimate("mujoco", 1, plant, args.duration, dt=args.dt, gripper=gripper),
            force=args.force,
        )
        result = view(
            controller, args.kp, args.ki, plant, args.duration, timestep=args.dt, settings=gripper
        )
        print(json.dumps(result.summary(0)) if args.json else result.summary(0))
        return 0
    try:
        result = simulation.simulate(
            args.backend,
            controller,
            args.kp,
            args.ki,
            plant,
            args.duration,
            record=bool(args.plot),
            method=args.method,
            dt=args.dt,
            force=args.force,
            gripper=gripper,
        )
    except NotApplicableError as err:
        raise UsageError(f"{args.prog}: error: argument --method: {err}") from None
    if result.diverged[0]:
        raise SimulationError(
            f"the simulation diverged (kp={args.kp:g}, ki={args.ki:g}); "
            "try a smaller --dt or smaller gains"
        )
    summary = result.summary(0)
    summary["controller_label"] = controller.label
    if controller.params:
        summary["params"] = controller.params.thaw()
    summary["backend"] = args.backend
    if args.backend == "mujoco":
        summary["gripper"] = {
            k: result.extras[k] for k in ("finger_mass", "contact", "timestep", "scene")
        }
    summary["plant"] = dataclasses.asdict(plant)
    reference = None
    if args.plot:
        from slipmj.figures.runs import plot_time_response

        runs = [("MuJoCo" if args.backend == "mujoco" else "1-D", result)]
        if args.backend == "mujoco":  # overlay the 1-D answer for the same gains and plant
            reference = simulation.simulate(
                "1d",
                controller,
                args.kp,
                args.ki,
                plant,
                args.duration,
                record=True,
                force=args.force,
            )
            runs.append(("1-D", reference))
        from slipmj.figures import captions

        title = f"{controller.label}, " + captions.headline(plant)
        parts = [captions.plant([plant]), captions.actuator([plant]), captions.noise([plant])]
        if args.backend == "mujoco":  # which MuJoCo ran: its scene, contact mode and step
            used = summary.get("gripper", {})
            step = used.get("timestep")
            mujoco_is = (
                f"MuJoCo scene {used.get('scene', 'bar')}, contact mode "
                f"{used.get('contact', 'noslip')}, timestep "
                + (f"{float(step):g} s" if step is not None else "the scene's")
            )
            title += f" [{mujoco_is}]"
            parts.insert(0, mujoco_is + "; the 1-D model's answer beside it.")
        note = " ".join(parts)
        plot_time_response(runs, args.plot, title=title, note=note)
        summary["plot"] = args.plot
    if args.json:
        print(json.dumps(summary))
    else:
        print(format_summary(summary, reference))
    return 0


def format_summary(s: dict, reference=None) -> str:
    stop = (
        "never (still slipping at the end)" if s["stop_time"] is None else f"{s['stop_time']:.6g} s"
    )
    lines = [
        f"{s['controller_label']} on the {s['backend']} model ({s['method']}), "
        f"K_P = {s['kp']:g} N s/m, K_I = {s['ki']:g} N/m, {s['duration']:g} s",
        f"  maximum normal force MNF  {s['mnf']:.6g} N",
        f"  total slip distance TSD   {s['tsd']:.6g} m",
        f"  stop time                 {stop}",
        f"  finite slip distance      {'yes' if s['finite_slip'] else 'no'}",
    ]
    for key, label, unit in (
        ("mnf_command", "commanded MNF", "N"),
        ("mnf_contact", "measured contact MNF", "N"),
    ):
        if s.get(key) is not None:
            lines.append(f"  {label:<25} {s[key]:.6g} {unit}")
    if s.get("dropped"):
        lines.append("  the body left the grasp: the numbers above are not meaningful")
    if reference is not None:
        lines.append(f"  1-D reference: MNF {reference.mnf[0]:.6g} N, TSD {reference.tsd[0]:.6g} m")
    if s.get("plot"):
        lines.append(f"  plot written to {s['plot']}")
    return "\n".join(lines)
