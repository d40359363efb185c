"""Figures of a Kolmogorov-flow run (Saitoh & Tighe, PRL 122, 188001, Figs. 1a, 2, 3).

- :func:`plot_snapshot`: disks coloured by v_x / A (clipped to [-1, 1]) with the
  contact-force network, line width proportional to the force (Fig. 1a).
- :func:`plot_profiles`: v_x/A, shear rate/A, sigma_xy/A and phi versus y/lambda_n
  with standard errors (Fig. 2a-d).
- :func:`plot_fit`: a measured sigma_xy(y) with the local, second- and
  fourth-order models fitted to it (Fig. 3a style; ``pykolm fit``).

Each builds a :class:`matplotlib.figure.Figure` on an Agg canvas (no pyplot, so no
global figure state), save it atomically (temporary file in the target directory,
then ``os.replace``) in the format given by the file suffix (default PNG), and
return the Figure for inspection. Units: lengths d0, velocities and stresses
divided by the forcing amplitude A (d0/t0; stress in k/d0 units, k = 1).
"""
from pathlib import Path

import numpy as np

from ..runs.atomic import atomic_path

#: Jamming area fraction drawn in the phi panel (Fig. 2d, red line).
PHI_J = 0.842
#: Diverging colour map for v_x / A.
CMAP = "RdBu_r"


