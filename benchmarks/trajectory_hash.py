"""Fingerprint of the engine's trajectory: a refactoring of the core or the
engine must leave these bits unchanged.

N = 16384 disks at phi = 0.82 (seed 1), relaxed by FIRE to 1e-12, then 2500
steps of dt = 0.1 under Kolmogorov flow (A = 1e-3, n = 2) on one and two
threads, and under simple shear (gdot = 1e-3) on one thread. Prints the first
12 hex digits of the SHA-256 of the final positions and velocities of each.
The two Kolmogorov lines must agree: a run is bit-identical for any thread
count. Compare the three values before and after a change.

    python benchmarks/trajectory_hash.py
"""
import hashlib

import numpy as np

import pykolm


def fingerprint(sim):
    digest = hashlib.sha256()
    digest.update(np.ascontiguousarray(sim.state.positions).tobytes())
    digest.update(np.ascontiguousarray(sim.velocities).tobytes())
    return digest.hexdigest()[:12]


def main():
    relaxed = pykolm.fire_minimize(pykolm.random_packing(16384, 0.82, seed=1), ftol=1e-12).state
    cases = [("kolmogorov A=1e-3 n=2", pykolm.KolmogorovFlow(1e-3, 2), 1),
             ("kolmogorov A=1e-3 n=2", pykolm.KolmogorovFlow(1e-3, 2), 2),
             ("shear gdot=1e-3", pykolm.SimpleShear(1e-3), 1)]
    for name, flow, threads in cases:
        pykolm.set_num_threads(threads)
        sim = pykolm.Simulation(relaxed, flow, dt=0.1)
        sim.run(2500)
        print(f"{name:24s} threads={threads}  {fingerprint(sim)}")


if __name__ == "__main__":
    main()
