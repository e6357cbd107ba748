"""The ``slipmj`` command line.

Every subcommand reports bad input as one line on stderr (``slipmj <cmd>: error: ...``)
and exits with status 2; a failed simulation exits with status 1.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

from slipmj.plant import DEFAULT_NOISE_DT, NOMINAL_DURATION, Plant, PlantError


class UsageError(Exception):
    """Bad input from the user: printed as one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    """argparse, but errors are one line without the usage block."""

    def error(self, message):
        raise UsageError(f"{self.prog}: error: {message}")

    def parse_args(self, args=None, namespace=None):
        # Unknown options are reported by the subcommand that was given them.
        args, extra = self.parse_known_args(args, namespace)
        if extra:
            prog = f"slipmj {args.command}" if getattr(args, "command", None) else self.prog
            raise UsageError(f"{prog}: error: unrecognized arguments: {' '.join(extra)}")
        return args


def _number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def _nonnegative(text: str) -> float:
    value = _number(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text!r}")
    return value


def _positive(text: str) -> float:
    value = _number(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}")
    return value


#: Plant field -> command-line option, so errors name the option the user typed.
PLANT_OPTIONS = {
    "v0": "--v0",
    "mass": "--mass",
    "mu": "--mu",
    "mu_static": "--mu-static",
    "tau": "--tau",
    "noise_psd": "--noise-psd",
    "noise_dt": "--noise-dt",
    "disturbance": "--disturbance",
    "seed": "--seed",
    "gravity": "--gravity",
}


def add_plant_options(parser: argparse.ArgumentParser) -> None:
    """The plant options shared by ``simulate`` and ``render``."""
    d = Plant()
    g = parser.add_argument_group("plant (defaults: the paper's nominal values)")
    g.add_argument("--v0", type=_number, default=d.v0, help="initial slip velocity, m/s (%(default)s)")
    g.add_argument("--mass", type=_number, default=d.mass, help="body mass, kg (%(default)s)")
    g.add_argument("--mu", type=_number, default=d.mu, help="sliding friction coefficient (%(default)s)")
    g.add_argument("--mu-static", type=_number, default=d.mu_static,
                   help="static friction coefficient (%(default)s)")
    g.add_argument("--tau", type=_number, default=d.tau,
                   help="actuator time constant T_act, s; 0 = ideal actuator (%(default)s)")
    g.add_argument("--noise-psd", type=_number, default=d.noise_psd,
                   help="velocity-sensor noise PSD, (m/s)^2/Hz; paper: 1e-5, 1e-4 (%(default)s)")
    g.add_argument("--noise-dt", type=_number, default=DEFAULT_NOISE_DT,
                   help="noise sample time, s (%(default)s)")
    g.add_argument("--disturbance", type=_number, default=d.disturbance,
                   help="constant extra force along the slip, N (%(default)s)")
    g.add_argument("--gravity", type=_number, default=d.gravity, help="m/s^2 (%(default)s)")
    g.add_argument("--seed", type=int, default=d.seed, help="noise seed (%(default)s)")
    parser.add_argument("--duration", type=_positive, default=NOMINAL_DURATION,
                        help="run length, s (%(default)s)")


def plant_from_args(args) -> Plant:
    try:
        return Plant(**{field: getattr(args, field) for field in PLANT_OPTIONS})
    except PlantError as err:
        raise UsageError(f"{args.prog}: error: argument {PLANT_OPTIONS[err.key]}: {err.reason}") from None


def add_gain_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--controller", choices=["pi", "mpi"], default="mpi",
                        help="PI, or monotonic PI (%(default)s)")
    parser.add_argument("--kp", type=_nonnegative, default=20.0,
                        help="proportional gain K_P, N s/m (%(default)s)")
    parser.add_argument("--ki", type=_nonnegative, default=30.0,
                        help="integral gain K_I, N/m (%(default)s)")


