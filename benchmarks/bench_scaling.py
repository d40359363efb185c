"""pykolm scaling with N (1 thread), memory per disk, and the FIRE timing.

Scaling: for each N, random_packing + fire_minimize + --warm steps under Kolmogorov flow
(A = 1e-3, n = 2, dt = 0.1, phi = 0.82), then --repeats fresh-interpreter measurements of
sim.run(--steps) with OMP_NUM_THREADS = --threads. Memory per disk: the resident-set
growth of the measuring process from before the state is loaded to after the first
--pre steps (the simulation's neighbour/cell lists and work arrays), divided by N; and the
same from after the state is loaded (the simulation alone).

FIRE: a fresh random_packing(--fire-n, phi) minimised to max force --fire-ftol, timed in a
fresh interpreter per repeat and thread count.

    python benchmarks/bench_scaling.py                                  # full table
    python benchmarks/bench_scaling.py --n 4096 16384 --steps 500 --warm 200 --repeats 1 \\
        --fire-n 4096 --fire-repeats 1                                  # quick
"""
from __future__ import annotations

import argparse
import statistics
import sys

import benchutil as bu


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, nargs="+",
                    default=[4096, 8192, 16384, 32768, 65536, 131072, 262144, 524288])
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--pre", type=int, default=20)
    bu.add_workload_arguments(ap)
    ap.add_argument("--ftol", type=float, default=1e-12, help="FIRE tolerance of the scaling configurations")
    ap.add_argument("--fire-n", type=int, default=131072)
    ap.add_argument("--fire-ftol", type=float, default=1e-12)
    ap.add_argument("--fire-threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--fire-repeats", type=int, default=3)
    ap.add_argument("--fire-seed", type=int, default=7)
    ap.add_argument("--tile-from", type=int, nargs="*", default=[],
                    help="for N = k^2 * B use a k x k tiling of the bench_throughput configuration "
                         "of size B (FIRE 1e-12 + --tile-warm steps) instead of a new FIRE run")
    ap.add_argument("--tile-warm", type=int, default=3000)
    ap.add_argument("--skip-scaling", action="store_true")
    ap.add_argument("--skip-fire", action="store_true")
    ap.add_argument("--no-cache", action="store_true")
    ap.add_argument("--max-wait", type=float, default=600.0,
                    help="before each measurement wait up to this many s for an idle machine")
    a = ap.parse_args(argv)

    log, lines = bu.recorder()

    mach = bu.machine_info()
    log(bu.machine_markdown(mach))
    results = {"machine": mach, "args": vars(a), "scaling": [], "fire": []}

    if not a.skip_scaling:
        log(f"## Scaling, pykolm, {a.threads} thread(s): phi={a.phi}, A={a.amplitude}, "
            f"n={a.mode}, dt={a.dt}, warm-up {a.warm}, timed {a.steps} steps, {a.repeats} repeats")
        rows = []
        for n in a.n:
            cfg = None
            for b in a.tile_from:  # k x k tilings of a throughput configuration
                k = int(round((n / b) ** 0.5))
                if n >= b and k * k * b == n:
                    base = bu.warm_config(b, a.phi, a.seed, a.amplitude, a.mode, a.dt,
                                          a.tile_warm, ftol=1e-12, log=log)
                    cfg = base if k == 1 else bu.tiled_config(base, k, log=log)
                    break
            if cfg is None:
                cfg = bu.warm_config(n, a.phi, a.seed, a.amplitude, a.mode, a.dt, a.warm,
                                     ftol=a.ftol, cache=not a.no_cache, log=log)
            rs = []
            for _ in range(a.repeats):
                q = bu.wait_quiet(a.max_wait, log=log) if a.max_wait > 0 else {}
                r = bu.run_child({"config": str(cfg), "amplitude": a.amplitude, "mode": a.mode,
                                  "dt": a.dt, "pre": a.pre, "steps": a.steps}, a.threads)
                r["quiet_before"] = q.get("quiet")
                rs.append(r)
            pss = bu.summary([r["particle_steps_per_s"] for r in rs])
            mem_tot = statistics.median([(r["rss_after_pre"] - r["rss_before_state"]) / n for r in rs])
            mem_sim = statistics.median([(r["rss_after_pre"] - r["rss_state"]) / n for r in rs])
            ns = 1e9 / pss["median"]
            log(f"  N={n}: {pss['median']:.3e} particle-steps/s (rebuilds {rs[0].get('rebuilds')}, "
                f"CPU {rs[0].get('cpu_pct_per_thread', 0):.0f}%), {ns:.1f} ns/particle-step, "
                f"{mem_tot:.0f} B/disk (state+sim), {mem_sim:.0f} B/disk (sim)")
            row = {"n": n, "pss": pss, "ns_per_particle_step": ns, "bytes_per_disk_total": mem_tot,
                   "bytes_per_disk_sim": mem_sim, "runs": rs}
            rows.append(row)
        results["scaling"] = rows
        log("\n| N | particle-steps/s (median, spread) | ns / particle-step | rel. to smallest N | "
            "B/disk (state + sim) | B/disk (sim) |")
        log("|---:|---:|---:|---:|---:|---:|")
        base = rows[0]["pss"]["median"]
        for r in rows:
            log(f"| {r['n']} | {bu.fmt_spread(r['pss'], 1e6)} M | {r['ns_per_particle_step']:.1f} | "
                f"{r['pss']['median'] / base:.2f} | {r['bytes_per_disk_total']:.0f} | "
                f"{r['bytes_per_disk_sim']:.0f} |")

    if not a.skip_fire:
        log(f"\n## FIRE: fresh random_packing(N={a.fire_n}, phi={a.phi}, seed={a.fire_seed}) "
            f"to max force {a.fire_ftol:g}")
        log("| threads | packing s | FIRE s (median, spread) | FIRE steps | converged | max force | "
            "us / (particle * FIRE step) |")
        log("|---:|---:|---:|---:|---|---:|---:|")
        for t in a.fire_threads:
            rs = []
            for _ in range(a.fire_repeats):
                q = bu.wait_quiet(a.max_wait, log=log) if a.max_wait > 0 else {}
                r = bu.run_child({"kind": "fire", "n": a.fire_n, "phi": a.phi,
                                  "seed": a.fire_seed, "ftol": a.fire_ftol}, t)
                r["quiet_before"] = q.get("quiet")
                log(f"  FIRE T={t}: {r['fire_seconds']:.2f}s, {r['steps']} steps, "
                    f"max force {r['max_force']:.1e}")
                rs.append(r)
            fs = bu.summary([r["fire_seconds"] for r in rs])
            ps = statistics.median([r["packing_seconds"] for r in rs])
            steps = rs[0]["steps"]
            per = fs["median"] / (steps * a.fire_n) * 1e6 if steps else float("nan")
            log(f"| {t} | {ps:.2f} | {bu.fmt_spread(fs, 1, '{:.2f}')} | {steps} | "
                f"{all(r['converged'] for r in rs)} | {max(r['max_force'] for r in rs):.1e} | {per:.3f} |")
            results["fire"].append({"threads": t, "fire_seconds": fs, "packing_seconds": ps,
                                    "runs": rs})

    bu.write_report("scaling", results, lines)
    return 0


if __name__ == "__main__":
    sys.exit(main())
