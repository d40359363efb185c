"""Figures of a calibrated local law (pykolm.analysis.law.CalibratedLaw), each
with a panel for sigma_xy and one for sigma_yy, drawn from the points the law
records (law.points["used"]):

- :func:`plot_flow_curves`: sigma/gdot vs gdot per phi (error bars: block
  errors) with the fitted law as a line of the same colour;
- :func:`plot_collapse`: the scaling collapse. Below jamming
  x = gdot^a / (c (phi_J - phi)^b), y = sigma / (etabar gdot^(1-a)) = x / (1 + x);
  above jamming x = etabar gdot^(1-a) / (sigma0 (phi - phi_J)^beta),
  y = 1 + 1 / x. Both master curves tend to y = 1 (the critical flow
  etabar gdot^(1-a)) at large x;
- :func:`plot_residuals`: sigma / law - 1 with error bars vs gdot per phi;
- :func:`plot_profile`: the profile chi2(phi_J) - min with the Delta chi2 = 1 and 4 levels.

Each builds a Figure on an Agg canvas (pykolm.analysis.figures' convention),
saves it atomically at every path given (the format from the suffix: PNG,
PDF) and returns it. :func:`write_law_figures` writes all four next to law.json.
"""
from pathlib import Path

import numpy as np

from .figures import new_figure, save_figure
from .law import STRESSES

LABELS = {"sigma_xy": r"$\sigma_{xy}$", "sigma_yy": r"$\sigma_{yy}$"}
#: file stems of write_law_figures
STEMS = ("law_flow_curves", "law_collapse", "law_residuals", "law_profile")


def _points(law):
    used = law.points["used"]
    arrays = {k: np.array([p[k] for p in used], dtype=float)
              for k in ("phi", "rate", "sigma_xy", "sigma_xy_err", "sigma_yy", "sigma_yy_err")}
    return arrays, sorted(set(arrays["phi"].tolist()))


def _colours(n):
    from matplotlib import colormaps
    return colormaps["viridis"](np.linspace(0.0, 0.9, max(n, 1)))


def _log_axes(ax, y=True):
    """Log axes labelled at the decades only (minor labels crowd short ranges)."""
    from matplotlib.ticker import NullFormatter
    ax.set_xscale("log")
    ax.xaxis.set_minor_formatter(NullFormatter())
    if y:
        ax.set_yscale("log")
        ax.yaxis.set_minor_formatter(NullFormatter())


def _save(fig, paths, dpi):
    for path in paths:
        save_figure(fig, path, dpi=dpi)
    return fig


def _two_panels(law, title):
    fig = new_figure((10.0, 4.6))
    fig.set_layout_engine("constrained")
    axes = fig.subplots(1, 2)
    fig.suptitle(title + f" ($\\phi_J$ = {law.phi_J:.4f})")
    return fig, axes


def plot_flow_curves(law, paths, *, dpi=150):
    """sigma/gdot (k t0) vs gdot (1/t0) per phi, with the law."""
    data, phis = _points(law)
    fig, axes = _two_panels(law, "Flow curves and Eq. (1)")
    for ax, name in zip(axes, STRESSES):
        model = getattr(law, name)
        for phi, colour in zip(phis, _colours(len(phis))):
            on = data["phi"] == phi
            g = data["rate"][on]
            ax.errorbar(g, data[name][on] / g, yerr=data[name + "_err"][on] / g, fmt="o", ms=4,
                        color=colour, label=f"$\\phi$ = {phi:.3g}")
            line = np.geomspace(g.min(), g.max(), 50)
            ax.plot(line, model.stress(np.full_like(line, phi), line) / line, "-", color=colour)
        _log_axes(ax)
        ax.set_xlabel(r"$\dot\gamma$ ($1/t_0$)")
        ax.set_ylabel(LABELS[name] + r"$/\dot\gamma$ ($k\,t_0$)")
        ax.legend(fontsize=7, title="points; lines: law", title_fontsize=7)
    return _save(fig, paths, dpi)


def collapse_coordinates(law, name, phi, rate, sigma):
    """(x, y, above) of plot_collapse for one stress's points."""
    p = law.fits[name].parameters
    t = p["etabar"] * rate ** (1.0 - p["a"])
    above = phi > law.phi_J
    with np.errstate(divide="ignore", invalid="ignore"):
        x_below = rate ** p["a"] / (p["c"] * np.abs(law.phi_J - phi) ** p["b"])
        x_above = t / (p["sigma0"] * (phi - law.phi_J) ** p["beta"]) if p["sigma0"] is not None else np.inf
    return np.where(above, x_above, x_below), sigma / t, above