def _cmd_simulate(args) -> int:
    from slipmj import backends
    from slipmj.closed_form import ClosedFormNotApplicable

    plant = plant_from_args(args)
    record = bool(args.plot)
    if args.view:
        if args.backend != "mujoco":
            raise UsageError(f"{args.prog}: error: argument --view: needs --backend mujoco")
        from slipmj import mujoco_sim

        result = mujoco_sim.view(args.controller, args.kp, args.ki, plant, args.duration,
                                 timestep=args.dt)
        print(json.dumps(result.summary(0)) if args.json else result.summary(0))
        return 0
    try:
        result = backends.simulate(
            args.backend, args.controller, args.kp, args.ki, plant, args.duration,
            record=record, method=args.method, dt=args.dt,
        )
    except ClosedFormNotApplicable as err:
        raise UsageError(f"{args.prog}: error: argument --method: {err}") from None
    if result.diverged[0]:
        print(f"{args.prog}: error: the simulation diverged (kp={args.kp:g}, ki={args.ki:g}); "
              "try a smaller --dt or smaller gains", file=sys.stderr)
        return 1
    summary = result.summary(0)
    summary["backend"] = args.backend
    summary["plant"] = {f: getattr(plant, f) for f in PLANT_OPTIONS}
    reference = None
    if args.plot:
        from slipmj import plotting

        runs = [("MuJoCo" if args.backend == "mujoco" else "1-D", result)]
        if args.backend == "mujoco":  # overlay the 1-D answer for the same gains and plant
            reference = backends.simulate("1d", args.controller, args.kp, args.ki, plant,
                                          args.duration, record=True)
            runs.append(("1-D", reference))
        title = f"{args.controller.upper()}, v0 = {plant.v0:g} m/s, m = {plant.mass:g} kg"
        plotting.plot_time_response(runs, args.plot, title=title)
        summary["plot"] = args.plot
    if args.json:
        print(json.dumps(summary))
    else:
        _print_summary(summary, reference)
    return 0


def _print_summary(s: dict, reference=None) -> None:
    stop = "never (still slipping at the end)" if s["stop_time"] is None else f"{s['stop_time']:.6g} s"
    lines = [
        f"{s['controller'].upper()} on the {s['backend']} model ({s['method']}), "
        f"K_P = {s['kp']:g} N s/m, K_I = {s['ki']:g} N/m, {s['duration']:g} s",
        f"  maximum normal force MNF  {s['mnf']:.6g} N",
        f"  total slip distance TSD   {s['tsd']:.6g} m",
        f"  stop time                 {stop}",
        f"  finite slip distance      {'yes' if s['finite_slip'] else 'no'}",
    ]
    for key, label, unit in (("mnf_command", "commanded MNF", "N"),
                             ("mnf_contact", "measured contact MNF", "N")):
        if s.get(key) is not None:
            lines.append(f"  {label:<25} {s[key]:.6g} {unit}")
    if s.get("dropped"):
        lines.append("  the body left the grasp: the numbers above are not meaningful")
    if reference is not None:
        lines.append(f"  1-D reference: MNF {reference.mnf[0]:.6g} N, TSD {reference.tsd[0]:.6g} m")
    if s.get("plot"):
        lines.append(f"  plot written to {s['plot']}")
    print("\n".join(lines))


def _cmd_bench(args) -> int:
    from slipmj import bench

    figures = bench.run(args)
    if args.json:
        print(json.dumps(figures))
    else:
        for key, value in figures.items():
            print(f"{key:32s} {value}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="slipmj", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("simulate", help="one run of PI or MPI; prints MNF, TSD, stop time")
    p.add_argument("--backend", choices=["1d", "mujoco"], default="1d", help="model (%(default)s)")
    add_gain_options(p)
    add_plant_options(p)
    p.add_argument("--method", choices=["auto", "closed-form", "integrator"], default="auto",
                   help="1-D only: exact closed form where it applies, else the integrator")
    p.add_argument("--dt", type=_positive, default=None,
                   help="integration step (1-D) or MuJoCo timestep, s")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", metavar="FILE.png", help="draw v, slip and f_n over time")
    p.add_argument("--view", action="store_true",
                   help="MuJoCo only: watch the run in MuJoCo's passive viewer (needs a display)")
    p.set_defaults(func=_cmd_simulate)

    p = sub.add_parser("bench", help="speed figures of both models")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--only", choices=["1d", "mujoco"], help="benchmark one model only")
    p.add_argument("--quick", action="store_true",
                   help="integrator on a strided grid instead of the full paper grid")
    p.add_argument("--nsim", type=int, default=1000, help="MuJoCo simulations per batch (%(default)s)")
    p.set_defaults(func=_cmd_bench)
    __import__("slipmj.experiment_runner").experiment_runner.register(sub)  # slipmj run
    __import__("slipmj.feasible").feasible.register(sub)  # slipmj feasible
    __import__("slipmj.report").report.register(sub)  # slipmj report
    __import__("slipmj.render").render.register(sub)  # slipmj render
    __import__("slipmj.crossval").crossval.register(sub)  # slipmj crossval
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        args.prog = f"slipmj {args.command}"
        return args.func(args)
    except UsageError as err:
        print(err, file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("slipmj: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
