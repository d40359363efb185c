"""What a sweep on dask.distributed costs against the same runs one after another.

A sweep of --runs small Kolmogorov runs (N = --n, window [1, --end] at A = 0.02,
a checkpoint every --checkpoint-every steps, seeds 0..runs-1) is run three ways, each into a fresh temporary directory:
  1. --dry-run's estimate (pykolm.study.runner.calibrate: two calibration runs now),
     wall = sum of the runs' estimated seconds / workers;
  2. serially in this process with pykolm.run_kolmogorov on one thread;
  3. pykolm.study.runner.run_sweep on a LocalCluster of --workers processes x 1 thread.
Printed: each wall time; the sweep's CPU utilisation (CPU seconds of this
process and its children, the cluster's workers, over wall x workers) and the
machine's busy fraction over the sweep (/proc/stat: other load shows there);
the per-run overhead (workers x sweep wall - serial wall) / runs, and the
cluster's own start and close time apart.

    python benchmarks/bench_sweep.py                      # 8 runs on 2 workers
    python benchmarks/bench_sweep.py --runs 4 --end 10    # quick
    python benchmarks/bench_sweep.py --checkpoint-every 0 # the runs' default checkpoints
"""
from __future__ import annotations

import argparse
import os
import resource
import tempfile
import time
from pathlib import Path


def cpu_seconds():
    """CPU seconds of this process and of its children that have exited."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def machine_busy():
    """(busy, total) jiffies of all cores since boot (/proc/stat)."""
    with open("/proc/stat") as fh:
        fields = [int(x) for x in fh.readline().split()[1:]]
    idle = fields[3] + fields[4]
    return sum(fields) - idle, sum(fields)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=8)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--n", type=int, default=1024)
    ap.add_argument("--end", type=float, default=40.0, help="window end, A t / d0")
    ap.add_argument("--checkpoint-every", type=int, default=5000,
                    help="steps between checkpoints, 0 for the runs' default (1%% of a run; each "
                         "checkpoint is fsynced, which runs this small wait on)")
    args = ap.parse_args(argv)
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

    import pykolm
    from pykolm.study import runner
    from pykolm.study.sweep import Sweep, config_of, resolve

    base = dict(kind="kolmogorov", N=args.n, phi=0.82, amplitude=0.02, mode=1, window=[1.0, args.end],
                n_blocks=4)
    if args.checkpoint_every:
        base["checkpoint_every"] = args.checkpoint_every
    sweep = Sweep(points=resolve({"base": base, "grid": {"seed": list(range(args.runs))}}))
    print(f"{args.runs} runs of N={args.n}, {sweep.points[0].steps} steps "
          f"({sweep.points[0].particle_steps:.3g} particle-steps each); {args.workers} workers x 1 thread; "
          f"{os.cpu_count()} cores; load average {os.getloadavg()[0]:.2f} at the start")

    rate = runner.calibrate(phi=0.82)
    estimate = sum(rate.seconds(p.particle_steps) for p in sweep.points) / args.workers
    print(f"dry-run estimate: {estimate:.2f} s wall ({rate.per_particle_step * 1e9:.3g} ns per "
          f"particle-step, {rate.per_run:.2g} s per run)")

    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
        cpu0, t0 = cpu_seconds(), time.perf_counter()
        for p in sweep.points:
            pykolm.run_kolmogorov(config_of(p, threads=1), output=Path(tmp) / "serial" / p.key,
                                  progress=False)
        serial = time.perf_counter() - t0
        print(f"serial: {serial:.2f} s ({serial / args.runs:.2f} s per run, "
              f"{(cpu_seconds() - cpu0) / serial:.0%} of a core)")

        t0 = time.perf_counter()
        with runner.connect(workers=args.workers):
            pass
        cluster = time.perf_counter() - t0
        print(f"an empty LocalCluster of {args.workers} workers: {cluster:.2f} s to start and close")

        cpu0, (busy0, total0), t0 = cpu_seconds(), machine_busy(), time.perf_counter()
        outcome = runner.run_sweep(sweep, Path(tmp) / "sweep", workers=args.workers,
                                  threads_per_worker=1, progress=False)
        wall = time.perf_counter() - t0
        cpu, (busy, total) = cpu_seconds() - cpu0, machine_busy()
        assert outcome.counts["done"] == args.runs, outcome
    print(f"sweep: {wall:.2f} s wall, CPU utilisation {cpu / (wall * args.workers):.0%} of "
          f"{args.workers} cores (this process and its workers: {cpu:.2f} CPU s); machine busy "
          f"{(busy - busy0) / (total - total0):.0%} over the sweep")
    print(f"per-run overhead: {(args.workers * wall - serial) / args.runs:.2f} s with the cluster's "
          f"start and close, {(args.workers * (wall - cluster) - serial) / args.runs:.2f} s without")
    print(f"dry-run estimate / measured sweep wall: {estimate:.2f} / {wall:.2f} s = {estimate / wall:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
