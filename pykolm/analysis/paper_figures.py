"""The paper's figures of a study's analysis (Saitoh & Tighe, PRL 122, 188001):

- :func:`plot_flow_curves` (Fig. 1b): sigma_xy(y)/A against gdot(y)/A,
  parametric in y, one closed curve per mode n of a (phi, A, N) group, with
  the local law's curve (n -> 0) at the group's mean phi;
- :func:`plot_stress_profiles` (Fig. 3a): the measured sigma_xy(y)/A of a
  group's runs against y/lambda_n with error bars, the local stress sigma_L
  of the measured profiles (diamonds), the local FEM balance with migration
  (fem.solve_local_balance, for the run of the highest mode; where it fails
  the figure says so) and the second- and fourth-order fits;
- :func:`plot_stress_profiles_by_phi` (Fig. 3b): the same at one (A, N, n)
  across phi, with the fourth-order fits;
- :func:`plot_propagator` (Fig. 4a): alpha(q_n) per A with the Eq. (6) curves
  and the inset of alpha/alpha0 - 1 on double-logarithmic axes;
- :func:`plot_lengths` (Fig. 4b-c): psi, xi (Eq. 6, open symbols) and the
  non-local xi, zeta (filled) against phi and against A.

Each draws on an Agg canvas (no pyplot state) and writes STEM.png and
STEM.pdf atomically (the PDF without a creation date, so the same data give
the same files); each returns the Figure. Units: lengths d0, stresses and
shear rates divided by the amplitude A (d0/t0).
"""
import numpy as np

from .figures import _figure
from ..runs.atomic import atomic_path

FORMATS = ("png", "pdf")
_STRESS_A = r"$\sigma_{xy}/A$ ($k\,t_0/d_0$)"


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


def _by_mode(analyses):
    return sorted(analyses, key=lambda a: (a.config.mode, a.key))


def plot_flow_curves(analyses, law, stem):
    """Fig. 1b of one (phi, A, N) group of RunAnalysis `analyses`."""
    runs = _by_mode(analyses)
    A = float(runs[0].config.amplitude)
    fig = _figure((5.0, 3.8))
    ax = fig.subplots()
    gmax = 0.0
    for a, color in zip(runs, _colors(len(runs))):
        g, s = a.result.profiles["shear_rate"], a.result.profiles["sigma_xy"]
        g, s = np.append(g, g[0]), np.append(s, s[0])   # periodic: close the curve
        ax.plot(g / A, s / A, "-", color=color, lw=1.2, label=f"$n={a.config.mode}$")
        gmax = max(gmax, float(np.nanmax(np.abs(g))))
    phi = float(np.mean([a.mean_phi for a in runs]))
    grid = np.linspace(-gmax, gmax, 201)
    ax.plot(grid / A, law.sigma_xy.stress(np.full_like(grid, phi), grid) / A, "k:", lw=1.5,
            label=rf"local law, $n\to 0$ ($\phi={phi:.3f}$)")
    ax.set_xlabel(r"$\dot\gamma/A$ ($1/d_0$)")
    ax.set_ylabel(_STRESS_A)
    ax.set_title(rf"$\phi={runs[0].config.phi:g}$, $A={A:g}$, $N={runs[0].config.N}$", fontsize=9)
    ax.legend(fontsize=7, frameon=False)
    fig.tight_layout()
    save(fig, stem)
    return fig


def local_balance(a, law):
    """The local FEM balance with migration (fem.solve_local_balance) of run
    `a`'s flow at its mean phi, or the one-line reason it failed."""
    from ..fem import solve_local_balance
    cfg = a.config
    try:
        return solve_local_balance(law.sigma_xy, law.sigma_yy, amplitude=float(cfg.amplitude),
                                   mode=int(cfg.mode), L=a.L, phi_mean=a.mean_phi), ""
    except (RuntimeError, ValueError, FloatingPointError) as exc:
        return None, " ".join(str(exc).split())