def new_figure(figsize):
    """A matplotlib Figure of `figsize` (inches) on its own Agg canvas: no
    pyplot, so no global figure state and no display needed; save it with
    :func:`save_figure`."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig, path, *, dpi=150):
    """Save `fig` to `path` atomically; the format comes from the suffix (default png)."""
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=path.suffix[1:].lower() or "png", dpi=dpi)
    return path


def _minimum_image(d, L, offset=0.0):
    """Minimum-image separation vectors (M, 2) in a box with Lees-Edwards offset."""
    d = np.array(d, dtype=float)
    ky = np.round(d[:, 1] / L)
    d[:, 1] -= ky * L
    d[:, 0] -= ky * offset
    d[:, 0] -= L * np.round(d[:, 0] / L)
    return d


def _outside(p, L):
    return (p[:, 0] < 0) | (p[:, 0] >= L) | (p[:, 1] < 0) | (p[:, 1] >= L)


def _disk_images(pos, radii, L, offset=0.0):
    """Indices and positions of the disks plus the periodic images of those that
    cut the box edges (so the box looks filled edge to edge)."""
    idx = [np.arange(len(pos))]
    out = [pos]
    for sx in (-1, 0, 1):
        for sy in (-1, 0, 1):
            if sx == 0 and sy == 0:
                continue
            shifted = pos + np.array([sx * L + sy * offset, sy * L])
            lo = shifted - radii[:, None]
            hi = shifted + radii[:, None]
            keep = (hi[:, 0] > 0) & (lo[:, 0] < L) & (hi[:, 1] > 0) & (lo[:, 1] < L)
            if np.any(keep):
                idx.append(np.flatnonzero(keep))
                out.append(shifted[keep])
    return np.concatenate(idx), np.concatenate(out)


def contact_segments(positions, L, i, j, offset=0.0):
    """Line segments (M, 2, 2) between contact centres, minimum image.

    A contact across the periodic boundary gives two segments, one from each
    centre towards the other's nearest image; both are clipped by the axes.
    Returns (segments, contact index of each segment).
    """
    pos = np.asarray(positions, dtype=float)
    i = np.asarray(i, dtype=np.intp)
    j = np.asarray(j, dtype=np.intp)
    if i.size == 0:
        return np.zeros((0, 2, 2)), np.zeros(0, dtype=np.intp)
    d = _minimum_image(pos[j] - pos[i], L, offset)
    a = pos[i]
    b = a + d
    seg = [np.stack([a, b], axis=1)]
    which = [np.arange(i.size)]
    cross = np.flatnonzero(_outside(b, L))
    if cross.size:
        a2 = pos[j[cross]]
        seg.append(np.stack([a2, a2 - d[cross]], axis=1))
        which.append(cross)
    return np.concatenate(seg), np.concatenate(which)


def plot_snapshot(state, velocities, contacts, amplitude, path, *, cmap=CMAP, size=7.0,
                  dpi=150, max_linewidth=None, title=None):
    """Fig. 1a: disks coloured by v_x / A with the contact-force network.

    state: a pykolm.State (positions in [0, L)^2, radii, L, shear_offset).
    velocities: (N, 2) disk velocities (v = u + F/eta; only v_x is used).
    contacts: (i, j, overlap) arrays of overlapping pairs; the force magnitude is
        the overlap (k = 1). None or empty: no force lines.
    amplitude: the forcing amplitude A (> 0); colours are v_x / A clipped to
        [-1, 1] on a diverging map centred on 0 (colorbar shown).
    Disks are drawn with their true radii in data units (an EllipseCollection,
    periodic images of disks cutting an edge included); contact lines are a
    LineCollection between centres (minimum image; lines across the boundary
    are drawn as both halves, clipped at the box) with width proportional to
    the force, the largest `max_linewidth` points (default: 40% of a small
    disk's diameter on the page, at least 0.3 pt). Equal aspect, box [0, L]^2.
    Returns the Figure (already saved to `path`).
    """
    from matplotlib.collections import EllipseCollection, LineCollection
    from matplotlib.colors import Normalize

    amplitude = float(amplitude)
    if not np.isfinite(amplitude) or amplitude <= 0:
        raise ValueError(f"amplitude={amplitude!r} is invalid: expected a finite number > 0")
    pos = np.asarray(state.positions, dtype=float)
    radii = np.asarray(state.radii, dtype=float)
    L = float(state.L)
    offset = float(getattr(state, "shear_offset", 0.0))
    vel = np.asarray(velocities, dtype=float)
    if vel.shape != pos.shape:
        raise ValueError(f"velocities have shape {vel.shape}: expected {pos.shape}")

    fig = new_figure((size * 1.2, size))
    ax = fig.add_axes([0.06, 0.06, 0.76, 0.88])
    cax = fig.add_axes([0.85, 0.15, 0.03, 0.7])
    ax.set_xlim(0.0, L)
    ax.set_ylim(0.0, L)
    ax.set_aspect("equal")
    ax.set_xlabel(r"$x/d_0$")
    ax.set_ylabel(r"$y/d_0$")
    if title:
        ax.set_title(title)

    color = np.clip(vel[:, 0] / amplitude, -1.0, 1.0)
    idx, centres = _disk_images(pos, radii, L, offset)
    disks = EllipseCollection(2 * radii[idx], 2 * radii[idx], np.zeros(idx.size), units="xy",
                              offsets=centres, offset_transform=ax.transData,
                              cmap=cmap, norm=Normalize(vmin=-1.0, vmax=1.0),
                              edgecolors="0.25", linewidths=0.15)
    disks.set_array(color[idx])
    ax.add_collection(disks)
    fig.colorbar(disks, cax=cax, label=r"$v_{x}/A$")

    if contacts is not None and len(contacts[0]):
        ci, cj, overlap = (np.asarray(c) for c in contacts)
        force = np.abs(np.asarray(overlap, dtype=float))
        fmax = float(force.max()) if force.size else 0.0
        if fmax > 0:
            if max_linewidth is None:
                points_per_d0 = size * 0.88 * 72.0 / L
                max_linewidth = max(0.3, 0.4 * points_per_d0 * 2 * float(radii.min()))
            seg, which = contact_segments(pos, L, ci, cj, offset)
            lines = LineCollection(seg, linewidths=max_linewidth * force[which] / fmax,
                                   colors="k", capstyle="round")
            ax.add_collection(lines)
    return _finish(fig, path, dpi)


def _finish(fig, path, dpi):
    save_figure(fig, path, dpi=dpi)
    return fig


def _as_list(result):
    if isinstance(result, (list, tuple)):
        return list(result)
    return [result]


def _on_wavelengths(y, fold):
    """y / lambda_n as it is, or folded onto one wavelength [0, 1)."""
    return y % 1.0 if fold else y


def plot_profiles(result, path, *, dpi=150, size=(9.0, 7.0)):
    """Fig. 2a-d in a 2x2 grid versus y / lambda_n (lambda_n = L / n):

    (a) v_x/A with error bars and the imposed u/A dashed,
    (b) shear rate/A, (c) sigma_xy/A with sigma_xy_mop/A (method of planes, at
    the bin edges) as a second marker, (d) phi with phi_J = 0.842 in red.

    result: a KolmogorovResult (profiles, errors, config, metadata) or a list of
    them (overlaid, labelled by n, as in the paper: each folded onto one
    wavelength, y / lambda_n in [0, 1), so that every n shares the axis).
    Returns the Figure.
    """
    results = _as_list(result)
    if not results:
        raise ValueError("plot_profiles needs at least one result")
    fig = new_figure(size)
    axes = fig.subplots(2, 2, sharex=True).ravel()
    panels = [("v_x", r"$v_x/A$", True), ("shear_rate", r"$\dot\gamma/A$ ($d_0^{-1}$)", True),
              ("sigma_xy", r"$\sigma_{xy}/A$ ($k\,t_0/d_0$)", True), ("phi", r"$\phi$", False)]
    many = len(results) > 1
    for k, res in enumerate(results):
        cfg = res.config
        A = float(cfg.amplitude)
        n = int(cfg.mode)
        L = float(res.metadata["L"])
        lam = L / n
        prof = res.profiles
        errs = getattr(res, "errors", None) or {}
        y = _on_wavelengths(np.asarray(prof["y"], dtype=float) / lam, fold=many)
        order = np.argsort(y, kind="stable")
        color = f"C{k % 10}"
        label = f"$n={n}$" if many else None
        for ax, (key, ylabel, scaled) in zip(axes, panels):
            if key not in prof:
                continue
            scale = A if scaled else 1.0
            val = np.asarray(prof[key], dtype=float) / scale
            err = errs.get(key)
            err = None if err is None else np.asarray(err, dtype=float) / scale
            ax.errorbar(y, val, yerr=err, fmt="o", ms=3, lw=0.8, capsize=1.5, color=color,
                        label=label if key == "v_x" else None)
            ax.set_ylabel(ylabel)
        if "u" in prof:
            axes[0].plot(y[order], (np.asarray(prof["u"], dtype=float) / A)[order], "--", color=color, lw=1,
                         label=None if many else r"$u/A$")
        mop = prof.get("sigma_xy_mop")
        if mop is not None and "y_edges" in prof:
            mop = np.asarray(mop, dtype=float) / A
            edges = np.asarray(prof["y_edges"], dtype=float)
            ye = edges if mop.size == edges.size else edges[:mop.size]
            mop_err = errs.get("sigma_xy_mop")
            mop_err = None if mop_err is None else np.asarray(mop_err, dtype=float) / A
            axes[2].errorbar(_on_wavelengths(ye / lam, fold=many), mop, yerr=mop_err, fmt="x", ms=4, lw=0.8, color=color,
                             alpha=0.8, label=None if many else "method of planes")
    axes[3].axhline(PHI_J, color="red", lw=1.2, label=r"$\phi_J$")
    for ax, letter in zip(axes, "abcd"):
        ax.set_title(f"({letter})", loc="left", fontsize="medium")
        if letter != "d":
            ax.axhline(0.0, color="0.7", lw=0.5, zorder=0)
        ax.grid(alpha=0.2)
    for ax in axes[2:]:
        ax.set_xlabel(r"$y/\lambda_n$")
    for ax in (axes[0], axes[2], axes[3]):
        handles, _ = ax.get_legend_handles_labels()
        if handles:
            ax.legend(fontsize="small", loc="best", framealpha=0.8)
    cfg = results[0].config
    fig.suptitle(rf"Kolmogorov flow: $N={cfg.N}$, $\phi={cfg.phi:g}$, $A={cfg.amplitude:g}$"
                 + ("" if many else rf", $n={cfg.mode}$"))
    fig.tight_layout()
    return _finish(fig, path, dpi)


# line colour and style of each model in plot_fit
_FIT_STYLES = {"local": ("k", ":"), "2nd": ("tab:blue", "--"), "4th": ("tab:red", "-")}


def plot_fit(y, sigma_xy, comparison, L, path, *, sigma_xy_err=None, title=None, dpi=150,
             size=(5.0, 3.6)):
    """Fig. 3a style: the measured sigma_xy at the bins ``y`` (d0, error bars
    ``sigma_xy_err`` where given) and, on a grid 8 times finer over the period
    L, each model of ``comparison`` (a :class:`pykolm.fem.ModelComparison`):
    the local stress and the fitted 2nd / 4th order non-local profiles, with
    their xi and zeta in the legend. Returns the Figure."""
    from ..fem import model_profile  # scipy + scikit-fem: only when a fit is drawn

    y = np.asarray(y, dtype=float)
    fine = np.linspace(0.0, L, 8 * y.size, endpoint=False)
    fig = new_figure(size)
    ax = fig.subplots()
    ax.errorbar(y, sigma_xy, yerr=sigma_xy_err, fmt="o", mfc="none", ms=4, color="k", lw=0.8,
                label="measured")
    for name, fit in comparison.fits.items():
        color, ls = _FIT_STYLES[name]
        if name == "local":
            label = r"local $\sigma^L$"
        elif name == "2nd":
            label = rf"2nd order, $\xi$={fit.xi:.3g} $d_0$"
        else:
            label = rf"4th order, $\xi$={fit.xi:.3g} $d_0$, $\zeta$={fit.zeta:.3g} $d_0$"
        ax.plot(fine, model_profile(fit, fine), color=color, ls=ls, lw=1.4, label=label)
    ax.set_xlabel(r"$y$ ($d_0$)")
    ax.set_ylabel(r"$\sigma_{xy}$ ($k$)")
    ax.set_xlim(0.0, L)
    ax.legend(fontsize=7, frameon=False)
    if title:
        ax.set_title(title, fontsize=8)
    fig.tight_layout()
    return _finish(fig, path, dpi)
