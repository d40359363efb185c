"""The paper's figures of a study's analysis (Saitoh & Tighe, PRL 122, 188001):

- :func:`plot_flow_curves` (Fig. 1b): sigma_xy(y)/A against gdot(y)/A,
  parametric in y, one closed curve per mode n of a (phi, A, N) group, with
  the local law's curve (n -> 0) at the group's mean phi;
- :func:`plot_stress_profiles` (Fig. 3a): one panel per mode n, against
  y/lambda_n over one wavelength: the measured sigma_xy/A with error bars,
  the local stress sigma_L of the measured profiles (diamonds), the local
  FEM balance with migration (fem.solve_local_balance; where it fails the
  figure says so) and the second- and fourth-order fits, their lengths in
  the panel's title; one legend for the figure;
- :func:`plot_stress_profiles_by_phi` (Fig. 3b): one (A, N, n) across phi,
  with the fourth-order fits;
- :func:`plot_propagator` (Fig. 4a): alpha(q_n) per A with the Eq. (6) curves
  and the inset of alpha/alpha0 - 1 on double-logarithmic axes;
- :func:`plot_lengths` (Fig. 4b-c): psi, xi of Eq. (6) (open symbols) and the
  non-local xi, zeta (filled) against phi and against A.

Runs that differ only in their seed (same parameters and bins) are one point
of the figures: their mean, with the error of the mean of independent runs,
sqrt(sum err_i^2) / n_seeds (the fits: the mean of their model curves; the
lengths: mean and standard error over the seeds).

Each draws on an Agg canvas (no pyplot state) and writes STEM.png and
STEM.pdf atomically (the PDF without a creation date, so the same data give
the same files); each returns the Figure. Units: lengths d0, stresses and
shear rates divided by the amplitude A (d0/t0).
"""
import math

import numpy as np

from .figures import new_figure
from ..runs.atomic import atomic_path

FORMATS = ("png", "pdf")
_STRESS_A = r"$\sigma_{xy}/A$ ($k\,t_0/d_0$)"
# Fig. 3: (label, matplotlib style) of each kind of curve, one legend entry each
MEASURED = ("measured (MD)", dict(fmt="o", mfc="none", ms=3.5, color="k", lw=0.7))
SIGMA_L = (r"$\sigma^L$ of the measured $\phi$, $\dot\gamma$", dict(marker="D", ls="none", ms=2.8,
                                                                    color="tab:green"))
BALANCE = ("local law: FEM balance with migration", dict(ls=":", color="k", lw=1.5))
FITS = {"2nd": ("2nd-order non-local fit", dict(ls="--", color="tab:blue", lw=1.2)),
        "4th": ("4th-order non-local fit", dict(ls="-", color="tab:red", lw=1.2))}


def save(fig, stem, dpi=150):
    """STEM.png and STEM.pdf of `fig`, each written atomically; returns the paths."""
    from pathlib import Path

    stem = Path(stem)
    paths = []
    for fmt in FORMATS:
        path = stem.with_name(stem.name + "." + fmt)
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format=fmt, dpi=dpi,
                        metadata={"CreationDate": None} if fmt == "pdf" else None)
        paths.append(path)
    return paths


def _colors(n):
    from matplotlib import colormaps
    cmap = colormaps["viridis"]
    return [cmap(x) for x in np.linspace(0.0, 0.9, max(n, 1))]


def seed_groups(analyses, key):
    """The runs of `analyses` as lists of seeds of one point: same key(a) and
    the same bins; sorted by key, then bins, each list by run key."""
    groups = {}
    for a in analyses:
        y = a.result.profiles["y"]
        groups.setdefault((key(a), len(y), a.L), []).append(a)
    return [sorted(g, key=lambda a: a.key) for _, g in sorted(groups.items(), key=lambda kv: kv[0])]


