"""The reproduction of Saitoh & Tighe, PRL 122, 188001 (2019) as one command.

    python examples/reproduce_paper/run.py --scale laptop|paper [-o DIR] [--workers K]
                                           [--scheduler ADDRESS] [--dry-run]

runs, in order, stopping at the first that fails with its exit status:

    pykolm sweep SCALE.toml -o DIR [--workers K] [--scheduler ADDRESS]
    pykolm calibrate DIR -o DIR/law.json
    pykolm analyze DIR --law DIR/law.json --accept-rejected-law
    python examples/reproduce_paper/report.py DIR

DIR defaults to `reproduction` (laptop) or `paper`; the report goes to
docs/REPRODUCTION.md. The data reject Eq. (1) at the precision of the shear runs (chi2/dof
of order 10), hence `--accept-rejected-law` (docs/REPRODUCTION.md says why). Running it
again resumes: the sweep skips finished runs and continues interrupted ones from their
checkpoints; calibration, analysis and report are redone, from the same files to the same
tables. `--dry-run` prints the sweep's points and cost and the commands, and runs nothing.
"""
import argparse
import importlib.util
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
SCALES = ("laptop", "paper")
DEFAULT_OUTPUT = {"laptop": "reproduction", "paper": "paper"}


def steps(sweep_file, directory, *, workers=None, scheduler=None, progress=True):
    """[(name, argv)] of the study: pykolm's sweep, calibrate and analyze command lines
    (argv without the program name) and the report's."""
    directory = Path(directory)
    law = directory / "law.json"
    sweep = ["sweep", str(sweep_file), "-o", str(directory)]
    if workers is not None:
        sweep += ["--workers", str(workers)]
    if scheduler is not None:
        sweep += ["--scheduler", scheduler]
    if not progress:
        sweep.append("--no-progress")
    return [("sweep", sweep),
            ("calibrate", ["calibrate", str(directory), "-o", str(law)]),
            ("analyze", ["analyze", str(directory), "--law", str(law), "--accept-rejected-law"]),
            ("report", [str(directory)])]


def command_line(name, argv):
    """The step as one would type it."""
    program = "python examples/reproduce_paper/report.py" if name == "report" else "pykolm"
    return f"{program} {' '.join(argv)}"


def load_report():
    """report.py beside this file, as a module."""
    spec = importlib.util.spec_from_file_location("reproduce_paper_report", HERE / "report.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def run_steps(plan, *, report_args=()):
    """Run each step of `plan` (from steps()); the exit status of the first that fails,
    else 0. report_args: more arguments of report.py (its -o PAGE, say)."""
    from pykolm.cli.main import main as pykolm

    for name, argv in plan:
        args = list(argv) + (list(report_args) if name == "report" else [])
        print(f"run.py: {command_line(name, args)}", flush=True)
        status = load_report().main(args) if name == "report" else pykolm(args)
        if status:
            print(f"run.py: {name} exited with status {status}; stopped", file=sys.stderr)
            return status
    return 0


def main(argv=None):
    p = argparse.ArgumentParser(prog="run.py", description=__doc__.split("\n\n")[0])
    p.add_argument("--scale", choices=SCALES, required=True, help="laptop.toml or paper.toml")
    p.add_argument("-o", "--output", metavar="DIR", help="the study directory (default: "
                   + ", ".join(f"{k}: {v}" for k, v in DEFAULT_OUTPUT.items()) + ")")
    p.add_argument("--workers", type=int, metavar="K", help="local Dask workers (pykolm sweep --workers)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="a running Dask scheduler (pykolm sweep --scheduler)")
    p.add_argument("--dry-run", action="store_true", help="print the sweep's cost and the commands only")
    args = p.parse_args(argv)
    directory = Path(args.output or DEFAULT_OUTPUT[args.scale])
    plan = steps(HERE / f"{args.scale}.toml", directory, workers=args.workers, scheduler=args.scheduler)
    if args.dry_run:
        from pykolm.cli.main import main as pykolm
        status = pykolm(plan[0][1] + ["--dry-run"])
        for name, argv in plan[1:]:
            print(f"then: {command_line(name, argv)}")
        return status
    return run_steps(plan)


if __name__ == "__main__":   # the sweep's worker processes import this file
    sys.exit(main())
