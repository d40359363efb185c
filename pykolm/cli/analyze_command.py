"""``pykolm analyze STUDY_DIR --law law.json [-o DIR] [--no-figures]
[--no-local-balance] [--accept-rejected-law]``.

Reads the study's catalogue (pykolm.study.catalog.load_sweep), takes its
done Kolmogorov runs and analyses them with the calibrated law
(pykolm.analysis.study_analysis): once every run is analysed, writes
profiles/sigma_local(_err) and profiles/sigma_yy_local(_err) into each run's
result.h5 (with the law's sha256, phi_J and file as attributes; analyze.log
says where they replace those of another law), DIR/analysis.h5 and
one CSV per table, the paper's figures into DIR/figures (pykolm.analysis.
paper_figures) and DIR/analyze.log (per-run wall times, warnings and notes:
the only file that changes between two runs of the same analysis). DIR
defaults to STUDY_DIR/analysis. Every file is written atomically.

Exit status: 0 done; 2 bad input (not a study, no done Kolmogorov run, a run
that cannot be analysed, a law file that cannot be read, a law the data
reject without --accept-rejected-law: no file written); 1 a full disk or quota; 130 interrupted (files
already written are whole; run it again).
"""
import sys
import time
import warnings
from pathlib import Path

from ..runs.atomic import WriteError, atomic_path
from .common import PROG, write_failure_status

LOG = "analyze.log"


def add_command(subparsers):
    """Add the ``analyze`` sub-command to `subparsers` (of pykolm's parser)."""
    p = subparsers.add_parser(
        "analyze", help="analyse a study's Kolmogorov runs with a calibrated law (alpha, Eq. 6, "
                        "non-local fits, Figs. 1b, 3, 4)",
        description="For every done Kolmogorov run of the study: the local stresses into its "
                    "result.h5, alpha(q_n) and alpha_yy(2 q_n), the non-local fits; per (phi, A, "
                    "N): Eq. (6) with and without |q|; analysis.h5, CSV tables and the paper's "
                    "figures (docs/analysis.md).")
    p.add_argument("study", metavar="STUDY_DIR", help="a sweep directory (pykolm sweep)")
    p.add_argument("--law", required=True, metavar="LAW.json",
                   help="the calibrated local law (pykolm calibrate)")
    p.add_argument("-o", "--output", default=None, metavar="DIR",
                   help="output directory (default STUDY_DIR/analysis)")
    p.add_argument("--no-figures", dest="figures", action="store_false",
                   help="write the tables only")
    p.add_argument("--no-local-balance", dest="local_balance", action="store_false",
                   help="leave the local FEM balance out of Fig. 3a (it costs seconds per group)")
    p.add_argument("--accept-rejected-law", action="store_true",
                   help="analyse with a law whose fit the data reject (p < 1e-3)")
    p.set_defaults(handler=run)
    return p


def _fail(message, status=2):
    print(f"{PROG} analyze: error: {' '.join(str(message).split())}", file=sys.stderr)
    return status


def done_kolmogorov_runs(study):
    """(key, result path) of the study's done Kolmogorov runs, by key."""
    from ..study.catalog import load_sweep
    from ..study.sweep import KINDS

    frame = load_sweep(study)
    if frame.empty:
        return []
    kind = KINDS["kolmogorov"]
    done = frame[(frame["kind"] == kind.name) & (frame["status"] == "done")]
    return sorted((str(r.key), Path(r.directory) / kind.result) for r in done.itertuples())


def run(args):
    """The handler of ``pykolm analyze``; returns the exit status."""
    try:
        return _analyze(args)
    except WriteError as exc:   # a file that could not be written
        return _fail(exc, write_failure_status(exc))
    except KeyboardInterrupt:
        print(f"{PROG} analyze: interrupted; the files written are whole: run it again",
              file=sys.stderr)
        return 130


