"""The ``pykolm`` command line.

    pykolm --version
    pykolm run [CONFIG.toml] [--output DIR] [--force | --resume] [--threads N] [--no-progress]
    pykolm shear [CONFIG.toml] [--output DIR] [--force | --resume] [--threads N] [--no-progress]
    pykolm sweep SWEEP.toml [-o DIR] [--workers K] [--threads-per-worker T] [--scheduler ADDRESS]
                 [--dry-run] [--no-progress]
    pykolm status DIR
    pykolm calibrate SHEAR_SWEEP_DIR [-o LAW.json] [--phi-J PHI] [--strict]
    pykolm analyze STUDY_DIR --law LAW.json [-o DIR] [--no-figures] [--no-local-balance]
                   [--accept-rejected-law]
    pykolm show RESULT.h5
    pykolm fit PROFILES... [--order {2,4,both}] [--out DIR] [--L L] [--n-elements M]

``run`` performs the paper's protocol (random packing -> FIRE -> Kolmogorov flow
-> averaging window) with :func:`pykolm.run_kolmogorov`, writes result.h5,
snapshot.gsd, checkpoint.npz, config.toml, snapshot.png (Fig. 1a) and
profiles.png (Fig. 2) into the output directory and prints the summary that
``show`` prints for a result file. ``shear`` is a simple-shear run
(:mod:`pykolm.cli.shear_command`), ``sweep`` and ``status`` run and follow a sweep
of runs (:mod:`pykolm.cli.sweep_commands`), ``calibrate`` fits the local law to a shear sweep
(:mod:`pykolm.cli.calibrate_command`), ``analyze`` the Kolmogorov runs of a study
(:mod:`pykolm.cli.analyze_command`), ``fit`` is :mod:`pykolm.cli.fit_command`;
``show`` prints the summary of a Kolmogorov or a simple-shear result.

Exit status: 0 success; 2 bad input (configuration error, existing output
directory, missing or unreadable file, invalid argument: one line
``pykolm: error: ...`` on stderr, no traceback); 1 a run that failed
(unstable integration, out of memory, a full disk or quota, an I/O error; a
read-only or forbidden output place is 2); 130 interrupted (Ctrl-C or SIGTERM;
``run --resume`` continues from the last checkpoint).
"""
import argparse
import os
import signal
import sys
import threading
from pathlib import Path

from ..runs.atomic import WriteError
from .common import (INTERRUPTED, PROG, CLIError, add_run_arguments, error, fmt, keys_help,
                     run_command, write_failure_status)


def _version():
    from .._version import __version__
    return __version__


class _Parser(argparse.ArgumentParser):
    """argparse with one-line usage errors: ``pykolm: error: ...`` and status 2."""

    def error(self, message):
        hint = f" (see `{self.prog} --help`)"
        self.exit(2, f"{PROG}: error: {' '.join(str(message).split())}{hint}\n")


def build_parser(with_fit=True):
    parser = _Parser(
        prog=PROG, description="Soft athermal disks under Kolmogorov flow and simple shear (Saitoh "
                               "& Tighe, PRL 122, 188001): run, sweep, inspect and fit.")
    parser.add_argument("--version", action="version", version=f"{PROG} {_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    p = sub.add_parser("run", help="run a Kolmogorov flow and write results and figures",
                       description="Random packing -> FIRE -> Kolmogorov flow -> time average "
                                   "over the window; writes the results and both figures into "
                                   "the output directory and prints a summary.",
                       epilog=_run_keys_help(), formatter_class=argparse.RawDescriptionHelpFormatter)
    add_run_arguments(p)
    p.set_defaults(handler=_cmd_run)

    from . import shear_command
    shear_command.add_command(sub)
    from . import sweep_commands   # dask is imported only when a sweep runs
    sweep_commands.add_commands(sub)
    from . import calibrate_command   # scipy loads only when it runs
    calibrate_command.add_command(sub)
    from . import analyze_command   # pandas, h5py and scipy load only when it runs
    analyze_command.add_command(sub)

    p = sub.add_parser("show", help="print the summary of a result file",
                       description="Parameters, steady-state verdict, balance residuals, Fourier "
                                   "amplitudes or steady stresses, wall time and version of a "
                                   "result.h5.")
    p.add_argument("result", metavar="RESULT.h5",
                   help="result file (or output directory) of `pykolm run` or `pykolm shear`")
    p.set_defaults(handler=_cmd_show)

    fit_help = "fit local / 2nd / 4th-order non-local models to measured stress profiles"
    if with_fit:
        from . import fit_command  # scipy + scikit-fem: imported only for `pykolm fit`
        p = sub.add_parser("fit", help=fit_help, description=fit_help + " (pykolm.cli.fit_command)")
        fit_command.add_arguments(p)
        p.set_defaults(handler=fit_command.run)
    else:
        sub.add_parser("fit", help=fit_help, add_help=False).add_argument(
            "rest", nargs=argparse.REMAINDER)
    return parser


