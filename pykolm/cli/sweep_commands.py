"""``pykolm sweep`` and ``pykolm status``.

    pykolm sweep SWEEP.toml [-o DIR] [--workers K] [--threads-per-worker T]
                 [--scheduler ADDRESS] [--dry-run] [--no-progress]
    pykolm status DIR

``sweep`` runs every point of a sweep file (pykolm.study.sweep) on dask.distributed
(pykolm.study.runner) into DIR/runs/KEY/ and writes DIR/catalog.csv; run again, it
skips finished runs and resumes interrupted ones. ``--dry-run`` prints the
points, the particle-steps of each and the estimated time, and runs nothing.
``status`` prints the counts by status, the failures, the damaged run folders
(whose point.json cannot be read), the time left and the sweep files run
into DIR.

The conventions are pykolm.cli's: one-line errors, exit status 0 (every run
done; for ``status``: no damaged run folder), 1 (some run failed: ``pykolm
status DIR`` lists them; for ``status``: a run folder is damaged), 2 (bad input,
before anything runs), 130 (interrupted, SIGTERM included: the same command
continues).
"""
from pathlib import Path

from .common import CLIError, error, integer


def add_commands(subparsers):
    """Add the ``sweep`` and ``status`` sub-commands to `subparsers` (of pykolm's parser)."""
    p = subparsers.add_parser(
        "sweep", help="run the points of a sweep file on dask.distributed, resumably",
        description="Run every point of SWEEP.toml (a [base] config with its kind, [grid] and "
                    "[zip] axes, or [[part]] tables of them) in DIR/runs/KEY/, KEY a hash of the "
                    "point's config; finished runs are skipped, interrupted ones resumed. See "
                    "docs/sweeps.md.")
    p.add_argument("sweep_file", metavar="SWEEP.toml", help="the sweep file")
    p.add_argument("--output", "-o", metavar="DIR",
                   help="sweep directory (default: the sweep file's path without .toml)")
    p.add_argument("--workers", type=integer, metavar="K",
                   help="worker processes of the local cluster (default: cores / threads per worker)")
    p.add_argument("--threads-per-worker", type=integer, metavar="T",
                   help="OpenMP threads of each run (default: cores / workers, 1 if neither is given)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="run on the workers of this running dask scheduler (tcp://HOST:PORT) "
                        "instead of a local cluster")
    p.add_argument("--dry-run", action="store_true",
                   help="print the points, their particle-steps and the estimated time; run nothing")
    p.add_argument("--no-progress", dest="progress", action="store_false", help="no progress bar")
    p.set_defaults(handler=run_sweep_command)

    p = subparsers.add_parser(
        "status", help="counts by status, failures and time left of a sweep directory",
        description="Read DIR/runs/*/ and print how many runs are done, failed, running, "
                    "pending and damaged (a run folder whose point.json cannot be read), each "
                    "failure's error, each damaged folder, the time left at the finished runs' "
                    "rate and how many sweep files DIR holds; exit status 1 if a folder is damaged.")
    p.add_argument("directory", metavar="DIR", help="a sweep directory (pykolm sweep -o DIR)")
    p.set_defaults(handler=status_command)


def _at_least_one(option, value):
    if value is not None and value < 1:
        raise CLIError(f"{option} {value} is invalid: expected an integer >= 1")


def sweep_directory(args):
    if args.output is not None:
        return Path(args.output)
    path = Path(args.sweep_file)
    return path.with_suffix("") if path.suffix == ".toml" else path.with_name(path.name + ".sweep")


def run_sweep_command(args):
    """The handler of ``pykolm sweep``; returns the exit status."""
    from ..study import catalog, runner
    from ..study.sweep import load_sweep_file

    _at_least_one("--workers", args.workers)
    _at_least_one("--threads-per-worker", args.threads_per_worker)
    if args.scheduler is not None and args.workers is not None:
        raise CLIError("--workers is the local cluster's: with --scheduler the scheduler's "
                       "workers run the sweep")
    sweep = load_sweep_file(args.sweep_file)
    directory = sweep_directory(args)
    if directory.exists() and not directory.is_dir():
        raise CLIError(f"sweep directory {str(directory)!r} is a file")
    if args.dry_run:
        print(dry_run_report(sweep, directory, args))
        return 0
    try:
        outcome = runner.run_sweep(sweep, directory, workers=args.workers,
                                  threads_per_worker=args.threads_per_worker,
                                  scheduler=args.scheduler, progress=args.progress)
    except KeyboardInterrupt:
        error(f"interrupted: the runs' checkpoints are kept; run the same command again to "
               f"continue (pykolm status {directory} shows where it is)")
        return 130
    counts = outcome.counts
    print(f"sweep {directory}: {len(sweep.points)} points: "
          + ", ".join(f"{counts[s]} {s}" for s in catalog.STATUSES if counts[s] or s == "done")
          + f" ({outcome.ran} run now); catalogue {', '.join(map(str, outcome.catalog))}")
    for key, message in outcome.failures:
        print(f"  failed {key}: {message}")
    return 1 if outcome.failures else 0


def dry_run_report(sweep, directory, args):
    """The table ``--dry-run`` prints: each point with its kind, status in
    `directory`, particle-steps and estimated time, and the totals."""
    from ..study import catalog, runner
    from ..study.sweep import KINDS

    points = sweep.points
    heaviest = max(points, key=lambda p: p.particle_steps)
    rate = runner.calibrate(phi=heaviest.config.get("phi", 0.82))
    if args.scheduler is None:
        workers, threads = runner.plan_workers(args.workers, args.threads_per_worker)
        slots = f"{workers} worker{'s' if workers != 1 else ''} x {threads} thread{'s' if threads != 1 else ''}"
    else:
        workers, threads = None, args.threads_per_worker or 1
        slots = f"the workers of {args.scheduler}"
    lines = [f"{len(points)} points -> {directory}/runs/KEY",
             f"  {'key':<16}  {'kind':<10}  {'status':<7}  {'particle-steps':>14}  {'est. CPU':>9}  point"]
    left = 0.0
    total_cpu = 0.0
    for p in points:
        status = catalog.run_status(directory / catalog.RUNS / p.key, KINDS[p.kind])
        cpu = rate.seconds(p.particle_steps, threads) * threads
        total_cpu += cpu
        if status != "done":
            left += rate.seconds(p.particle_steps, threads)
        lines.append(f"  {p.key:<16}  {p.kind:<10}  {status:<7}  {p.particle_steps:>14.4g}  "
                     f"{catalog.format_seconds(cpu):>9}  {p.describe()}")
    wall = f"about {catalog.format_seconds(left / workers)}" if workers else "unknown"
    lines.append(f"total {sum(p.particle_steps for p in points):.4g} particle-steps, estimated CPU "
                 f"time {catalog.format_seconds(total_cpu)}; what is left takes {wall} on {slots}")
    lines.append(f"  rate: {rate.per_particle_step * 1e9:.3g} ns per particle-step and "
                 f"{rate.per_run:.2g} s per run, {rate.how}")
    return "\n".join(lines)


def status_command(args):
    """The handler of ``pykolm status``; returns the exit status."""
    from ..study import catalog

    directory = Path(args.directory)
    if not (directory / catalog.RUNS).is_dir():
        raise CLIError(f"{str(directory)!r} is not a sweep directory (it has no {catalog.RUNS}/)")
    print(catalog.summarize(directory))
    return 1 if catalog.damaged_runs(directory) else 0
