"""What the bin sampler costs, measured in pairs within one process.

The sampler's cost is a ratio of two throughputs near 1.2, which separate runs on a
noisy machine cannot resolve to a few percent (bench_throughput.py's pykolm-sampled
variant, one fresh interpreter per run). Here one Simulation per (N, threads), from the
warmed throughput configuration (cached), alternates --steps steps without and with a
sampler (bins of width ~1, as bench_throughput's) every --every steps, --pairs times;
the cost is the median over pairs of t(with) / t(without) - 1; one sample's time is the
difference of the two medians over the samples in a run.

    python benchmarks/bench_sampler.py                       # N = 16384, 131072; 1 and 2 threads
    python benchmarks/bench_sampler.py --n 4096 --pairs 3    # quick
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time

import benchutil as bu


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, nargs="+", default=[16384, 131072])
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--steps", type=int, default=1000, help="steps per timed run")
    ap.add_argument("--every", type=int, default=10, help="steps between samples")
    ap.add_argument("--pairs", type=int, default=7)
    ap.add_argument("--pre", type=int, default=200, help="untimed steps first")
    bu.add_workload_arguments(ap)
    a = ap.parse_args(argv)

    import pykolm
    from pykolm import _core
    log, lines = bu.recorder()
    m = bu.machine_info()
    log(bu.machine_markdown(m))
    log(f"- runs of {a.steps} steps, sampler every {a.every}, {a.pairs} pairs, default skin\n")
    log("| N | threads | M particle-steps/s without | with sampler | cost (median of pairs, spread) "
        "| one sample, in steps |")
    log("|---:|---:|---:|---:|---:|---:|")
    rows = []
    for n in a.n:
        cfg = bu.warm_config(n, a.phi, a.seed, a.amplitude, a.mode, a.dt, a.warm, log=print)
        state = bu.load_state(cfg)["state"]
        for t in a.threads:
            pykolm.set_num_threads(t)
            sim = pykolm.Simulation(state, pykolm.KolmogorovFlow(a.amplitude, a.mode), dt=a.dt)
            samples = (a.pre + a.pairs * a.steps) // a.every + 2
            sampler = _core.BinSampler(max(int(sim.L), 1), sim.L, samples)
            sim.run(a.pre, sampler=sampler, every=a.every)
            plain, sampled = [], []
            for _ in range(a.pairs):
                for store, s in ((plain, None), (sampled, sampler)):
                    t0 = time.perf_counter()
                    sim.run(a.steps, sampler=s, every=a.every)
                    store.append(time.perf_counter() - t0)
            costs = [w / o - 1 for w, o in zip(sampled, plain)]
            c = bu.summary(costs)
            per_sample = (statistics.median(sampled) - statistics.median(plain)) / (a.steps / a.every)
            per_step = statistics.median(plain) / a.steps
            rows.append({"n": n, "threads": t, "plain_s": plain, "sampled_s": sampled,
                         "cost": c, "sample_in_steps": per_sample / per_step})
            log(f"| {n} | {t} | {n * a.steps / statistics.median(plain) / 1e6:.1f} | "
                f"{n * a.steps / statistics.median(sampled) / 1e6:.1f} | "
                f"{100 * c['median']:.1f}% ({100 * c['min']:.1f} .. {100 * c['max']:.1f}%) | "
                f"{per_sample / per_step:.2f} |")
    bu.write_report("sampler", {"machine": m, "args": vars(a), "rows": rows}, lines)
    return 0


if __name__ == "__main__":
    sys.exit(main())