def _command(argv):
    """The sub-command named in argv (first token not starting with '-'), or None."""
    for token in argv:
        if not token.startswith("-"):
            return token
    return None


def _run_keys_help():
    from ..runs.config import KolmogorovConfig
    return keys_help(KolmogorovConfig, "docs/config.md",
                     ["N = 2048", "phi = 0.82", "amplitude = 1e-3", "mode = 2", "window = [20.0, 50.0]",
                      'output = "kolmogorov-n2"'],
                     "config.toml, checkpoint.npz, result.h5, snapshot.gsd, snapshot.png (Fig. 1a), "
                     "profiles.png (Fig. 2a-d)")


# --------------------------------------------------------------------------- summary

def format_summary(result, source=None):
    """A short human-readable summary of a KolmogorovResult (what `show` prints)."""
    import numpy as np

    cfg, meta = result.config, result.metadata
    A = float(cfg.amplitude)
    lines = []
    head = f"pykolm result{f': {source}' if source else ''}"
    lines.append(head)
    lines.append(f"  parameters   N={cfg.N} phi={fmt(cfg.phi)} ratio={fmt(cfg.ratio)} A={fmt(A)} "
                 f"n={cfg.mode} dt={fmt(cfg.dt)} seed={cfg.seed}")
    # the window as run: its edges rounded to whole blocks (config.window_steps)
    w0, w1 = (np.asarray(meta["window_steps"], dtype=float) / cfg.steps_per_strain
              if "window_steps" in meta else cfg.window)
    box = []
    if "L" in meta:
        box.append(f"L={fmt(meta['L'])} d0")
    if "q_n" in meta:
        box.append(f"q_n={fmt(meta['q_n'])}/d0")
    if "n_bins" in meta:
        box.append(f"{meta['n_bins']} bins")
    lines.append(f"  window       {fmt(w0)} <= A t/d0 <= {fmt(w1)} in {cfg.n_blocks} blocks; "
                 + ", ".join(box))
    steady = result.steady or {}
    verdict = "yes" if steady.get("steady") else "NO"
    details = str(steady.get("details", "")).replace("\n", " ").strip()
    lines.append(f"  steady state {verdict}" + (f" ({details})" if details else ""))
    if meta.get("fire_converged") is not None:
        lines.append(f"  FIRE         {'converged' if meta['fire_converged'] else 'NOT converged'}"
                     f" in {meta.get('fire_steps', '?')} steps, max force "
                     f"{fmt(meta.get('fire_max_force', float('nan')), '.3g')} "
                     f"(fire_ftol {fmt(cfg.fire_ftol, '.3g')})")
    lines.append(f"  momentum balance residual  Irving-Kirkwood {fmt(result.momentum_residual, '.3g')}"
                 f", method of planes {fmt(result.momentum_residual_mop, '.3g')}")
    fourier = result.fourier or {}
    names = [k for k in ("v_x", "shear_rate", "sigma_xy", "sigma_yy", "phi") if k in fourier]
    if names:
        lines.append("  Fourier |c_m| at m q_n:     m=1         m=2         m=3")
        for k in names:
            c = np.abs(np.asarray(fourier[k]))
            lines.append(f"    {k:<24}" + "".join(f"{v:12.4g}" for v in c[:3]))
        if "v_x" in fourier:
            lines.append(f"  |v_x(q_n)|/A {np.abs(np.asarray(fourier['v_x'])[0]) / A:.4g}")
    wall = meta.get("wall_time")
    run = []
    if wall is not None:
        run.append(f"wall time {fmt(wall, '.3g')} s")
    if meta.get("threads_used") is not None:
        run.append(f"{meta['threads_used']} thread{'s' if meta['threads_used'] != 1 else ''}")
    if meta.get("steps") is not None:
        run.append(f"{meta['steps']} steps")
    if run:
        lines.append("  run          " + ", ".join(run))
    source = meta.get("pykolm_source")  # absent from results of pykolm 0.1.0 without it
    lines.append(f"  version      pykolm {meta.get('pykolm_version', '?')}"
                 + (f" (source {source})" if source else ""))
    return "\n".join(lines)


# --------------------------------------------------------------------------- commands

