"""Pieces every ``slipmj`` subcommand shares: the parser class, number types, and the
plant, gripper and gain options (made from the plant's and the gripper settings' own
field descriptions, :mod:`slipmj.core.quantity`)."""

from __future__ import annotations

import argparse
import dataclasses
import math

from slipmj.core.controllers import Controller
from slipmj.core.plant import NOMINAL_DURATION, Plant, quantity
from slipmj.core.quantity import Quantity
from slipmj.core.user_controllers import load_class
from slipmj.errors import FieldError, InputError, PlantError
from slipmj.gripper.settings import SETTINGS, GripperSettings
from slipmj.safe_input import BoundedLoader, Refused


class UsageError(Exception):
    """Bad command-line input: printed as one line, exit status 2."""


class Parser(argparse.ArgumentParser):
    """argparse, but errors are one line without the usage block."""

    def error(self, message):
        raise UsageError(f"{self.prog}: error: {message}")

    def parse_args(self, args=None, namespace=None):
        # Unknown options are reported by the subcommand that was given them.
        args, extra = self.parse_known_args(args, namespace)
        if extra:
            words = [getattr(args, k, None) for k in ("command", "subcommand")]
            prog = " ".join(["slipmj", *(w for w in words if w)]) if words[0] else self.prog
            raise UsageError(f"{prog}: error: unrecognized arguments: {' '.join(extra)}")
        return args