def seed_mean(values, errors=None):
    """Mean over the seeds (axis 0) of `values` and, with `errors`, its error
    sqrt(sum err_i^2) / n of independent runs (None without)."""
    values = np.asarray(values, dtype=float)
    mean = values.mean(axis=0)
    if errors is None:
        return mean, None
    errors = np.asarray(errors, dtype=float)
    return mean, np.sqrt(np.sum(errors ** 2, axis=0)) / len(values)


def _profile(runs, name):
    return seed_mean([a.result.profiles[name] for a in runs], [a.result.errors[name] for a in runs])


def _seeds(runs):
    return f"mean of {len(runs)} seeds" if len(runs) > 1 else "1 seed"


def _seeds_of(groups):
    counts = sorted({len(g) for g in groups})
    return _seeds(groups[0]) + " each" if len(counts) == 1 else f"means of {counts[0]}-{counts[-1]} seeds"


def plot_flow_curves(analyses, law, stem):
    """Fig. 1b of one (phi, A, N) group of RunAnalysis `analyses`: one closed
    curve per mode (the mean of its seeds), the local law n -> 0 dotted."""
    groups = seed_groups(analyses, lambda a: a.config.mode)
    first = groups[0][0].config
    A = float(first.amplitude)
    fig = new_figure((5.0, 3.8))
    ax = fig.subplots()
    gmax = 0.0
    for runs, color in zip(groups, _colors(len(groups))):
        g, s = _profile(runs, "shear_rate")[0], _profile(runs, "sigma_xy")[0]
        g, s = np.append(g, g[0]), np.append(s, s[0])   # periodic: close the curve
        ax.plot(g / A, s / A, "-", color=color, lw=1.2, label=f"$n={runs[0].config.mode}$")
        gmax = max(gmax, float(np.nanmax(np.abs(g))))
    phi = float(np.mean([a.mean_phi for a in analyses]))
    grid = np.linspace(-gmax, gmax, 201)
    ax.plot(grid / A, law.sigma_xy.stress(np.full_like(grid, phi), grid) / A, "k:", lw=1.5,
            label=rf"local law, $n\to 0$ ($\phi={phi:.3f}$)")
    ax.set_xlabel(r"$\dot\gamma/A$ ($1/d_0$)")
    ax.set_ylabel(_STRESS_A)
    ax.set_title(rf"$\phi={first.phi:g}$, $A={A:g}\,d_0/t_0$, $N={first.N}$"
                 f" ({_seeds_of(groups)})", fontsize=9)
    ax.legend(fontsize=7, frameon=False, loc="upper left")
    fig.tight_layout()
    save(fig, stem)
    return fig


def local_balance(a, law):
    """The local FEM balance with migration (fem.solve_local_balance) of run
    `a`'s flow at its mean phi and diameter ratio, or the one-line reason it
    failed."""
    from ..fem import solve_local_balance
    cfg = a.config
    try:
        return solve_local_balance(law.sigma_xy, law.sigma_yy, amplitude=float(cfg.amplitude),
                                   mode=int(cfg.mode), L=a.L, phi_mean=a.mean_phi,
                                   ratio=float(cfg.ratio)), ""
    except (RuntimeError, ValueError, FloatingPointError) as exc:
        return None, " ".join(str(exc).split())


def _fine_grid(a):
    return np.linspace(0.0, a.L, 8 * len(a.result.profiles["y"]), endpoint=False)


def mean_fit_curve(runs, name):
    """The mean over `runs` of the model curve of their `name` fit ('2nd',
    '4th') on a grid 8 times finer than the bins: (y, sigma), or None where
    no run has that fit."""
    from ..fem import model_profile
    fits = [a.nonlocal_fits.fits.get(name) for a in runs if a.nonlocal_fits is not None]
    fits = [f for f in fits if f is not None]
    if not fits:
        return None
    fine = _fine_grid(runs[0])
    return fine, seed_mean([model_profile(f, fine) for f in fits])[0]


