"""``slipmj run``: an experiment file into a run folder, resumably, with a progress bar."""

from __future__ import annotations

from slipmj.cli.options import add_force_option, add_scene_option, positive_int
from slipmj.cli.progress import ProgressBar
from slipmj.core.budget import format_bytes, format_seconds
from slipmj.experiments import schema
from slipmj.experiments.folder_names import variant_of
from slipmj.experiments.plan import with_absolute_paths
from slipmj.experiments.runner import estimate, run_experiment


def register(sub) -> None:
    p = sub.add_parser("run", help="run an experiment file (experiments/*.yaml)")
    p.add_argument("file", metavar="FILE.yaml", help="experiment file")
    p.add_argument(
        "--out",
        metavar="DIR",
        help="run folder (default runs/<name>_<backend>, with a suffix naming the --set "
        "overrides that change the file, e.g. runs/fig08_mpi_pareto_1d_method-search; a "
        "default folder holding a run of other settings is refused, one named here is "
        "replaced)",
    )
    p.add_argument(
        "--set",
        dest="overrides",
        metavar="KEY=VALUE",
        action="append",
        default=[],
        help="override a key by its dotted path, e.g. sweep.kp.num=5 or "
        "backend=mujoco (repeatable)",
    )
    add_scene_option(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--no-figures", action="store_true", help="tables only")
    p.add_argument(
        "--wait",
        action="store_true",
        help="if another run is writing the run folder, wait for it to end (default: refuse)",
    )
    cluster = p.add_mutually_exclusive_group()
    cluster.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="compute the chunks on this Dask scheduler's workers, e.g. "
        "tcp://10.0.0.5:8786 (needs slipmj[distributed])",
    )
    cluster.add_argument(
        "--workers",
        type=positive_int,
        metavar="N",
        help="compute the chunks on N local Dask worker processes",
    )
    p.add_argument(
        "--estimate",
        action="store_true",
        help="print what the run would cost (time, memory, disk; MuJoCo's step cost "
        "measured on this machine) and compute nothing",
    )
    add_force_option(p)
    p.set_defaults(func=run)


def run(args) -> int:
    overrides = list(args.overrides)
    if args.scene is not None:  # the same as --set scene=...; checked with the file
        overrides.append(f"scene={args.scene}")
    exp = schema.load(args.file, overrides)
    if args.estimate:
        return _print_estimate(exp)
    variant = variant_of(args.file, overrides, exp) if args.out is None else ""
    pool = None
    if args.scheduler or args.workers:
        from slipmj.experiments.pool import DaskPool

        pool = DaskPool(address=args.scheduler, workers=args.workers)
    try:
        if pool is not None and not args.quiet:
            print(f"{exp.name}: chunks on {pool.describe()}")
        # the run counts its own work (its plan): the bar takes the total from it
        with ProgressBar(label=exp.name, enabled=False if args.quiet else None) as bar:
            outcome = run_experiment(
                exp,
                args.out,
                progress=bar.update,
                figures=not args.no_figures,
                force=args.force,
                wait=args.wait,
                pool=pool,
                variant=variant,
            )
    finally:
        if pool is not None:
            pool.close()
    again = (
        f" ({outcome.rejected} of them replacing stored chunks that did not verify)"
        if outcome.rejected
        else ""
    )
    unit = "search batch(es)" if exp.sweep.method.value == "search" else "chunk(s)"
    print(
        f"{exp.name}: {outcome.computed} {unit} computed{again}, {outcome.reused} reused, "
        f"{outcome.seconds:.1f} s -> {outcome.out_dir}"
    )
    return 0


def _print_estimate(exp) -> int:
    est = estimate(with_absolute_paths(exp), calibrate=True)
    print(
        f"{exp.name}: about {format_seconds(est.seconds)} of computing, "
        f"{format_bytes(est.memory_bytes)} of memory and {format_bytes(est.disk_bytes)} "
        f"on disk, from nothing: {est.what.rstrip(',')}"
    )
    return 0