def number(text: str) -> float:
    """argparse type: a finite float."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def nonnegative(text: str) -> float:
    """argparse type: a finite float >= 0."""
    value = number(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text!r}")
    return value


def positive(text: str) -> float:
    """argparse type: a finite float > 0."""
    value = number(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}")
    return value


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}")
    return value


def plant_option(field: str) -> str:
    """The command-line option of a plant field or gripper setting ``field``
    (``mu_static`` -> ``--mu-static``)."""
    return "--" + field.replace("_", "-")


def _metavar(q: Quantity) -> str | None:
    """``KG``, ``N/M``, ``NS/M`` from the unit (None for names: argparse lists them)."""
    if q.choices:
        return None
    return (q.unit.upper().replace(" ", "") or "VALUE") if not q.text else "NAME|FILE"


def add_plant_options(parser: argparse.ArgumentParser) -> None:
    """One option per plant field (defaults: the paper's nominal plant), and --duration."""
    g = parser.add_argument_group("plant (defaults: the paper's nominal values)")
    for f in dataclasses.fields(Plant):
        q = quantity(f.name)
        unit = f", {q.unit}" if q.unit else ""
        kind = {"choices": q.choices} if q.choices else {"type": int if q.integer else number}
        g.add_argument(
            plant_option(f.name),
            dest=f.name,
            default=f.default,
            help=f"{q.help}{unit} (%(default)s)",
            **kind,
        )
    parser.add_argument(
        "--duration", type=positive, default=NOMINAL_DURATION, help="run length, s (%(default)s)"
    )


def plant_from_args(args) -> Plant:
    """The Plant of the plant options; a bad value names the option the user typed."""
    try:
        return Plant(**{f.name: getattr(args, f.name) for f in dataclasses.fields(Plant)})
    except PlantError as err:
        raise UsageError(
            f"{args.prog}: error: argument {plant_option(err.key)}: {err.reason}"
        ) from None


def add_gripper_options(
    parser: argparse.ArgumentParser, *, skip=(), several=(), title: str | None = None
) -> None:
    """One option per gripper setting (:data:`slipmj.gripper.settings.SETTINGS`, the one
    definition), but the scene (:func:`add_scene_option`) and those in ``skip``; each
    defaults to None (the setting's own default). ``several``: settings that take one or
    more values (``--finger-mass 0.01 0.05``)."""
    g = parser.add_argument_group(title or "MuJoCo gripper (docs/ladder-physics.md)")
    default = GripperSettings()
    for name, q in SETTINGS.items():
        if name == "scene" or name in skip:
            continue
        unit = f", {q.unit}" if q.unit else ""
        shown = getattr(default, name)
        kind = {"choices": q.choices} if q.choices else {"type": int if q.integer else number}
        g.add_argument(
            plant_option(name),
            dest=name,
            default=None,
            nargs="+" if name in several else None,
            metavar=_metavar(q),
            help=f"{q.help}{unit} (default: {q.none if shown is None else shown})",
            **kind,
        )


def gripper_from_args(args, **given) -> GripperSettings | None:
    """The GripperSettings of the gripper options the user gave, with ``given`` (a
    setting's value by name; a --scene is made absolute, :func:`scene_from_args`), or
    None where neither gives any; a bad value names the option the user typed."""
    chosen = {n: getattr(args, n) for n in SETTINGS if getattr(args, n, None) is not None}
    if "scene" in chosen:
        chosen["scene"] = scene_from_args(args)
    chosen.update(given)
    if not chosen:
        return None
    try:
        return GripperSettings(**chosen)
    except FieldError as err:
        raise UsageError(
            f"{args.prog}: error: argument {plant_option(err.key)}: {err.reason}"
        ) from None


def controller_from_args(args):
    """The controller of ``--controller`` and ``--param``; a bad one names the option."""
    import yaml

    params = {}
    for text in args.params:
        key, sep, value = text.partition("=")
        if not sep or not key.strip():
            raise UsageError(
                f"{args.prog}: error: argument --param: expected KEY=VALUE, got {text!r}"
            )
        try:
            params[key.strip()] = yaml.load(value, Loader=BoundedLoader)  # noqa: S506 - safe
        except Refused as err:
            raise UsageError(
                f"{args.prog}: error: argument --param: {key.strip()}: {err.reason}"
            ) from None
        except yaml.YAMLError:
            params[key.strip()] = value
    try:
        controller = Controller(args.controller, params)
        if not controller.builtin:
            load_class(controller.name)
    except InputError as err:
        raise UsageError(
            f"{args.prog}: error: argument --controller: {str(err).removeprefix('controller: ')}"
        ) from None
    return controller


def add_gain_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--controller",
        default="mpi",
        metavar="NAME",
        help="pi, mpi (monotonic PI), or a user's controller class "
        "path/to/file.py:ClassName or package.module:ClassName "
        "(%(default)s)",
    )
    parser.add_argument(
        "--param",
        dest="params",
        metavar="KEY=VALUE",
        action="append",
        default=[],
        help="keyword argument of a user's controller class, the value read as YAML (repeatable)",
    )
    parser.add_argument(
        "--kp", type=nonnegative, default=20.0, help="proportional gain K_P, N s/m (%(default)s)"
    )
    parser.add_argument(
        "--ki", type=nonnegative, default=30.0, help="integral gain K_I, N/m (%(default)s)"
    )


def add_force_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--force",
        action="store_true",
        help="run even past the size and time limits (slipmj refuses work "
        "estimated to need over half this machine's memory, more than "
        "2 days, or more disk than is free)",
    )


def add_scene_option(parser: argparse.ArgumentParser) -> None:
    """``--scene NAME|FILE``: a shipped scene's short name (``slipmj scenes``) or a scene
    description / its MJCF (MuJoCo only)."""
    q = SETTINGS["scene"]
    parser.add_argument(
        "--scene",
        default=None,
        metavar=_metavar(q),
        help=f"MuJoCo only: {q.help} (default: {GripperSettings().scene})",
    )


def scene_from_args(args) -> str | None:
    """The --scene value, checked now (one line naming the file and entry) and made
    absolute where it is a file, or None."""
    if getattr(args, "scene", None) is None:
        return None
    from pathlib import Path

    from slipmj.gripper import scene as sc

    scene = sc.resolve(args.scene)  # raises SceneError, one line
    return scene.name if args.scene in sc.shipped() else str(Path(args.scene).resolve())