def _length(fits, name):
    """Mean and error of the length `name` ('xi', 'zeta') of `fits`: the
    standard error over the seeds with several, the fit's own with one."""
    values = np.array([getattr(f, name) for f in fits], dtype=float)
    if len(values) > 1:
        return float(values.mean()), float(values.std(ddof=1) / math.sqrt(len(values)))
    f = fits[0]
    err = f.xi_err if name == "xi" else (f.zeta_range[1] - f.zeta_range[0]) / 2
    return float(values[0]), float(err)


def lengths_text(runs):
    """One line per non-local order of the lengths fitted to `runs` (the seeds
    of one point), such as '2nd: xi = 1.20 +- 0.05 d0', or without errors
    where every fit sits on a bound: '4th: xi = 0.97, zeta = 0.00 d0 (2 of 2 on a bound)'."""
    lines = []
    for name in FITS:
        fits = [a.nonlocal_fits.fits.get(name) for a in runs if a.nonlocal_fits is not None]
        fits = [f for f in fits if f is not None]
        if not fits:
            continue
        bound = sum(bool(f.at_bound) for f in fits)
        lengths = ["xi"] + (["zeta"] if fits[0].zeta is not None else [])
        parts = []
        for length in lengths:   # errors of fits on a bound mean nothing: left out
            v, e = _length(fits, length)
            parts.append(rf"$\{length}$ = {v:.2f}" + (rf" $\pm$ {e:.2g}" if bound < len(fits) else ""))
        lines.append(f"{name}: " + ", ".join(parts) + r" $d_0$"
                     + (f" ({bound} of {len(fits)} on a bound)" if bound else ""))
    return "\n".join(lines)


def _draw_profiles(ax, runs, A, lam):
    """The measured sigma_xy/A of the seeds `runs` (their mean), their sigma_L
    and the mean curves of their non-local fits, against y/lambda_n."""
    y = runs[0].result.profiles["y"]
    sigma, err = _profile(runs, "sigma_xy")
    label, style = MEASURED
    ax.errorbar(y / lam, sigma / A, yerr=err / A, label=label, **style)
    label, style = SIGMA_L
    ax.plot(y / lam, seed_mean([a.sigma_local for a in runs])[0] / A, label=label, **style)
    for name, (label, style) in FITS.items():
        curve = mean_fit_curve(runs, name)
        if curve is not None:
            ax.plot(curve[0] / lam, curve[1] / A, label=label, **style)


def _shared_legend(fig, axes, ncol):
    """One legend for `fig`: each label of `axes` once, the kinds of Fig. 3 in
    the order measured, sigma_L, local balance, fits."""
    seen = {}
    for ax in axes:
        for handle, label in zip(*ax.get_legend_handles_labels()):
            seen.setdefault(label, handle)
    order = [MEASURED[0], SIGMA_L[0], BALANCE[0]] + [label for label, _ in FITS.values()]
    labels = sorted(seen, key=lambda label: order.index(label) if label in order else len(order))
    return fig.legend([seen[label] for label in labels], labels, loc="lower center", ncol=ncol,
                      fontsize=7, frameon=False)


