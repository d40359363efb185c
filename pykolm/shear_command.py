"""``pykolm shear [CONFIG.toml] [-o DIR] [--force | --resume] [--threads N] [--no-progress]``.

Random packing -> FIRE -> Lees-Edwards simple shear -> samples over the
strain window (pykolm.shear.run_shear_job); writes config.toml,
checkpoint.npz and result.h5 into the output directory and prints the
summary. The conventions are ``pykolm run``'s (pykolm.cli): the embedded
defaults without a config file, a run folder's own config.toml resumes that
run, one-line errors, exit status 0 / 1 (a run that failed) / 2 (bad input)
/ 130 (interrupted, SIGTERM included: ``--resume`` continues).
"""
import argparse
import shlex
import textwrap
from pathlib import Path

from .cli import CLIError, _error, _fmt, _integer, _is_run_config


def keys_help():
    """The ``shear --help`` epilog: every ShearConfig key with its default, unit and meaning."""
    from .shear_config import config_keys
    keys = config_keys()
    width = max(len(k) for k, *_ in keys)
    lines = ["configuration keys (TOML, all optional; docs/shear.md has the same table):"]
    for key, default, unit, meaning in keys:
        head = f"  {key:<{width}} = {default:<16} "
        wrapped = textwrap.wrap(f"[{unit}] {meaning}", width=max(30, 96 - len(head)))
        lines.append(head + wrapped[0])
        lines += [" " * len(head) + w for w in wrapped[1:]]
    lines += ["", "example CONFIG.toml:", "  N = 1024", "  phi = 0.80", "  rate = 1e-3",
              "  window = [3.0, 6.0]", '  output = "shear-phi080"', "",
              "files written to the output directory: config.toml, checkpoint.npz, result.h5."]
    return "\n".join(lines)


def add_command(subparsers):
    """Add the ``shear`` sub-command to `subparsers` (of pykolm's parser)."""
    p = subparsers.add_parser(
        "shear", help="run a simple shear (Lees-Edwards) and write its steady stresses",
        description="Random packing -> FIRE -> simple shear at rate gdot -> samples spread over "
                    "the strain window; writes the steady stresses with block errors, the power "
                    "balance, the steady-state verdict and the series into the output directory "
                    "and prints a summary.",
        epilog=keys_help(), formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("config", nargs="?", metavar="CONFIG.toml",
                   help="TOML file of configuration keys (default: the embedded defaults)")
    p.add_argument("--output", "-o", metavar="DIR", help="output directory (default: the config's output)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--force", action="store_true", help="overwrite an existing output directory")
    g.add_argument("--resume", action="store_true", help="continue from DIR/checkpoint.npz")
    p.add_argument("--threads", type=_integer, metavar="N", help="OpenMP threads (overrides the config)")
    p.add_argument("--no-progress", dest="progress", action="store_false", help="no progress bar")
    p.set_defaults(handler=run)
    return p


def run(args):
    """The handler of ``pykolm shear``; returns the exit status."""
    import dataclasses

    from .config import ConfigError, read_toml
    from .shear import CHECKPOINT, CONFIG, RESULT, run_shear_job
    from .shear_config import ShearConfig

    out = None if args.output is None else Path(args.output)
    if args.config is not None:
        path = Path(args.config)
        if path.exists() and not path.is_file():
            raise CLIError(f"config file {str(path)!r} is not a file")
        table = read_toml(path)
        cfg = ShearConfig.from_dict(table)
        if out is None and _is_run_config(path, table):
            out = path.parent   # a run folder's own config.toml: that run, wherever it is now
    elif args.resume and out is not None and (out / CONFIG).is_file():
        cfg = ShearConfig.from_toml(out / CONFIG)   # the run's own config, not the defaults
    else:
        cfg = ShearConfig()
    if args.threads is not None:
        try:
            cfg = dataclasses.replace(cfg, threads=args.threads)
        except ConfigError as exc:
            raise CLIError(f"--threads {args.threads}: {exc}") from None
    out = Path(cfg.output) if out is None else out
    try:
        result = run_shear_job(cfg, output=out, resume=args.resume, force=args.force,
                               progress=args.progress)
    except KeyboardInterrupt:
        if (out / CHECKPOINT).is_file():
            _error(f"interrupted: continue from the last checkpoint with "
                   f"`pykolm shear --resume -o {shlex.quote(str(out))}`")
        else:
            _error("interrupted before the first checkpoint (during the packing's FIRE "
                   "relaxation): nothing to resume; start again with --force")
        return 130
    print(format_shear_summary(result, str(out / RESULT)))
    return 0


def format_shear_summary(result, source=None):
    """A short human-readable summary of a ShearResult."""
    cfg, meta = result.config, result.metadata
    w0, w1 = result.window
    lines = [f"pykolm simple-shear result{f': {source}' if source else ''}",
             f"  parameters   N={cfg.N} phi={_fmt(cfg.phi)} ratio={_fmt(cfg.ratio)} "
             f"gdot={_fmt(cfg.rate)} dt={_fmt(cfg.dt)} seed={cfg.seed}",
             f"  window       {_fmt(w0)} <= gdot t <= {_fmt(w1)}: {cfg.samples} samples in "
             f"{cfg.n_blocks} blocks; L={_fmt(meta['L'])} d0"]
    details = " ".join(str(result.steady["details"]).split())
    lines.append(f"  steady state {'yes' if result.steady['steady'] else 'NO'}"
                 + (f" ({details})" if details else ""))
    lines.append(f"  FIRE         {'converged' if meta['fire_converged'] else 'NOT converged'} in "
                 f"{meta['fire_steps']} steps, max force {_fmt(meta['fire_max_force'], '.3g')} "
                 f"(fire_ftol {_fmt(cfg.fire_ftol, '.3g')})")
    for name, label, unit in (("sigma_xy", "sigma_xy", "k"), ("sigma_yy", "sigma_yy", "k"),
                              ("pressure", "pressure", "k"), ("contact_number", "contacts", "per disk")):
        lines.append(f"  {label:<13}{_fmt(result.mean[name], '.5g')} +- {_fmt(result.err[name], '.2g')} {unit}")
    lines.append(f"  power balance residual {_fmt(result.power_residual, '.2g')} (sigma_xy gdot L^2 = "
                 f"<sum F^2> + dU/dt; energy drift {_fmt(result.energy_drift, '.2g')})")
    threads = meta["threads_used"]
    lines.append(f"  run          wall time {_fmt(meta['wall_time'], '.3g')} s, {threads} "
                 f"thread{'s' if threads != 1 else ''}, {meta['steps']} steps")
    lines.append(f"  version      pykolm {meta['pykolm_version']} (source {meta['pykolm_source']})")
    return "\n".join(lines)
