"""Neighbour-list rebuilds and throughput of pykolm under Kolmogorov flow and simple shear.

The list is rebuilt when a pair could have closed the skin, with each disk's displacement
taken less what the flow accounts for (docs/engine.md): this script measures how often
that happens for several amplitudes and shear rates, and what it costs. From the relaxed,
warmed throughput configuration (bench_throughput.py's, phi = 0.82, cached), for each flow:
--pre untimed steps, then --repeats timings of sim.run(--steps) in this process on
--threads threads, with the rebuilds counted in the timed steps, for each of --skins
(pykolm's adaptive "auto" against fixed skins; the results are the same bits).

    python benchmarks/bench_rebuilds.py                         # N = 16384, one thread
    python benchmarks/bench_rebuilds.py --n 4096 --steps 1000 --repeats 1   # quick
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time

import benchutil as bu


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=16384)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--pre", type=int, default=500)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--amplitudes", type=float, nargs="+", default=[1e-3, 1e-2, 5e-2])
    ap.add_argument("--rates", type=float, nargs="+", default=[1e-4, 1e-3, 1e-2])
    ap.add_argument("--skins", nargs="+", default=["auto", "0.3"],
                    help='Verlet skins: "auto" or numbers (d0)')
    bu.add_workload_arguments(ap)
    a = ap.parse_args(argv)

    import pykolm
    log, lines = bu.recorder()
    m = bu.machine_info()
    log(bu.machine_markdown(m))
    pykolm.set_num_threads(a.threads)
    cfg = bu.warm_config(a.n, a.phi, a.seed, a.amplitude, a.mode, a.dt, a.warm, log=log)
    state = bu.load_state(cfg)["state"]
    flows = ([pykolm.KolmogorovFlow(A, a.mode) for A in a.amplitudes]
             + [pykolm.SimpleShear(rate) for rate in a.rates])
    skins = [s if s == "auto" else float(s) for s in a.skins]
    rows = []
    for flow, skin in ((f, s) for f in flows for s in skins):
        sim = pykolm.Simulation(state, flow, dt=a.dt, skin=skin)
        sim.run(a.pre)
        rates, rebuilds = [], []
        for _ in range(a.repeats):
            r0 = sim.n_rebuilds
            t0 = time.perf_counter()
            sim.run(a.steps)
            rates.append(a.n * a.steps / (time.perf_counter() - t0))
            rebuilds.append(sim.n_rebuilds - r0)
        s = bu.summary(rates)
        rows.append({"flow": repr(flow), "skin": skin, "list_skin": sim._engine.list_skin,
                     "rebuilds": rebuilds, "particle_steps_per_s": s})
        log(f"  {flow!r}, skin {skin}: {bu.fmt_spread(s, 1e6)} M particle-steps/s, rebuilds per "
            f"{a.steps} steps {rebuilds}, list skin at the end {sim._engine.list_skin:.3g}")
    log("")
    log(f"| flow (N = {a.n}, {a.threads} thread(s), dt = {a.dt}) | skin (at the end) | rebuilds "
        f"per {a.steps} steps (median) | M particle-steps/s (median, spread) |")
    log("|---|---|---:|---:|")
    for r in rows:
        log(f"| {r['flow']} | {r['skin']} ({r['list_skin']:.3g}) | "
            f"{statistics.median(r['rebuilds']):g} | {bu.fmt_spread(r['particle_steps_per_s'], 1e6)} |")
    bu.write_report("rebuilds", {"machine": m, "args": vars(a), "rows": rows}, lines)
    return 0


if __name__ == "__main__":
    sys.exit(main())