def plot_stress_profiles(analyses, law, stem, *, with_local_balance=True):
    """Fig. 3a of one (phi, A, N) group: one panel per mode n (its seeds
    combined); returns (Figure, note): note says why the local balance is
    missing from some panel ('' when drawn in every one)."""
    groups = seed_groups(analyses, lambda a: a.config.mode)
    first = groups[0][0].config
    A = float(first.amplitude)
    ncols = min(len(groups), 2 if len(groups) <= 4 else 3)
    nrows = -(-len(groups) // ncols)
    fig = new_figure((3.9 * ncols, 2.9 * nrows + 0.9))
    axes = np.atleast_1d(fig.subplots(nrows, ncols, sharex=True, squeeze=False)).ravel()
    failed = {}
    for ax, runs in zip(axes, groups):
        top = runs[0]
        n, lam = int(top.config.mode), top.L / top.config.mode
        _draw_profiles(ax, runs, A, lam)
        if with_local_balance:
            sol, why = local_balance(top, law)   # the seeds share A, n, L and (nearly) phi
            if sol is not None:
                label, style = BALANCE
                ax.plot(sol.y / lam, sol.sigma_xy / A, label=label, **style)
            else:
                failed.setdefault(why, []).append(n)
        ax.set_xlim(0.0, 1.0)   # one wavelength
        ax.set_title(rf"$n={n}$, $\lambda_n={lam:.1f}\,d_0$ ({_seeds(runs)})" + "\n"
                     + lengths_text(runs), fontsize=6.5, loc="left")
    for ax in axes[len(groups):]:
        ax.set_visible(False)
    for ax in axes[:len(groups)]:
        if ax.get_subplotspec().is_last_row() or ax is axes[len(groups) - 1]:
            ax.set_xlabel(r"$y/\lambda_n$")
        if ax.get_subplotspec().is_first_col():
            ax.set_ylabel(_STRESS_A)
    if not with_local_balance:
        note = "local balance not drawn (--no-local-balance)"
    else:
        note = "; ".join(f"local FEM balance failed for n={', '.join(map(str, ns))}: {why}"
                         for why, ns in failed.items())
    fig.suptitle(rf"$\phi={first.phi:g}$, $A={A:g}\,d_0/t_0$, $N={first.N}$", fontsize=9)
    _shared_legend(fig, axes, ncol=3)
    if note:
        fig.text(0.01, 0.005, note[:160], fontsize=6, color="0.3", va="bottom")
    fig.tight_layout(rect=(0, 0.09 if nrows == 1 else 0.06, 1, 0.97))
    save(fig, stem)
    return fig, note


def plot_stress_profiles_by_phi(analyses, stem):
    """Fig. 3b: runs of one (A, N, n) at several phi (the seeds of each phi
    combined), measured sigma_xy/A against y/lambda_n with the mean
    fourth-order fits in the colour of their phi."""
    groups = seed_groups(analyses, lambda a: a.config.phi)
    first = groups[0][0].config
    A = float(first.amplitude)
    fig = new_figure((5.5, 4.2))
    ax = fig.subplots()
    for i, (runs, color) in enumerate(zip(groups, _colors(len(groups)))):
        p = runs[0].result.profiles
        lam = runs[0].L / runs[0].config.mode
        sigma, err = _profile(runs, "sigma_xy")
        ax.errorbar(p["y"] / lam, sigma / A, yerr=err / A, fmt="o", mfc="none", ms=3.5,
                    color=color, lw=0.7, label=rf"$\phi={runs[0].config.phi:g}$ ({_seeds(runs)})")
        curve = mean_fit_curve(runs, "4th")
        if curve is not None:   # one legend entry for the fits of every phi
            ax.plot(curve[0] / lam, curve[1] / A, "-", color=color, lw=1.1,
                    label=("" if i == 0 else "_") + "4th-order non-local fits (colour of $\\phi$)")
    ax.set_xlabel(r"$y/\lambda_n$")
    ax.set_ylabel(_STRESS_A)
    ax.set_xlim(0.0, 1.0)
    ax.set_title(rf"$n={first.mode}$, $A={A:g}\,d_0/t_0$, $N={first.N}$", fontsize=9)
    ax.legend(fontsize=6, frameon=False, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2)
    fig.tight_layout()
    save(fig, stem)
    return fig


def _eq6(q, row):
    return row["alpha0"] + row["psi"] * np.abs(q) - row["xi_squared"] * q ** 2


def plain_log_ticks(axis, lo, hi):
    """Major ticks of a log `axis` on [lo, hi] at 1, 2, 5 (more in a short
    range) times powers of ten, labelled as plain numbers; no minor labels."""
    from matplotlib.ticker import FixedLocator, FuncFormatter, NullFormatter

    decades = math.log10(hi / lo)
    subs = (1, 2, 3, 4, 5, 7) if decades < 1 else (1, 2, 5) if decades < 2 else (1,)
    ticks = [m * 10.0 ** e for e in range(math.floor(math.log10(lo)), math.ceil(math.log10(hi)) + 1)
             for m in subs if lo <= m * 10.0 ** e <= hi]
    axis.set_major_locator(FixedLocator(ticks))
    axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    axis.set_minor_formatter(NullFormatter())


def seed_mean_alpha(points):
    """alpha_xy per q_n of `points` (rows of the alpha table of one A): the
    mean over the runs at each q_n with the error of the mean; a DataFrame
    with q_n, alpha_xy, alpha_xy_err, n_runs sorted by q_n."""
    import pandas as pd

    rows = []
    for q, g in points.groupby("q_n", sort=True):
        mean, err = seed_mean(g["alpha_xy"].to_numpy(), g["alpha_xy_err"].to_numpy())
        rows.append(dict(q_n=float(q), alpha_xy=float(mean), alpha_xy_err=float(err), n_runs=len(g)))
    return pd.DataFrame(rows, columns=["q_n", "alpha_xy", "alpha_xy_err", "n_runs"])


def _eq6_label(row):
    if row["xi_squared"] >= 0:
        return rf"Eq. (6): $\psi$={row['psi']:.2f}, $\xi$={row['xi']:.2f} $d_0$"
    return rf"Eq. (6): $\psi$={row['psi']:.2f} $d_0$, $\xi^2$={row['xi_squared']:.2f} $d_0^2$"


def plot_propagator(alpha, eq6, stem):
    """Fig. 4a of one (phi, N): alpha_xy(q_n) per A (rows of the alpha table,
    the runs at one q_n combined: their mean with the error of the mean),
    the Eq. (6) curve with the |q| term per A (rows of the eq6 table, fitted
    to every run) and, in the inset, alpha/alpha0 - 1 (its positive values)
    on double-logarithmic axes with a slope-1 line through the points of the
    smallest A (slow flows). The top of the axes is kept free for the inset
    and the legend."""
    amplitudes = sorted(alpha["amplitude"].unique())
    fig = new_figure((5.5, 4.2))
    ax = fig.subplots()
    inset = ax.inset_axes([0.1, 0.6, 0.34, 0.34])
    q_all = alpha["q_n"].to_numpy()
    grid = np.geomspace(q_all.min() / 1.3, q_all.max() * 1.2, 200)
    values, slow = [], None   # what the main axes show; the inset points of the smallest A
    for A, color in zip(amplitudes, _colors(len(amplitudes))):
        pts = seed_mean_alpha(alpha[alpha["amplitude"] == A])
        runs = int(pts["n_runs"].max())
        ax.errorbar(pts["q_n"], pts["alpha_xy"], yerr=pts["alpha_xy_err"], fmt="o", mfc="none",
                    color=color, ms=4, lw=0.8,
                    label=f"$A={A:g}\\,d_0/t_0$" + (f" (mean of {runs} seeds)" if runs > 1 else ""))
        values += [pts["alpha_xy"] - pts["alpha_xy_err"], pts["alpha_xy"] + pts["alpha_xy_err"]]
        fit = eq6[(eq6["amplitude"] == A) & (eq6["model"] == "with_abs_q")
                  & eq6["status"].str.startswith("fitted")]
        if not len(fit):
            continue
        row = fit.iloc[0]
        curve = _eq6(grid, row)
        ax.plot(grid, curve, "-", color=color, lw=1.2, label=_eq6_label(row))
        values.append(curve)
        excess = pts["alpha_xy"].to_numpy() / row["alpha0"] - 1
        up = excess > 0
        inset.plot(pts["q_n"].to_numpy()[up], excess[up], "o", mfc="none", color=color, ms=3)
        if slow is None and up.any():
            slow = (pts["q_n"].to_numpy()[up], excess[up])
    if slow is not None:   # slope 1 through the geometric mean of the slowest flow's points
        inset.plot(grid, grid * np.exp(np.mean(np.log(slow[1] / slow[0]))), "k:", lw=1.0)
        inset.set_yscale("log")
    inset.set_xscale("log")
    inset.set_xlabel(r"$q_n$ ($1/d_0$)", fontsize=6, labelpad=1)
    inset.set_ylabel(r"$\hat\alpha/\hat\alpha(0)-1$", fontsize=6, labelpad=1)
    inset.tick_params(labelsize=5)
    inset.set_xlim(grid[0], grid[-1])
    plain_log_ticks(inset.xaxis, grid[0], grid[-1])
    from matplotlib.ticker import NullFormatter
    inset.yaxis.set_minor_formatter(NullFormatter())
    ax.set_xscale("log")
    ax.set_xlim(grid[0], grid[-1])
    plain_log_ticks(ax.xaxis, grid[0], grid[-1])
    lo = min(float(np.nanmin(v)) for v in values)
    hi = max(float(np.nanmax(v)) for v in values)
    span = hi - lo if hi > lo else 1.0
    ax.set_ylim(lo - 0.05 * span, hi + 0.9 * span)   # the top 45 %: inset and legend
    ax.set_xlabel(r"$q_n$ ($1/d_0$)")
    ax.set_ylabel(r"$\hat\alpha(q_n)$")
    row = alpha.iloc[0]
    ax.set_title(rf"$\phi={row['phi']:g}$, $N={row['N']}$", fontsize=9)
    ax.legend(fontsize=6, frameon=False, loc="upper right")
    fig.tight_layout()
    save(fig, stem)
    return fig


# (column, error column, label, marker, filled)
LENGTHS = (("eq6_psi", "eq6_psi_err", r"$\psi$ (Eq. 6)", "o", False),
           ("eq6_xi", "eq6_xi_err", r"$\xi$ (Eq. 6)", "s", False),
           ("eq6_quadratic_xi", "eq6_quadratic_xi_err", r"$\xi$ (Eq. 6 without $|q|$)", "v", False),
           ("xi_2nd", "xi_2nd_err", r"$\xi$ (2nd order)", "D", True),
           ("xi_4th", "xi_4th_err", r"$\xi$ (4th order)", "s", True),
           ("zeta_4th", "zeta_4th_err", r"$\zeta$ (4th order)", "^", True))


def plot_lengths(lengths, stem):
    """Fig. 4b-c from the lengths table: (b) against phi, one series per A
    and length; (c) against A, one per phi and length. Open symbols Eq. (6),
    filled the non-local fits; NaN lengths (not fitted, or every run's fit
    on a bound) are left out. The lengths at one abscissa are set a few
    points apart so their error bars do not cover each other; the legend
    gives the symbol of each length once and the colour of each series."""
    from matplotlib.lines import Line2D
    from matplotlib.transforms import offset_copy

    fig = new_figure((9.0, 4.0))
    ax_phi, ax_a = fig.subplots(1, 2)
    shown = [c for c in LENGTHS if np.isfinite(lengths[c[0]].to_numpy(dtype=float)).any()]
    for ax, x, series, name in ((ax_phi, "phi", "amplitude", "A"), (ax_a, "amplitude", "phi", r"\phi")):
        values = sorted(lengths[series].unique())
        colors = _colors(len(values))
        for v, color in zip(values, colors):
            rows = lengths[lengths[series] == v].sort_values(x)
            for k, (col, err, label, marker, filled) in enumerate(shown):
                ok = np.isfinite(rows[col].to_numpy(dtype=float))
                if not ok.any():
                    continue
                dodge = offset_copy(ax.transData, fig=fig, x=4.0 * (k - (len(shown) - 1) / 2),
                                    units="points")
                xs, ys, es = (rows[c].to_numpy(dtype=float)[ok] for c in (x, col, err))
                ax.errorbar(xs, ys, yerr=es, fmt=marker, ls="-", lw=0.7, ms=4, color=color,
                            mfc=color if filled else "none", transform=dodge)
                es = np.nan_to_num(es)   # the limits of what is drawn off transData
                ax.update_datalim(np.column_stack([np.r_[xs, xs], np.r_[ys - es, ys + es]]))
        handles = [Line2D([], [], marker=m, ls="none", color="k", mfc="k" if f else "none", label=lab)
                   for _, _, lab, m, f in shown]
        handles += [Line2D([], [], color=c, lw=2, label=f"${name}={v:g}$") for v, c in zip(values, colors)]
        ax.set_ylabel(r"length ($d_0$)")
        ax.axhline(0.0, color="0.7", lw=0.5, zorder=0)
        if shown:
            ax.legend(handles=handles, fontsize=6, frameon=False, loc="upper right", ncol=2)
    ax_phi.set_xlabel(r"$\phi$")
    ax_a.set_xlabel(r"$A$ ($d_0/t_0$)")
    ax_a.set_xscale("log")
    ax_phi.set_title("(b)", fontsize=9)
    ax_a.set_title("(c)", fontsize=9)
    for ax in (ax_phi, ax_a):   # room for the legend above the points
        ax.autoscale_view()
        lo, hi = ax.get_ylim()
        ax.set_ylim(lo, hi + 0.35 * (hi - lo))
    fig.tight_layout()
    save(fig, stem)
    return fig


def _tag(**values):
    return "_".join(f"{k}{v:g}" if isinstance(v, float) else f"{k}{v}" for k, v in values.items())


def write_figures(analyses, frames, law, directory, *, with_local_balance=True):
    """Every figure of an analysis into `directory`: fig1b_TAG, fig3a_TAG per
    (phi, A, N) group, fig3b_TAG per (A, N, n) with several phi, fig4a_TAG
    per (phi, N), fig4bc; returns (stems written, notes: one line per figure
    that lacks a part, such as a failed local balance)."""
    from pathlib import Path

    directory = Path(directory)
    stems, notes = [], []
    groups = {}
    for a in analyses:
        groups.setdefault((float(a.config.phi), float(a.config.amplitude), int(a.config.N)), []).append(a)
    for (phi, A, N), runs in sorted(groups.items()):
        tag = _tag(phi=phi, A=A, N=N)
        plot_flow_curves(runs, law, directory / f"fig1b_{tag}")
        _, note = plot_stress_profiles(runs, law, directory / f"fig3a_{tag}",
                                       with_local_balance=with_local_balance)
        stems += [directory / f"fig1b_{tag}", directory / f"fig3a_{tag}"]
        if note:
            notes.append(f"fig3a_{tag}: {note}")
    by_mode = {}
    for a in analyses:
        by_mode.setdefault((float(a.config.amplitude), int(a.config.N), int(a.config.mode)), []).append(a)
    for (A, N, n), runs in sorted(by_mode.items()):
        if len({a.config.phi for a in runs}) > 1:
            stem = directory / f"fig3b_{_tag(A=A, N=N, n=n)}"
            plot_stress_profiles_by_phi(runs, stem)
            stems.append(stem)
    alpha, eq6 = frames["alpha"], frames["eq6"]
    for (phi, N), pts in alpha.groupby(["phi", "N"], sort=True):
        stem = directory / f"fig4a_{_tag(phi=float(phi), N=int(N))}"
        plot_propagator(pts, eq6[(eq6["phi"] == phi) & (eq6["N"] == N)], stem)
        stems.append(stem)
    plot_lengths(frames["lengths"], directory / "fig4bc")
    stems.append(directory / "fig4bc")
    return stems, notes
