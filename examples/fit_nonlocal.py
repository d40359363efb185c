"""Synthetic Kolmogorov stress profile -> local / 2nd / 4th order fits -> figure.

    python examples/fit_nonlocal.py [--out DIR]

1. Local model with migration (Eqs. 3-4, an illustrative Eq. (1) law with a
   yield stress above phi_J) gives the local stress sigma_L(y) on L = 20 d0.
2. A "measured" profile is made from it with the fourth-order non-local model
   (xi = 1.2, zeta = 1.0 d0), binned on 64 centred bins, plus 1% noise.
3. pykolm.fem.compare_models fits the local, 2nd and 4th order models; the
   table, the lengths and a figure in the style of the paper's Fig. 3 are
   written (fit_nonlocal.png in --out).
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from pykolm.fem import LocalLaw, compare_models, model_profile, solve_local_balance, solve_nonlocal  # noqa: E402

PHI_J = 0.842


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=".", help="output directory")
    args = parser.parse_args(argv)

    L, A, mode = 20.0, 1e-3, 1
    eta_s = LocalLaw(1.0, 0.5, 2.0, 10.0, PHI_J, yield_stress=lambda p: 0.5 * (p - PHI_J))
    eta_c = LocalLaw(0.5, 0.5, 2.0, 10.0, PHI_J, yield_stress=lambda p: 1.0 * (p - PHI_J))
    local = solve_local_balance(eta_s, eta_c, amplitude=A, mode=mode, L=L, phi_mean=0.80)
    print(f"local model: phi in [{local.phi.min():.4f}, {local.phi.max():.4f}], "
          f"sigma_yy = {local.sigma_yy[0]:.4g}, sigma_xy change over the last eps step "
          f"{local.eps_change:.2%}")

    bins = (np.arange(64) + 0.5) * L / 64
    # local stress on the bins (nodes are finer than the bins)
    sigma_L = np.interp(bins, np.append(local.y, L), np.append(local.sigma_xy, local.sigma_xy[0]))
    xi_true, zeta_true = 1.2, 1.0
    clean = solve_nonlocal(bins, sigma_L, L, xi=xi_true, zeta=zeta_true)
    err = np.full(bins.size, 0.01 * np.abs(clean).max())
    measured = clean + err * np.random.default_rng(2019).standard_normal(bins.size)

    cmp = compare_models(bins, measured, sigma_L, L, sigma_err=err)
    print(cmp.table())
    print(f"true: xi = {xi_true}, zeta = {zeta_true}")

    fine = np.linspace(0.0, L, 512, endpoint=False)
    fig, ax = plt.subplots(figsize=(5.0, 3.6))
    ax.errorbar(bins, measured / A, yerr=err / A, fmt="p", mfc="none", color="k", ms=4, lw=0.7,
                label="synthetic data")
    for name, color, ls in (("local", "k", ":"), ("2nd", "tab:blue", "--"), ("4th", "tab:red", "-")):
        ax.plot(fine, model_profile(cmp.fits[name], fine) / A, color=color, ls=ls, label=name)
    ax.set_xlabel(r"$y/d_0$")
    ax.set_ylabel(r"$\sigma_{xy}/A$")
    ax.legend(frameon=False, fontsize=8)
    fig.tight_layout()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / "fit_nonlocal.png", dpi=150)
    print(f"wrote {out / 'fit_nonlocal.png'}")
    return cmp


if __name__ == "__main__":
    main()