def _fit_curves(ax, a, A, color, scale, orders=("2nd", "4th")):
    from ..fem import model_profile
    if a.nonlocal_fits is None:
        return
    fine = np.linspace(0.0, a.L, 8 * len(a.result.profiles["y"]), endpoint=False)
    for name, ls in (("2nd", "--"), ("4th", "-")):
        fit = a.nonlocal_fits.fits.get(name)
        if fit is None or name not in orders:
            continue
        zeta = rf", $\zeta$={fit.zeta:.2g}" if fit.zeta is not None else ""
        ax.plot(fine / scale, model_profile(fit, fine) / A, ls=ls, color=color, lw=1.1,
                label=rf"{name} order ($\xi$={fit.xi:.2g}{zeta} $d_0$)")


def plot_stress_profiles(analyses, law, stem, *, with_local_balance=True):
    """Fig. 3a of one (phi, A, N) group; returns (Figure, note): note says
    why the local balance is missing ('' when drawn)."""
    runs = _by_mode(analyses)
    A = float(runs[0].config.amplitude)
    fig = _figure((8.0, 4.2))
    ax = fig.subplots()
    for a, color in zip(runs, _colors(len(runs))):
        p, e = a.result.profiles, a.result.errors
        lam = a.L / a.config.mode
        ax.errorbar(p["y"] / lam, p["sigma_xy"] / A, yerr=e["sigma_xy"] / A, fmt="o", mfc="none",
                    ms=3.5, color=color, lw=0.7, label=f"$n={a.config.mode}$ measured")
        ax.plot(p["y"] / lam, a.sigma_local / A, "D", color=color, ms=3.0, ls="none",
                label=rf"$\sigma^L$ of the measured $\phi$, $\dot\gamma$")
        _fit_curves(ax, a, A, color, lam)
    note = "local balance not drawn (--no-local-balance)"
    if with_local_balance:
        top = runs[-1]
        sol, why = local_balance(top, law)
        if sol is not None:
            lam = top.L / top.config.mode
            ax.plot(sol.y / lam, sol.sigma_xy / A, "k:", lw=1.5,
                    label=f"local FEM balance with migration, $n={top.config.mode}$")
            note = ""
        else:
            note = f"local FEM balance failed for n={top.config.mode}: {why}"
    if note:
        ax.text(0.01, 0.01, note[:110], transform=ax.transAxes, fontsize=6, color="0.3", va="bottom")
    ax.set_xlabel(r"$y/\lambda_n$")
    ax.set_ylabel(_STRESS_A)
    ax.set_xlim(0.0, 1.0)   # one wavelength of each run
    ax.set_title(rf"$\phi={runs[0].config.phi:g}$, $A={A:g}$, $N={runs[0].config.N}$", fontsize=9)
    ax.legend(fontsize=5.5, frameon=False, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    save(fig, stem)
    return fig, note


def plot_stress_profiles_by_phi(analyses, stem):
    """Fig. 3b: runs of one (A, N, n) at several phi, measured sigma_xy/A
    against y/lambda_n with the fourth-order fits."""
    runs = sorted(analyses, key=lambda a: (a.config.phi, a.key))
    A = float(runs[0].config.amplitude)
    fig = _figure((5.5, 4.0))
    ax = fig.subplots()
    for a, color in zip(runs, _colors(len(runs))):
        p, e = a.result.profiles, a.result.errors
        lam = a.L / a.config.mode
        ax.errorbar(p["y"] / lam, p["sigma_xy"] / A, yerr=e["sigma_xy"] / A, fmt="o", mfc="none",
                    ms=3.5, color=color, lw=0.7, label=rf"$\phi={a.config.phi:g}$")
        _fit_curves(ax, a, A, color, lam, orders=("4th",))
    ax.set_xlabel(r"$y/\lambda_n$")
    ax.set_ylabel(_STRESS_A)
    ax.set_title(rf"$n={runs[0].config.mode}$, $A={A:g}$, $N={runs[0].config.N}$", fontsize=9)
    ax.legend(fontsize=6, frameon=False)
    fig.tight_layout()
    save(fig, stem)
    return fig


def _eq6(q, row):
    return row["alpha0"] + row["psi"] * np.abs(q) - row["xi2"] * q ** 2


def plot_propagator(alpha, eq6, stem):
    """Fig. 4a of one (phi, N): alpha_xy(q_n) with jackknife errors per A
    (rows of the alpha table), the Eq. (6) curve with the |q| term per A
    (rows of the eq6 table) and the inset alpha/alpha0 - 1 (its positive
    values) on double-logarithmic axes with a slope-1 line."""
    amplitudes = sorted(alpha["amplitude"].unique())
    fig = _figure((5.5, 4.0))
    ax = fig.subplots()
    inset = ax.inset_axes([0.2, 0.14, 0.32, 0.32])
    q_all = alpha["q_n"].to_numpy()
    grid = np.geomspace(q_all.min() / 1.5, q_all.max() * 1.2, 200)
    shown = []   # (alpha/alpha0 - 1) / q of the inset's points
    for A, color in zip(amplitudes, _colors(len(amplitudes))):
        pts = alpha[alpha["amplitude"] == A].sort_values("q_n")
        ax.errorbar(pts["q_n"], pts["alpha_xy"], yerr=pts["alpha_xy_err"], fmt="o", mfc="none",
                    color=color, ms=4, lw=0.8, label=f"$A={A:g}$")
        fit = eq6[(eq6["amplitude"] == A) & (eq6["model"] == "with_abs_q") & (eq6["status"] == "fitted")]
        alpha0 = None
        if len(fit):
            row = fit.iloc[0]
            alpha0 = row["alpha0"]
            ax.plot(grid, _eq6(grid, row), "-", color=color, lw=1.2,
                    label=rf"Eq. (6): $\psi$={row['psi']:.2g}, $\xi$={row['xi']:.2g} $d_0$")
        if alpha0:
            excess = pts["alpha_xy"].to_numpy() / alpha0 - 1
            up = excess > 0
            inset.plot(pts["q_n"].to_numpy()[up], excess[up], "o", mfc="none", color=color, ms=3)
            shown += list(excess[up] / pts["q_n"].to_numpy()[up])
    # slope 1 through the geometric mean of the points shown
    inset.plot(grid, grid * (np.exp(np.mean(np.log(shown))) if shown else 1.0), "k:", lw=1.0)
    inset.set_xscale("log")
    inset.set_yscale("log")
    inset.set_xlabel(r"$q_n$ ($1/d_0$)", fontsize=6)
    inset.set_ylabel(r"$\hat\alpha/\hat\alpha(0)-1$", fontsize=6)
    inset.tick_params(labelsize=5)
    ax.set_xscale("log")
    from matplotlib.ticker import NullFormatter
    for axis in (ax.xaxis, inset.xaxis, inset.yaxis):   # minor labels of a short decade overlap
        axis.set_minor_formatter(NullFormatter())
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
           ("xi_4th", "xi_4th_err", r"$\xi$ (4th order)", "s", True),
           ("zeta_4th", "zeta_4th_err", r"$\zeta$ (4th order)", "^", True))