def _analyze(args):
    from .._version import __version__, source_revision
    from ..analysis import paper_figures, study_analysis
    from ..analysis.law import load_law

    study = Path(args.study)
    out = Path(args.output) if args.output is not None else study / "analysis"
    try:
        runs = done_kolmogorov_runs(study)
    except FileNotFoundError as exc:
        return _fail(exc)
    if not runs:
        return _fail(f"{str(study)!r} holds no done Kolmogorov run: nothing to analyse")
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            law = load_law(args.law)
    except (FileNotFoundError, ValueError) as exc:
        return _fail(exc)
    log = [f"law {args.law} (sha256 {law.origin['sha256']}): phi_J = {law.phi_J:.6g} "
           f"{list(law.phi_J_interval)}"]
    log += [f"law warning: {w.message}" for w in caught]
    if law.rejected:
        if not args.accept_rejected_law:
            return _fail(f"{args.law}: the data reject the law's fit of {', '.join(law.rejected)} "
                         "(p < 1e-3): recalibrate, or pass --accept-rejected-law")
        log.append(f"law rejected for {', '.join(law.rejected)}: used (--accept-rejected-law)")

    analyses = []
    for i, (key, path) in enumerate(runs):
        print(f"analyzing {i + 1}/{len(runs)} {key}", file=sys.stderr)
        start = time.perf_counter()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:   # reads only: nothing is written before every run is analysed
                analyses.append(study_analysis.analyze_run(key, path, law, write=False))
            except (OSError, ValueError) as exc:
                return _fail(f"run {key}: {exc}")
        seen = sorted({" ".join(str(w.message).split()) for w in caught})
        log.append(f"run {key}: {time.perf_counter() - start:.2f} s" +
                   (f"; {len(seen)} warning(s): " + " | ".join(seen[:3]) if seen else ""))
        if analyses[-1].nonlocal_error:
            log.append(f"run {key}: no non-local fits: {analyses[-1].nonlocal_error}")

    for a in analyses:   # every run analysed: only now is any result file changed
        replaced = study_analysis.write_local_profiles(a, law)
        if replaced is not None:
            log.append(f"run {a.key}: local profiles replaced: they were of law "
                       f"{replaced['law_file'] or '(unrecorded)'} (sha256 "
                       f"{replaced['law_sha256'] or 'unrecorded'}, phi_J = {replaced['law_phi_J']})")

    frames = study_analysis.tables(analyses)
    attributes = dict(law_file=str(args.law), law_sha256=law.origin["sha256"],
                      law_phi_J=float(law.phi_J),
                      law_phi_J_interval=[float(v) for v in law.phi_J_interval],
                      study=str(study), n_runs=len(analyses), pykolm_version=__version__,
                      pykolm_source=source_revision() or "",
                      units="lengths d0, times t0 = eta/k, stresses k (2D); eta = k = 1")
    written = study_analysis.write_analysis(out, frames, attributes)
    if args.figures:
        start = time.perf_counter()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            stems, notes = paper_figures.write_figures(analyses, frames, law, out / "figures",
                                                       with_local_balance=args.local_balance)
        seen = sorted({" ".join(str(w.message).split()) for w in caught})
        log.append(f"figures: {len(stems)} in {time.perf_counter() - start:.2f} s" +
                   (f"; {len(seen)} warning(s): " + " | ".join(seen[:3]) if seen else ""))
        log += notes
    with atomic_path(out / LOG) as tmp:
        tmp.write_text("\n".join(log) + "\n", encoding="utf-8")
    print(_summary(frames, out, written))
    return 0


def _summary(frames, out, written):
    lines = [f"pykolm analyze: {len(frames['runs'])} runs -> {out}"]
    for r in frames["eq6"].itertuples():
        head = f"  phi={r.phi:g} A={r.amplitude:g} N={r.N} {r.model}:"
        if not r.status.startswith("fitted"):
            lines.append(f"{head} {r.status}")
            continue
        xi = f" xi={r.xi:.3g}+-{r.xi_err:.2g}" if r.xi_squared >= 0 else " xi=nan (xi^2 < 0)"
        lines.append(f"{head} alpha0={r.alpha0:.4g}+-{r.alpha0_err:.2g} psi={r.psi:.3g}"
                     f"+-{r.psi_err:.2g} xi^2={r.xi_squared:.3g}+-{r.xi_squared_err:.2g}{xi}"
                     f" chi2/dof={r.chi2:.3g}/{r.dof} AIC={r.aic:.4g}"
                     + ("  <- preferred" if r.preferred else ""))
    lines.append("  files: " + ", ".join(p.name for p in written) + ", figures/, " + LOG)
    return "\n".join(lines)
