"""``pykolm calibrate SHEAR_SWEEP_DIR [-o law.json] [--phi-J PHI] [--phi-J-range LO HI] [--strict]``.

Reads the sweep directory's catalogue (pykolm.study.catalog.load_sweep),
fits Eq. (1) for sigma_xy and sigma_yy with one phi_J to the done, steady
shear runs (pykolm.analysis.law), writes law.json and the figures
law_{flow_curves,collapse,residuals,profile}.{png,pdf} beside it, and
prints a summary: phi_J with its interval, each stress's parameters,
chi2/dof and p-value, the box and the runs left out with their reasons.
Exit status 0; a fit the data reject (p < 1e-3) says so on its own line
and, with --strict, exits 1; bad input (no sweep, no usable run): 2.
"""
import argparse
from pathlib import Path

from .common import CLIError, fmt


def add_command(subparsers):
    """Add the ``calibrate`` sub-command to `subparsers` (of pykolm's parser)."""
    p = subparsers.add_parser(
        "calibrate", help="fit the local law Eq. (1) to a shear sweep and write law.json",
        description="Fit Eq. (1) (both branches, one phi_J for both stresses, its interval from the "
                    "profile likelihood) to the steady shear runs of a sweep directory; write law.json "
                    "and the flow-curve, collapse, residual and profile figures beside it.",
        epilog="See docs/calibration.md for the model, the fit and law.json's keys.",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("sweep", metavar="SHEAR_SWEEP_DIR", help="a sweep directory holding shear runs")
    p.add_argument("-o", "--output", default="law.json", metavar="LAW.json",
                   help="the law file to write (default: law.json); the figures go beside it")
    p.add_argument("--phi-J", type=float, default=None, metavar="PHI",
                   help="fix phi_J instead of fitting it")
    p.add_argument("--phi-J-range", type=float, nargs=2, default=None, metavar=("LO", "HI"),
                   help="the phi_J range the profile likelihood scans (default: the lowest phi "
                        "to the highest + 0.03)")
    p.add_argument("--no-figures", dest="figures", action="store_false", help="write law.json only")
    p.add_argument("--strict", action="store_true", help="exit 1 when the data reject the fit")
    p.set_defaults(handler=run)
    return p


def run(args):
    """The handler of ``pykolm calibrate``; returns the exit status."""
    from .._version import __version__, source_revision
    from ..analysis.law import calibrate_points, shear_points, write_law
    from ..study.catalog import load_sweep

    sweep = Path(args.sweep)
    if not sweep.is_dir():
        raise CLIError(f"SHEAR_SWEEP_DIR={str(sweep)!r} is not a directory")
    frame = load_sweep(sweep)
    used, left_out = shear_points(frame)
    others = int((frame["kind"] != "shear").sum()) if "kind" in frame else 0
    law = calibrate_points(used, left_out, phi_J=args.phi_J, phi_J_range=args.phi_J_range,
                           source=dict(sweep=str(sweep.resolve()), pykolm_version=__version__,
                                       pykolm_source=source_revision()))
    out = write_law(args.output, law)
    figures = []
    if args.figures:
        from ..analysis.law_figures import write_law_figures
        figures = write_law_figures(law, out.parent)
    print(format_summary(law, out, others, figures))
    return 1 if args.strict and law.rejected else 0


def format_summary(law, path, others=0, figures=()):
    """What ``pykolm calibrate`` prints."""
    used, left = law.points["used"], law.points["left_out"]
    lines = [f"pykolm calibrate: {path}",
             f"  points       {len(used)} shear runs used, {len(left)} left out"
             + (f", {others} runs of other kinds ignored" if others else "")]
    if law.phi_J_fixed:
        lines.append(f"  phi_J        {fmt(law.phi_J)} (fixed)")
    else:
        lo, hi = law.phi_J_interval
        lines.append(f"  phi_J        {law.phi_J:.5f}, profile interval [{lo:.5f}, {hi:.5f}] "
                     f"(Delta chi2 = 1; Jacobian error {fmt(law.phi_J_error, '.2g')})"
                     + (": reaches the scanned range's end, a bound only" if law.interval_at_scan_edge else ""))
    for name, fit in law.fits.items():
        params = ", ".join(f"{k} = {fmt(v)} +- {fmt(fit.errors[k], '.2g')}"
                           for k, v in fit.parameters.items() if v is not None)
        lines.append(f"  {name:<12} {params}")
        lines.append(f"  {'':<12} chi2/dof = {fit.chi2:.4g}/{fit.dof}, p = {fit.p_value:.3g}"
                     + (" REJECTED" if fit.rejected else ""))
    lines.append(f"  box          phi {fmt(law.box['phi'][0])}-{fmt(law.box['phi'][1])}, "
                 f"rate {fmt(law.box['rate'][0])}-{fmt(law.box['rate'][1])}")
    for p in left:
        lines.append(f"  left out     {p['key']} phi={fmt(p['phi'])} rate={fmt(p['rate'])}: {p['reason']}")
    if figures:
        lines.append(f"  figures      {', '.join(sorted({f.name.rsplit('.', 1)[0] for f in figures}))} "
                     "(png, pdf)")
    if law.rejected:
        lines.append(f"  the data reject the fit of {' and '.join(law.rejected)} (p < 1e-3): "
                     "do not use this law without looking at its residuals")
    return "\n".join(lines)