def plot_lengths(lengths, stem):
    """Fig. 4b-c from the lengths table: (b) against phi, one series per A
    and length; (c) against A, one per phi and length. Open symbols Eq. (6),
    filled the non-local fits; NaN lengths (not fitted) are left out."""
    fig = _figure((9.0, 3.8))
    ax_phi, ax_a = fig.subplots(1, 2)
    for ax, x, series in ((ax_phi, "phi", "amplitude"), (ax_a, "amplitude", "phi")):
        values = sorted(lengths[series].unique())
        for v, color in zip(values, _colors(len(values))):
            rows = lengths[lengths[series] == v].sort_values(x)
            for col, err, label, marker, filled in LENGTHS:
                ok = np.isfinite(rows[col].to_numpy(dtype=float))
                if not ok.any():
                    continue
                ax.errorbar(rows[x][ok], rows[col][ok], yerr=rows[err][ok], fmt=marker, ls="-",
                            lw=0.7, ms=4, color=color, mfc=color if filled else "none",
                            label=f"{label}, {'A' if series == 'amplitude' else 'phi'}={v:g}")
        ax.set_ylabel(r"length ($d_0$)")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=5.5, frameon=False)
    ax_phi.set_xlabel(r"$\phi$")
    ax_a.set_xlabel(r"$A$ ($d_0/t_0$)")
    ax_a.set_xscale("log")
    ax_phi.set_title("(b)", fontsize=9)
    ax_a.set_title("(c)", fontsize=9)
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
