"""What pykolm's sub-commands share (pykolm.cli builds the parser of them
all): one-line errors, the arguments and config of a run command, the
interrupt message, the config-keys help and the numbers of summaries."""
import argparse
import sys
import textwrap
from pathlib import Path

PROG = "pykolm"


class CLIError(Exception):
    """A user-facing error of the command line itself (exit status 2)."""


def keys_help(cls, page, example, files):
    """A run command's --help epilog: every key of the run config class
    `cls` with its default, unit and meaning (pykolm.runs.config.config_keys; the
    docs `page` has the same table), the lines of an `example` config file
    and the `files` the run writes."""
    from ..runs.config import config_keys
    keys = config_keys(cls)
    width = max(len(k) for k, *_ in keys)
    lines = [f"configuration keys (TOML, all optional; {page} has the same table):"]
    for key, default, unit, meaning in keys:
        head = f"  {key:<{width}} = {default:<16} "
        wrapped = textwrap.wrap(f"[{unit}] {meaning}", width=max(30, 96 - len(head)))
        lines.append(head + wrapped[0])
        lines += [" " * len(head) + w for w in wrapped[1:]]
    lines += ["", "example CONFIG.toml:", *("  " + line for line in example), ""]
    lines += textwrap.wrap(f"files written to the output directory: {files}.", width=80)
    return "\n".join(lines)


def add_run_arguments(parser):
    """The arguments of a run command (``run``, ``shear``): CONFIG.toml,
    --output, --force | --resume, --threads, --no-progress."""
    parser.add_argument("config", nargs="?", metavar="CONFIG.toml",
                        help="TOML file of configuration keys (default: the embedded defaults)")
    parser.add_argument("--output", "-o", metavar="DIR", help="output directory (default: the config's output)")
    g = parser.add_mutually_exclusive_group()
    g.add_argument("--force", action="store_true", help="overwrite an existing output directory")
    g.add_argument("--resume", action="store_true", help="continue from DIR/checkpoint.npz")
    parser.add_argument("--threads", type=integer, metavar="N", help="OpenMP threads (overrides the config)")
    parser.add_argument("--no-progress", dest="progress", action="store_false", help="no progress bar")


def integer(text):
    """An integer option (argparse type); its range is the config key's,
    checked there."""
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None


def fmt(x, spec=".4g"):
    """A number of a summary formatted by `spec`; anything else as str."""
    try:
        return format(float(x), spec)
    except (TypeError, ValueError):
        return str(x)


def config_and_output(args, cls, config_name):
    """The config (of run config class `cls`) and output directory of a run
    command's arguments: CONFIG.toml where given (a run folder's own
    config.toml, `config_name`, continues that run in that folder), else the
    config.toml of DIR for --resume -o DIR, else the embedded defaults;
    --threads replaces the config's threads, --output its output."""
    from ..runs.config import ConfigError, read_toml

    out = None if args.output is None else Path(args.output)
    if args.config is not None:
        path = Path(args.config)
        if path.exists() and not path.is_file():
            raise CLIError(f"config file {str(path)!r} is not a file")
        table = read_toml(path)
        cfg = cls.from_dict(table)
        if out is None and is_run_config(path, table, config_name):
            out = path.parent   # a run folder's own config.toml: that run, wherever it is now
    elif args.resume and out is not None and (out / config_name).is_file():
        # `--resume -o DIR`: the run's own config, not the embedded defaults
        cfg = cls.from_toml(out / config_name)
    else:
        cfg = cls()
    if args.threads is not None:
        try:
            cfg = cfg.replace(threads=args.threads)
        except ConfigError as exc:
            raise CLIError(f"--threads {args.threads}: {exc}") from None
    return cfg, Path(cfg.output) if out is None else out


#: particle-steps from which a run's announcement measures the machine's rate
#: (about a second) to estimate its time: a few minutes of work or more
ESTIMATE_FROM = 1e10


def announce_run(cfg, resume):
    """Say, before a run starts, how much work it is: disks, steps and
    particle-steps, and for a long run (ESTIMATE_FROM) its estimated time
    from a rate measured now on this machine (pykolm.study.runner.calibrate).
    A new run's limits are checked first, so that a run they refuse costs
    nothing and says one line."""
    from .._core import available_cores
    if not resume:
        cfg.check_new_run()
    steps = cfg.window_steps[1]
    work = cfg.N * steps
    line = f"{cfg.N} disks x {steps} steps = {work:.3g} particle-steps"
    if work >= ESTIMATE_FROM:
        from ..study.catalog import format_seconds
        from ..study.runner import calibrate
        rate = calibrate(cfg.phi)
        threads = cfg.threads or available_cores()
        line += (f"; about {format_seconds(rate.seconds(work, threads))} on {threads} thread{'s' if threads != 1 else ''} "
                 f"({rate.per_particle_step * 1e9:.3g} ns per particle-step on one thread, {rate.how})")
    print(f"{PROG}: {line}", flush=True)


def run_command(args, command, cls, config_name, run):
    """The body of a run command (``run``, ``shear``): its config and output
    (config_and_output), the announcement, then ``run(cfg, output=...,
    resume=..., force=..., progress=...)``. Returns (result, out); result is
    None when the run was interrupted (the resume hint said; exit INTERRUPTED)."""
    cfg, out = config_and_output(args, cls, config_name)
    announce_run(cfg, args.resume)
    try:
        return run(cfg, output=out, resume=args.resume, force=args.force, progress=args.progress), out
    except KeyboardInterrupt:
        interrupted(command, out)
        return None, out


def write_failure_status(exc):
    """The exit status of a file that could not be written (a WriteError of
    pykolm.runs.atomic): 2 when the place the user named refuses it (a
    read-only file system, no permission), else 1: the file system failed
    (a full disk or quota, an I/O error), not the input."""
    import errno
    return 2 if exc.errno in (errno.EROFS, errno.EACCES, errno.EPERM) else 1


def is_run_config(path, table, config_name):
    """Whether `path` is the config file (`config_name`) a run wrote into its
    folder: named so, without an output key (the folder is the output), next
    to the run's checkpoint."""
    from ..runs.checkpoint import NAME as CHECKPOINT
    return path.name == config_name and "output" not in table and (path.parent / CHECKPOINT).is_file()


#: the exit status of an interrupted command (Ctrl-C, SIGTERM)
INTERRUPTED = 130


def interrupted(command, out):
    """Say on stderr how an interrupted run in `out` continues (`pykolm
    COMMAND --resume -o OUT`), or that it cannot; returns the exit status 130."""
    import shlex

    from ..runs.checkpoint import NAME as CHECKPOINT
    if (Path(out) / CHECKPOINT).is_file():
        error(f"interrupted: continue from the last checkpoint with "
              f"`pykolm {command} --resume -o {shlex.quote(str(out))}`")
    else:
        error("interrupted before the first checkpoint (during the packing's FIRE "
              "relaxation): nothing to resume; start again with --force")
    return INTERRUPTED


def error(message):
    """Print `message` as the command line's one-line error on stderr."""
    print(f"{PROG}: error: {message}", file=sys.stderr)
