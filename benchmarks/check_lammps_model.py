"""Check that the LAMMPS input of lammps_driver.py integrates the pykolm model.

Builds a random N ~ 1000 configuration in numpy, relaxes it crudely (steepest descent),
then runs 100 Euler steps under Kolmogorov flow in the numpy reference and in LAMMPS
(1 rank, and 2 MPI ranks) and compares the positions (minimum image) to 1e-10.
As a sensitivity check it also runs the reference with the flow sign flipped and with
the stiffness halved, and shows those disagree by many orders of magnitude more.

    python benchmarks/check_lammps_model.py [--n 1024] [--steps 100]
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np

import lammps_driver as ld
import numpy_reference as ref


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=1024)
    ap.add_argument("--phi", type=float, default=0.82)
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--amplitude", type=float, default=1e-3)
    ap.add_argument("--mode", type=int, default=2)
    ap.add_argument("--tol", type=float, default=1e-10)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args(argv)

    inst = ld.find_lammps()
    pos, radii, L = ref.random_config(a.n, a.phi, a.seed)
    t0 = time.perf_counter()
    pos = ref.relax(pos, radii, L, steps=1000)
    print(f"N={a.n} phi={a.phi} L={L:.6f}; numpy pre-relax {time.perf_counter() - t0:.1f}s")

    want = ref.euler(pos, radii, L, a.steps, amplitude=a.amplitude, mode=a.mode)
    flipped = ref.euler(pos, radii, L, a.steps, amplitude=-a.amplitude, mode=a.mode)
    # wrong stiffness convention (k = 0.5 read as the force constant): half the forces
    soft = pos + 0.0
    q = 2 * np.pi * a.mode / L
    for _ in range(a.steps):
        f, _ = ref.forces(soft, radii, L, k=0.5)
        f[:, 0] += a.amplitude * np.sin(q * soft[:, 1])
        soft += 0.1 * f
    disp = ref.max_min_image_diff(want, pos, L)
    print(f"max displacement over {a.steps} steps: {disp:.3e}")
    print(f"reference vs flipped-flow reference: {ref.max_min_image_diff(want, flipped, L):.3e}")
    print(f"reference vs half-stiffness reference: {ref.max_min_image_diff(want, soft, L):.3e}")

    ok = True
    for procs in (1, 2):
        run = ld.run_lammps(inst, pos, radii, L, amplitude=a.amplitude, mode=a.mode,
                            dt=0.1, steps=a.steps, procs=procs, dump=True)
        err = ref.max_min_image_diff(run.positions, want, L)
        good = err <= a.tol
        ok &= good
        print(f"LAMMPS ({run.procs} proc) vs numpy reference after {run.steps} steps: "
              f"max |dx| = {err:.3e}  [{'OK' if good else 'FAIL'} at tol {a.tol:g}]")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