def _cmd_run(args):
    from ..runs.config import KolmogorovConfig
    from ..runs.kolmogorov import CONFIG, FIGURES, run_kolmogorov

    result, out = run_command(args, "run", KolmogorovConfig, CONFIG, run_kolmogorov)
    if result is None:
        return INTERRUPTED
    write_figures(result, out)
    print(format_summary(result, str(out / "result.h5")))
    print(f"  figures      {', '.join(str(out / name) for name in FIGURES)}")
    return 0


def write_figures(result, out):
    """snapshot.png (Fig. 1a) and profiles.png (Fig. 2) of `result` into `out`."""
    from ..analysis import figures
    from ..runs.kolmogorov import FIGURES

    out = Path(out)
    snapshot, profiles = FIGURES
    if result.final_state is not None:
        figures.plot_snapshot(result.final_state, result.final_velocities, result.contacts,
                              result.config.amplitude, out / snapshot,
                              title=rf"$n={result.config.mode}$, $\phi={result.config.phi:g}$, "
                                    rf"$A={result.config.amplitude:g}$")
    figures.plot_profiles(result, out / profiles)


def _cmd_show(args):
    from ..runs.kolmogorov import RESULT
    from ..runs.results import load_result

    path = Path(args.result)
    if path.is_dir():  # a run's output directory
        path = path / RESULT
    if not path.exists():
        raise FileNotFoundError(f"result file {str(path)!r} does not exist")
    try:
        from ..runs.shear import KIND as SHEAR, load_shear_result
        if _result_kind(path) == SHEAR:
            from .shear_command import format_shear_summary
            print(format_shear_summary(load_shear_result(path), str(path)))
            return 0
        result = load_result(path)   # a ValueError names the file and the damage
    except (OSError, KeyError, TypeError) as exc:  # what its checks do not foresee
        raise CLIError(f"cannot read {str(path)!r} as a pykolm result: {_one_line(exc)}") from None
    print(format_summary(result, str(path)))
    return 0


def _result_kind(path):
    """The `kind` attribute of an HDF5 result file (None: none, or not HDF5,
    which the result's loader refuses by name)."""
    import h5py
    try:
        with h5py.File(path, "r") as f:
            kind = f.attrs.get("kind")
    except OSError:
        return None
    return kind if isinstance(kind, str) else None


# --------------------------------------------------------------------------- entry point

def _one_line(exc):
    text = str(exc) or type(exc).__name__
    if isinstance(exc, OSError) and exc.strerror and exc.filename and str(exc.filename) not in text:
        text = f"{text}: {exc.filename}"
    if isinstance(exc, KeyError):
        text = f"missing entry {text}"
    return " ".join(text.split())


def _terminate(signum, frame):
    # SIGTERM (a batch system's stop, `kill`) as an interrupt: temporary files
    # are removed, and the message says how to resume
    raise KeyboardInterrupt


def main(argv=None):
    """Entry point of ``pykolm`` / ``python -m pykolm``; returns the exit status."""
    if threading.current_thread() is not threading.main_thread():  # only it may set handlers
        return _main(argv)
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        return _main(argv)
    finally:
        signal.signal(signal.SIGTERM, previous)


def _main(argv):
    try:
        argv = sys.argv[1:] if argv is None else [str(a) for a in argv]
        parser = build_parser(with_fit=_command(argv) == "fit")
        args = parser.parse_args(argv)
        if getattr(args, "handler", None) is None:
            parser.print_help(sys.stderr)
            return 2
        return int(args.handler(args) or 0)
    except SystemExit as exc:  # argparse: --help, --version, usage errors
        code = exc.code
        return code if isinstance(code, int) else (0 if code is None else 2)
    except KeyboardInterrupt:   # `run` says how to resume (_cmd_run)
        error("interrupted")
        return 130
    except WriteError as exc:  # a file that could not be written
        error(_one_line(exc))
        return write_failure_status(exc)
    except (CLIError, ValueError, OSError) as exc:
        # ConfigError and ValueError from the API, OutputExistsError (a FileExistsError),
        # missing or unreadable files
        error(_one_line(exc))
        return 2
    except (RuntimeError, FloatingPointError, MemoryError) as exc:
        # a run that failed: unstable integration (StepTooLargeError), out of memory
        error(_one_line(exc))
        return 1
    except Exception as exc:  # a bug of ours: still one line, the traceback on request
        if os.environ.get("PYKOLM_TRACEBACK"):
            raise
        error(f"internal error ({type(exc).__name__}: {_one_line(exc)}); "
               "PYKOLM_TRACEBACK=1 shows where")
        return 1
