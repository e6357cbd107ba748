"""The ``slipmj`` command line: one module per subcommand, on top of everything else.

This package alone turns errors into messages and exit codes. Every error is one line on
stderr, ``slipmj <command>: error: <what>: <why>``:

* bad arguments, bad experiment files, damaged or unwritable files, a run folder in
  use, work past a size or time limit (``--force`` lifts it), anything a user can fix:
  exit status 2;
* a simulation that blew up: exit status 1;
* Ctrl-C: ``slipmj: interrupted``, exit status 130 (finished chunks stay stored);
* a closed pipe (``slipmj feasible ... | head -1``): quietly, exit status 141;
* an error slipmj did not foresee (a bug): ``unexpected error: <Type>: <what>``, exit
  status 2, never a traceback.

An error's text from elsewhere (MuJoCo, a user's controller) is folded into one line.
``--debug`` (anywhere on the command line) or ``SLIPMJ_DEBUG=1`` prints the traceback
before the line.

Warnings (``warnings.warn`` in the domain) print as ``slipmj <command>: warning: ...``.
"""

from __future__ import annotations

import argparse
import os
import sys
import traceback
import warnings

from slipmj import allocator
from slipmj.cli import (
    bench,
    crossval,
    feasible,
    importing,
    ladder,
    quickstart,
    render,
    report,
    robust,
    run,
    scenes,
    simulate,
    supervise,
)
from slipmj.cli.options import Parser, UsageError
from slipmj.errors import LimitError, SimulationError, SlipmjError, one_line

#: The subcommands, in the order ``slipmj --help`` lists them.
COMMANDS = (
    quickstart,
    simulate,
    run,
    feasible,
    report,
    render,
    crossval,
    bench,
    scenes,
    importing,
    robust,
    ladder,
)


def build_parser() -> Parser:
    parser = Parser(
        prog="slipmj",
        description="Slip-suppression grip control (PI and "
        "monotonic PI) in an exact 1-D Coulomb model and in MuJoCo.",
    )
    parser.add_argument(
        "--debug",
        action="store_true",
        help="on an error, also print its traceback (or set SLIPMJ_DEBUG=1)",
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for command in COMMANDS:
        command.register(sub)
    for p in _subparsers(parser):  # also after the subcommand; SUPPRESS keeps the top's
        p.add_argument(
            "--debug", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS
        )
    return parser


def _subparsers(parser: argparse.ArgumentParser):
    """Every subcommand's parser below ``parser`` (``slipmj ladder report``'s too)."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for p in action.choices.values():
                yield p
                yield from _subparsers(p)


def command_name(args) -> str:
    """``slipmj simulate``, ``slipmj ladder report``: what a message names."""
    words = [getattr(args, k, None) for k in ("command", "subcommand")]
    return " ".join(["slipmj", *(w for w in words if w)])


def debugging(argv) -> bool:
    """--debug anywhere in ``argv``, or SLIPMJ_DEBUG set to anything but "", "0"."""
    args = sys.argv[1:] if argv is None else list(argv)
    return "--debug" in args or os.environ.get("SLIPMJ_DEBUG", "") not in ("", "0")


def describe_os_error(err: OSError) -> str:
    """``PATH: reason`` for a failed file operation."""
    where = err.filename if err.filename is not None else ""
    if err.filename2 is not None:
        where = f"{where} -> {err.filename2}"
    reason = err.strerror or str(err)
    return f"{where}: {reason}" if where else reason


def main(argv=None) -> int:
    """The command line: ``argv`` (None: this process's own, ``sys.argv[1:]``, then run
    under :func:`slipmj.cli.supervise.supervised`, so that no code it runs can make it
    end with status 0 without finishing). Returns the exit status."""
    if argv is None and supervise.available():
        words = [a for a in sys.argv[1:] if not a.startswith("-")]
        prog = f"slipmj {words[0]}" if words else "slipmj"
        return supervise.supervised(lambda: _main(None), prog)
    return _main(argv)


def _main(argv) -> int:
    prog = "slipmj"
    debug = debugging(argv)
    allocator.keep_freed_memory()  # fewer page faults in the solvers (slipmj.allocator)

    def show_warning(message, category, filename, lineno, file=None, line=None):
        print(f"{prog}: warning: {one_line(message)}", file=sys.stderr)

    def fail(text: str, status: int, err: BaseException) -> int:
        if debug:
            traceback.print_exception(err, file=sys.stderr)
        print(f"{prog}: error: {one_line(text)}", file=sys.stderr)
        return status

    try:
        with supervise.private_stdout(), warnings.catch_warnings():
            warnings.showwarning = show_warning
            args = build_parser().parse_args(argv)
            prog = args.prog = command_name(args)
            try:
                status = args.func(args)
            except SystemExit as err:  # deep inside a command (--help's exit is parse_args')
                return fail(
                    f"unexpected exit (sys.exit({err.code!r})) before the command finished", 2, err
                )
            # A reader that went away shows here, inside the handlers below, and not as
            # a traceback from Python's own flush at exit.
            sys.stdout.flush()
            return status
    except UsageError as err:
        print(one_line(err), file=sys.stderr)
        return 2
    except SimulationError as err:
        return fail(str(err), 1, err)
    except BrokenPipeError:
        # The reader went away (``| head``): say nothing more, and keep Python's own
        # flush at exit from failing on the closed stdout.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141
    except LimitError as err:
        return fail(f"{err}; --force runs it anyway", 2, err)
    except SlipmjError as err:
        return fail(str(err), 2, err)
    except MemoryError as err:
        return fail(
            "out of memory (the estimate was too low): use a smaller grid, a shorter "
            "run or a larger step",
            2,
            err,
        )
    except UnicodeDecodeError as err:
        return fail(f"not UTF-8 text ({err.reason} at byte {err.start})", 2, err)
    except OSError as err:
        return fail(describe_os_error(err), 2, err)
    except KeyboardInterrupt:
        print("slipmj: interrupted", file=sys.stderr)
        return 130
    except Exception as err:  # noqa: BLE001 - the last guard: one line, never a traceback
        if type(err).__name__ == "FatalError" and type(err).__module__.startswith("mujoco"):
            # MuJoCo's own mju_error (it stops the physics), not a bug in slipmj's Python
            return fail(f"MuJoCo stopped with an error: {err}", 1, err)
        return fail(
            f"unexpected error: {type(err).__name__}: {err} (a bug in slipmj or "
            "below it; --debug shows where)",
            2,
            err,
        )


if __name__ == "__main__":
    sys.exit(main())
