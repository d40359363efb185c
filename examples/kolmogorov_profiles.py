"""Kolmogorov flow through the Python API: profiles (Fig. 2) and a snapshot (Fig. 1a).

Runs random packing -> FIRE -> Kolmogorov flow u = A sin(q_n y) -> time average
over the strain window with :func:`pykolm.run_kolmogorov`, prints the summary
(the same as ``pykolm show``) and saves both figures into OUTPUT.

The defaults take well under a minute on a laptop. They are a scaled-down
version of the paper's run (N = 131072, A = 1e-3, 20 <= A t/d0 <= 50): a
larger amplitude and a shorter window keep the step count small (steps =
window end / (A dt)); expect noisier profiles. For paper-like numbers set
N = 16384, AMPLITUDE = 1e-3, WINDOW = (20.0, 50.0) (hours on one machine).

    python examples/kolmogorov_profiles.py
"""
from pathlib import Path

import pykolm
from pykolm.cli.main import format_summary
from pykolm.runs.config import KolmogorovConfig
from pykolm.analysis.figures import plot_profiles, plot_snapshot

# ---- parameters (units d0, t0 = eta/k) -------------------------------------------
N = 2048              # disks, 50:50 mixture, dL/dS = 1.4
PHI = 0.82            # area fraction (phi_J ~ 0.842)
AMPLITUDE = 1e-2      # A of u = A sin(q_n y), d0/t0
MODE = 2              # n: q_n = 2 pi n / L
WINDOW = (5.0, 15.0)  # averaging window in A t / d0 (the transient before it is discarded)
DT = 0.1              # Euler step, t0
SEED = 1
THREADS = None        # OpenMP threads (None: OMP_NUM_THREADS or all cores)
OUTPUT = Path("kolmogorov-profiles-example")
# ----------------------------------------------------------------------------------


def main():
    config = KolmogorovConfig(N=N, phi=PHI, amplitude=AMPLITUDE, mode=MODE, window=WINDOW,
                              dt=DT, seed=SEED, threads=THREADS, output=str(OUTPUT))
    result = pykolm.run_kolmogorov(config, force=True, progress=True)
    print(format_summary(result, str(OUTPUT / "result.h5")))

    plot_snapshot(result.final_state, result.final_velocities, result.contacts,
                  config.amplitude, OUTPUT / "snapshot.png",
                  title=rf"$n={MODE}$, $\phi={PHI}$, $A={AMPLITUDE:g}$")
    plot_profiles(result, OUTPUT / "profiles.png")
    print(f"figures: {OUTPUT / 'snapshot.png'}, {OUTPUT / 'profiles.png'}")
    return result


if __name__ == "__main__":
    main()
