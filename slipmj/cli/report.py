"""``slipmj report``: one self-contained HTML page of run folders."""

from __future__ import annotations

from pathlib import Path

from slipmj.analysis.report import build_html, find_runs, unique_runs
from slipmj.atomic import atomic_write, check_output_file
from slipmj.cli.options import UsageError
from slipmj.errors import OutputError


def register(sub) -> None:
    p = sub.add_parser("report", help="one self-contained HTML page of run folders")
    p.add_argument(
        "run_dirs",
        metavar="RUN_DIR",
        nargs="*",
        help="run folders (default: every folder in runs/)",
    )
    p.add_argument(
        "--out",
        metavar="FILE.html",
        help="output (default: RUN_DIR/report.html for one folder, else report.html)",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    dirs = [Path(d) for d in args.run_dirs] or find_runs()
    if not dirs:
        raise UsageError(f"{args.prog}: error: no run folders given and none found in runs/")
    out = (
        Path(args.out)
        if args.out
        else (dirs[0] / "report.html" if len(dirs) == 1 else Path("report.html"))
    )
    try:  # before reading every run: a page that cannot be written fails now
        check_output_file(out)
    except OutputError as err:
        if args.out:
            raise
        raise OutputError(f"{err}; write the page elsewhere with --out FILE.html") from None
    dirs = unique_runs(dirs)  # `slipmj report A A` is one run, one section
    page = build_html(dirs)
    atomic_write(out, page)
    n_sections = page.count('<h2 id="')
    print(f"report of {len(dirs)} run(s) in {n_sections} section(s) written to {out}")
    return 0