def plot_collapse(law, paths, *, dpi=150):
    """The scaling collapse onto x / (1 + x) below and 1 + 1/x above jamming (dimensionless)."""
    data, phis = _points(law)
    fig, axes = _two_panels(law, "Scaling collapse of Eq. (1)")
    for ax, name in zip(axes, STRESSES):
        x, y, above = collapse_coordinates(law, name, data["phi"], data["rate"], data[name])
        for phi, colour in zip(phis, _colours(len(phis))):
            on = data["phi"] == phi
            ax.errorbar(x[on], y[on], yerr=(data[name + "_err"] / data[name] * y)[on], fmt="s" if phi > law.phi_J
                        else "o", ms=4, color=colour, label=f"$\\phi$ = {phi:.3g}")
        finite = x[np.isfinite(x) & (x > 0)]
        line = np.geomspace(finite.min() / 2, finite.max() * 2, 100) if finite.size else np.geomspace(1e-3, 1e3, 100)
        ax.plot(line, line / (1 + line), "k-", label=r"$x/(1+x)$, $\phi<\phi_J$")
        if above.any():
            ax.plot(line, 1 + 1 / line, "k--", label=r"$1+1/x$, $\phi>\phi_J$")
        _log_axes(ax)
        ax.set_xlabel(r"$x$ (1): $\dot\gamma^{a}/(c\,|\Delta\phi|^{b})$ below, "
                      r"$\bar\eta\dot\gamma^{1-a}/(\sigma_0\,\Delta\phi^{\beta})$ above", fontsize=8)
        ax.set_ylabel(LABELS[name] + r"$/(\bar\eta\,\dot\gamma^{1-a})$ (1)")
        ax.legend(fontsize=7)
    return _save(fig, paths, dpi)


def plot_residuals(law, paths, *, dpi=150):
    """sigma / law - 1 (1) vs gdot (1/t0) per phi, with the block errors over the law."""
    data, phis = _points(law)
    fig, axes = _two_panels(law, "Residuals of Eq. (1)")
    for ax, name in zip(axes, STRESSES):
        model = getattr(law, name).stress(data["phi"], data["rate"])
        for k, (phi, colour) in enumerate(zip(phis, _colours(len(phis)))):
            on = data["phi"] == phi
            shift = 1.0 + 0.04 * (k - (len(phis) - 1) / 2)   # side by side at one rate
            ax.errorbar(data["rate"][on] * shift, data[name][on] / model[on] - 1.0,
                        yerr=data[name + "_err"][on] / model[on], fmt="o", ms=4, color=colour,
                        label=f"$\\phi$ = {phi:.3g}")
        ax.axhline(0.0, color="k", lw=0.8)
        _log_axes(ax, y=False)
        ax.set_xlabel(r"$\dot\gamma$ ($1/t_0$)")
        ax.set_ylabel(LABELS[name] + r"$/\sigma^{\rm law} - 1$ (1)")
        fit = law.fits[name]
        ax.set_title(f"$\\chi^2$/dof = {fit.chi2:.3g}/{fit.dof}, p = {fit.p_value:.2g}"
                     + (" (rejected)" if fit.rejected else ""), fontsize=9)
        ax.legend(fontsize=7)
    return _save(fig, paths, dpi)


def plot_profile(law, paths, *, dpi=150):
    """The profile likelihood of phi_J: chi2 - min (1) vs phi_J (1), both stresses together."""
    fig = new_figure((5.5, 4.2))
    fig.set_layout_engine("constrained")
    ax = fig.subplots()
    x, chi = np.array(law.profile["phi_J"]), np.array(law.profile["chi2"])
    best = law.joint["chi2"]
    if x.size:
        ax.plot(x, chi - best, "o-", ms=3, label="profile (refitted at each $\\phi_J$)")
    for level, interval, style in ((1.0, law.phi_J_interval, ":"), (4.0, law.phi_J_interval_2sigma, "--")):
        ax.axhline(level, color="grey", ls=style, lw=0.8)
        ax.axvspan(*interval, color="C1", alpha=0.15 if level == 1.0 else 0.07,
                   label=f"$\\Delta\\chi^2$ = {level:g}: {interval[0]:.4f}-{interval[1]:.4f}")
    ax.axvline(law.phi_J, color="C1", label=f"$\\phi_J$ = {law.phi_J:.4f}")
    ax.set_ylim(-0.5, max(10.0, 1.2 * float(np.nanmin([np.nanmax(chi - best), 50.0])) if x.size else 10.0))
    ax.set_xlabel(r"$\phi_J$ (1)")
    ax.set_ylabel(r"$\chi^2 - \chi^2_{\min}$ (1)")
    ax.set_title("Profile likelihood" + (" (phi_J fixed)" if law.phi_J_fixed else ""), fontsize=9)
    ax.legend(fontsize=7)
    return _save(fig, paths, dpi)


def write_law_figures(law, directory, *, formats=("png", "pdf"), dpi=150):
    """The four figures as DIR/law_{flow_curves,collapse,residuals,profile}.{png,pdf};
    returns the paths written."""
    directory = Path(directory)
    written = []
    for stem, plot in zip(STEMS, (plot_flow_curves, plot_collapse, plot_residuals, plot_profile)):
        paths = [directory / f"{stem}.{ext}" for ext in formats]
        plot(law, paths, dpi=dpi)
        written += paths
    return written
