"""The ``slipmj`` command line: one module per subcommand, on top of everything else.

This package alone turns errors into messages and exit codes. Every error is one line on
stderr, ``slipmj <command>: error: <what>: <why>``:

* bad arguments, bad experiment files, damaged or unwritable files, a run folder in
  use, work past a size or time limit (``--force`` lifts it), anything a user can fix:
  exit status 2;
* a simulation that blew up: exit status 1;
* Ctrl-C: ``slipmj: interrupted``, exit status 130 (finished chunks stay stored);
* a closed pipe (``slipmj feasible ... | head -1``): quietly, exit status 141.

Warnings (``warnings.warn`` in the domain) print as ``slipmj <command>: warning: ...``.
"""

from __future__ import annotations

import os
import sys
import warnings

from slipmj.cli import (
    bench,
    crossval,
    feasible,
    quickstart,
    render,
    report,
    run,
    scenes,
    simulate,
)
from slipmj.cli.options import Parser, UsageError
from slipmj.errors import LimitError, SimulationError, SlipmjError

#: The subcommands, in the order ``slipmj --help`` lists them.
COMMANDS = (quickstart, simulate, run, feasible, report, render, crossval, bench, scenes)


def build_parser() -> Parser:
    parser = Parser(prog="slipmj", description="Slip-suppression grip control (PI and "
                    "monotonic PI) in an exact 1-D Coulomb model and in MuJoCo.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for command in COMMANDS:
        command.register(sub)
    return parser


def describe_os_error(err: OSError) -> str:
    """``PATH: reason`` for a failed file operation."""
    where = err.filename if err.filename is not None else ""
    if err.filename2 is not None:
        where = f"{where} -> {err.filename2}"
    reason = err.strerror or str(err)
    return f"{where}: {reason}" if where else reason


def main(argv=None) -> int:
    prog = "slipmj"

    def show_warning(message, category, filename, lineno, file=None, line=None):
        print(f"{prog}: warning: {message}", file=sys.stderr)

    try:
        with warnings.catch_warnings():
            warnings.showwarning = show_warning
            args = build_parser().parse_args(argv)
            prog = args.prog = f"slipmj {args.command}"
            status = args.func(args)
            # A reader that went away shows here, inside the handlers below, and not as
            # a traceback from Python's own flush at exit.
            sys.stdout.flush()
            return status
    except UsageError as err:
        print(err, file=sys.stderr)
        return 2
    except SimulationError as err:
        print(f"{prog}: error: {err}", file=sys.stderr)
        return 1
    except BrokenPipeError:
        # The reader went away (``| head``): say nothing more, and keep Python's own
        # flush at exit from failing on the closed stdout.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141
    except LimitError as err:
        print(f"{prog}: error: {err}; --force runs it anyway", file=sys.stderr)
        return 2
    except SlipmjError as err:
        print(f"{prog}: error: {err}", file=sys.stderr)
        return 2
    except MemoryError:
        print(f"{prog}: error: out of memory (the estimate was too low): use a smaller grid, "
              "a shorter run or a larger step", file=sys.stderr)
        return 2
    except UnicodeDecodeError as err:
        print(f"{prog}: error: not UTF-8 text ({err.reason} at byte {err.start})",
              file=sys.stderr)
        return 2
    except OSError as err:
        print(f"{prog}: error: {describe_os_error(err)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("slipmj: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
