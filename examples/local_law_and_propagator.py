"""The paper's analysis chain end to end, scaled down: simple shear -> local law
-> Kolmogorov runs -> local stress -> propagator alpha(q_n) -> Eq. (6).

1. Simple shear (Lees-Edwards) over a small (phi, gdot) grid: steady sigma_xy
   with block errors (pykolm.run_shear; the power balance is printed).
2. Eq. (1) below jamming fitted to them (pykolm.fit_local_law -> a LocalLaw).
3. Kolmogorov runs at modes n = 1, 2, 3 (pykolm.run_kolmogorov).
4. Per run: alpha(q_n) = sigma_hat_xy / sigma_hat_L, sigma_L from the law at the
   measured phi(y) and shear rate (pykolm.measure_propagator).
5. alpha0 + psi |q| - (xi q)^2 through the three points (pykolm.fit_propagator).

    python examples/local_law_and_propagator.py [--out DIR]

The defaults take about 20 s on 2 cores (the systems are small), with large
amplitudes and short windows. The paper's runs are N = 131072 at A = 1e-3 over
20 <= A t/d0 <= 50 (hours each).
"""
import argparse
from pathlib import Path

import numpy as np

import pykolm

N_SHEAR, PHIS, RATES = 1024, (0.78, 0.80, 0.82), (3e-4, 1e-3, 3e-3, 1e-2)  # the flows reach |gdot| ~ 1e-3
N_FLOW, PHI, AMPLITUDE, MODES, WINDOW = 2048, 0.80, 1e-2, (1, 2, 3), (3.0, 9.0)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="local-law-and-propagator", help="output directory")
    out = Path(parser.parse_args(argv).out)

    points = [pykolm.run_shear(N_SHEAR, phi, rate) for phi in PHIS for rate in RATES]
    for p in points:
        print(f"shear  phi={p.phi:.2f} gdot={p.rate:.0e}: sigma_xy = {p.sigma_xy:.4g} +- "
              f"{p.sigma_xy_err:.2g}, power balance residual {p.power_residual:.1%}")
    fit = pykolm.fit_local_law([p.phi for p in points], [p.rate for p in points],
                               [p.sigma_xy for p in points], [p.sigma_xy_err for p in points])
    print(f"Eq. (1), phi_J = {fit.phi_J}: etabar = {fit.etabar:.3g} +- {fit.etabar_err:.2g}, "
          f"a = {fit.a:.3g} +- {fit.a_err:.2g}, b = {fit.b:.3g} +- {fit.b_err:.2g}, "
          f"c = {fit.c:.3g} +- {fit.c_err:.2g} (chi2 {fit.chi2:.3g} for {fit.dof} dof)")

    alphas = []
    for mode in MODES:
        cfg = pykolm.KolmogorovConfig(N=N_FLOW, phi=PHI, amplitude=AMPLITUDE, mode=mode, window=WINDOW,
                                      n_blocks=6, output=str(out / f"n{mode}"))
        result = pykolm.run_kolmogorov(cfg, force=True, progress=False)
        alpha = pykolm.measure_propagator(result, fit.law)
        alphas.append(alpha)
        print(f"Kolmogorov n={mode}: q_n = {alpha.q:.3f}/d0, alpha = {alpha.alpha:.3f} +- "
              f"{alpha.alpha_err:.2g} (phase {alpha.phase:+.2f} rad)")
    eq6 = pykolm.fit_propagator([a.q for a in alphas], [a.alpha for a in alphas],
                                [a.alpha_err for a in alphas])
    print(f"Eq. (6): alpha0 = {eq6.alpha0:.3f} +- {eq6.alpha0_err:.2g}, psi = {eq6.psi:.3g} +- "
          f"{eq6.psi_err:.2g} d0, xi = {eq6.xi:.3g} +- {eq6.xi_err:.2g} d0")
    return fit, alphas, eq6


if __name__ == "__main__":
    main()
