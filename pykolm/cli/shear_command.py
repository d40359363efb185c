"""``pykolm shear [CONFIG.toml] [-o DIR] [--force | --resume] [--threads N] [--no-progress]``.

Random packing -> FIRE -> Lees-Edwards simple shear -> samples over the
strain window (pykolm.runs.shear.run_shear_job); writes config.toml,
checkpoint.npz and result.h5 into the output directory and prints the
summary. The conventions are ``pykolm run``'s (pykolm.cli.common): the embedded
defaults without a config file, a run folder's own config.toml resumes that
run, one-line errors, exit status 0 / 1 (a run that failed) / 2 (bad input)
/ 130 (interrupted, SIGTERM included: ``--resume`` continues).
"""
import argparse

from .common import INTERRUPTED, add_run_arguments, fmt, keys_help, run_command


def add_command(subparsers):
    """Add the ``shear`` sub-command to `subparsers` (of pykolm's parser)."""
    from ..runs.shear_config import ShearConfig
    p = subparsers.add_parser(
        "shear", help="run a simple shear (Lees-Edwards) and write its steady stresses",
        description="Random packing -> FIRE -> simple shear at rate gdot -> samples spread over "
                    "the strain window; writes the steady stresses with block errors, the power "
                    "balance, the steady-state verdict and the series into the output directory "
                    "and prints a summary.",
        epilog=keys_help(ShearConfig, "docs/shear.md",
                         ["N = 1024", "phi = 0.80", "rate = 1e-3", "window = [3.0, 6.0]",
                          'output = "shear-phi080"'],
                         "config.toml, checkpoint.npz, result.h5"),
        formatter_class=argparse.RawDescriptionHelpFormatter)
    add_run_arguments(p)
    p.set_defaults(handler=run)
    return p


def run(args):
    """The handler of ``pykolm shear``; returns the exit status."""
    from ..runs.shear import CONFIG, RESULT, run_shear_job
    from ..runs.shear_config import ShearConfig

    result, out = run_command(args, "shear", ShearConfig, CONFIG, run_shear_job)
    if result is None:
        return INTERRUPTED
    print(format_shear_summary(result, str(out / RESULT)))
    return 0


def format_shear_summary(result, source=None):
    """A short human-readable summary of a ShearResult (what `shear` and
    `show` print)."""
    cfg, meta = result.config, result.metadata
    w0, w1 = result.window
    lines = [f"pykolm simple-shear result{f': {source}' if source else ''}",
             f"  parameters   N={cfg.N} phi={fmt(cfg.phi)} ratio={fmt(cfg.ratio)} "
             f"gdot={fmt(cfg.rate)} dt={fmt(cfg.dt)} seed={cfg.seed}",
             f"  window       {fmt(w0)} <= gdot t <= {fmt(w1)}: {cfg.samples} samples in "
             f"{cfg.n_blocks} blocks; L={fmt(meta['L'])} d0"]
    details = " ".join(str(result.steady["details"]).split())
    lines.append(f"  steady state {'yes' if result.steady['steady'] else 'NO'}"
                 + (f" ({details})" if details else ""))
    lines.append(f"  FIRE         {'converged' if meta['fire_converged'] else 'NOT converged'} in "
                 f"{meta['fire_steps']} steps, max force {fmt(meta['fire_max_force'], '.3g')} "
                 f"(fire_ftol {fmt(cfg.fire_ftol, '.3g')})")
    for name, label, unit in (("sigma_xy", "sigma_xy", "k"), ("sigma_yy", "sigma_yy", "k"),
                              ("pressure", "pressure", "k"), ("contact_number", "contacts", "per disk")):
        lines.append(f"  {label:<13}{fmt(result.mean[name], '.5g')} +- {fmt(result.err[name], '.2g')} {unit}")
    lines.append(f"  power balance residual {fmt(result.power_residual, '.2g')} (sigma_xy gdot L^2 = "
                 f"<sum F^2> + dU/dt; energy drift {fmt(result.energy_drift, '.2g')})")
    threads = meta["threads_used"]
    lines.append(f"  run          wall time {fmt(meta['wall_time'], '.3g')} s, {threads} "
                 f"thread{'s' if threads != 1 else ''}, {meta['steps']} steps")
    lines.append(f"  version      pykolm {meta['pykolm_version']} (source {meta['pykolm_source']})")
    return "\n".join(lines)
