"""Throughput of pykolm against LAMMPS on the same computation (particle-steps per second).

Workload: 50:50 bidisperse harmonic disks, phi = 0.82, relaxed by pykolm.fire_minimize
(from pykolm.random_packing), then warmed up under Kolmogorov flow A = 1e-3, n = 2,
dt = 0.1 for --warm steps in pykolm (toward steady state). That configuration is written
as a LAMMPS data file, and both codes are timed from it, in alternating repeats:

* pykolm: sim.run(--steps) timed with perf_counter, in a fresh interpreter per
  measurement with OMP_NUM_THREADS = T (after --pre untimed steps: list build, first touch);
  with its default adaptive skin ("pykolm") and with LAMMPS's skin ("pykolm-skin": the
  same list, so the like-for-like ratio; results are the same bits either way);
* LAMMPS (PyPI wheel, benchmarks/setup_lammps.sh): its own "Loop time" (setup excluded);
  T threads = T MPI ranks, or with --lammps-omp also the OPENMP package with T threads;
  with --no-flow also LAMMPS without the forcing.

Before timing, the positions after 100 steps are compared (minimum image) between pykolm
and LAMMPS (1 thread/1 rank and T threads/T ranks); the run fails if they differ > 1e-10.
Prints a table per N and writes JSON and Markdown to benchmarks/_work/results/
(summarize.py re-tabulates the JSON). Needs the LAMMPS venv (benchmarks/setup_lammps.sh).
The full table takes about 30 min on 2 cores.

    python benchmarks/bench_throughput.py                        # N = 16384, 131072; 1 and 2 threads
    python benchmarks/bench_throughput.py --steps 2000 --sample-every 10   # as in RESULTS.md
    python benchmarks/bench_throughput.py --n 4096 --steps 500 --warm 200 --repeats 1  # quick
"""
from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

import numpy as np

import benchutil as bu
import lammps_driver as ld
from numpy_reference import max_min_image_diff

ISSUE_ANCHORS = {  # LAMMPS particle-steps/s that issue 5 quotes for "this kind of machine" (22 Jul 2025)
    ("kolmogorov", 1): 1.15e7, ("kolmogorov", 2): 2.0e7,
    ("no flow", 1): 3.7e7, ("no flow", 2): 5.9e7,
}


def check_agreement(cfg: Path, inst, threads, a, log) -> list[dict]:
    """pykolm vs LAMMPS after a.check_steps steps from the warm configuration."""
    c = bu.load_state(cfg)
    L = c["L"]
    out = []
    for t in threads:
        dump = bu.WORK / "check" / f"pykolm_{len(c['positions'])}_{t}.npy"
        dump.parent.mkdir(parents=True, exist_ok=True)
        bu.run_child({"config": str(cfg), "amplitude": a.amplitude, "mode": a.mode, "dt": a.dt,
                      "pre": 0, "steps": a.check_steps, "dump": str(dump)}, t)
        pk = np.load(dump)
        lr = ld.run_lammps(inst, c["positions"], c["radii"], L, amplitude=a.amplitude,
                           mode=a.mode, dt=a.dt, steps=a.check_steps, procs=t, dump=True,
                           skin=a.skin)
        err = max_min_image_diff(pk, lr.positions, L)
        moved = max_min_image_diff(pk, c["positions"], L)
        ok = err <= a.tol
        log(f"  check T={t}: pykolm vs LAMMPS ({lr.procs} rank) after {a.check_steps} steps: "
            f"max |dx| = {err:.2e} (max displacement {moved:.2e}) {'OK' if ok else 'FAIL'}")
        out.append({"threads": t, "max_abs_diff": err, "max_displacement": moved, "ok": ok})
        if not ok:
            raise SystemExit(f"pykolm and LAMMPS disagree by {err:.3e} > {a.tol:g}: "
                             "not the same computation, refusing to time")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, nargs="+", default=[16384, 131072])
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--steps", type=int, default=3000,
                    help="timed steps per run (at A = 1e-3 the list is rebuilt about once per 3000 steps)")
    ap.add_argument("--pre", type=int, default=20, help="untimed pykolm steps before timing")
    bu.add_workload_arguments(ap)
    ap.add_argument("--skin", type=float, default=0.3,
                    help="LAMMPS neighbor skin (and pykolm's in the pykolm-skin runs)")
    ap.add_argument("--check-steps", type=int, default=100)
    ap.add_argument("--tol", type=float, default=1e-10)
    ap.add_argument("--lammps-omp", action="store_true",
                    help="also time LAMMPS with the OPENMP package (1 rank, T threads)")
    ap.add_argument("--no-flow", action="store_true",
                    help="also time LAMMPS without the forcing (issue 5 quotes 3.7e7/5.9e7)")
    ap.add_argument("--sample-every", type=int, default=0,
                    help="also time pykolm with its bin sampler (bins of width 1) every this "
                         "many steps; the sampler's cost is the ratio pykolm / pykolm-sampled - 1")
    ap.add_argument("--no-cache", action="store_true")
    ap.add_argument("--min-cpu", type=float, default=90.0,
                    help="drop runs whose CPU use per thread was below this (%%): contended")
    ap.add_argument("--max-wait", type=float, default=600.0,
                    help="before each measurement wait up to this many s for an idle machine "
                         "(0: don't check)")
    a = ap.parse_args(argv)

    log, lines = bu.recorder()

    inst = ld.find_lammps()
    mach = bu.machine_info()
    mach["lammps"] = inst.version()
    log(bu.machine_markdown(mach) + f"- LAMMPS: {mach['lammps']} (PyPI wheel, MPICH mpirun)")
    log(f"- workload: phi={a.phi}, A={a.amplitude}, n={a.mode}, dt={a.dt}, warm-up {a.warm} "
        f"steps, timed {a.steps} steps, {a.repeats} alternating repeats")

    results = {"machine": mach, "args": vars(a), "cases": []}
    for n in a.n:
        log(f"\n## N = {n}")
        cfg = bu.warm_config(n, a.phi, a.seed, a.amplitude, a.mode, a.dt, a.warm,
                             cache=not a.no_cache, log=log)
        c = bu.load_state(cfg)
        checks = check_agreement(cfg, inst, sorted(set([1] + a.threads)), a, log)
        data = bu.WORK / "lammps" / f"{cfg.stem}.data"
        data.parent.mkdir(parents=True, exist_ok=True)
        ld.write_data(data, c["positions"], c["radii"], c["L"])

        variants = [("pykolm", t) for t in a.threads] + [("lammps-mpi", t) for t in a.threads]
        variants += [("pykolm-skin", t) for t in a.threads]
        if a.lammps_omp:
            variants += [("lammps-omp", t) for t in a.threads if t > 1]
        if a.no_flow:
            variants += [("lammps-mpi-noflow", t) for t in a.threads]
        if a.sample_every:
            variants += [("pykolm-sampled", t) for t in a.threads]
        meas = {v: [] for v in variants}
        raw = {v: [] for v in variants}
        nl_builds = {}
        runs = []
        contended = {}
        for r in range(a.repeats):
            # alternate: for each thread count pykolm then LAMMPS, reversed on odd repeats
            order = [v for t in a.threads for v in variants if v[1] == t]
            if r % 2:
                order = order[::-1]
            for code, t in order:
                q = bu.wait_quiet(a.max_wait, log=log) if a.max_wait > 0 else {"quiet": None}
                if code.startswith("pykolm"):
                    res = bu.run_child({"config": str(cfg), "amplitude": a.amplitude,
                                        "mode": a.mode, "dt": a.dt, "pre": a.pre,
                                        "steps": a.steps,
                                        "sample_every": a.sample_every if code == "pykolm-sampled" else 0,
                                        "skin": a.skin if code == "pykolm-skin" else "auto"},
                                       t)
                    pss, cpu, nb = res["particle_steps_per_s"], res["cpu_pct_per_thread"], res["rebuilds"]
                else:
                    amp = 0.0 if code.endswith("noflow") else a.amplitude
                    procs, omp = (t, 1) if code.startswith("lammps-mpi") else (1, t)
                    lr = ld.run_lammps(inst, c["positions"], c["radii"], c["L"], amplitude=amp,
                                       mode=a.mode, dt=a.dt, steps=a.steps, procs=procs,
                                       omp_threads=omp, data_file=data, skin=a.skin)
                    pss, cpu, nb = lr.particle_steps_per_s, lr.cpu_pct, lr.neighbor_builds
                    nl_builds[(code, t)] = nb
                raw[(code, t)].append(pss)
                if cpu is None or cpu >= a.min_cpu:
                    meas[(code, t)].append(pss)
                else:
                    contended[(code, t)] = contended.get((code, t), 0) + 1
                runs.append({"code": code, "threads": t, "repeat": r, "pss": pss, "cpu_pct": cpu,
                             "rebuilds": nb, "quiet_before": q.get("quiet")})
                log(f"  repeat {r + 1}: {code:18s} T={t}: {pss:.3e} particle-steps/s "
                    f"(CPU {cpu if cpu is not None else float('nan'):.0f}%/thread, "
                    f"{nb} list builds{'' if q.get('quiet') is not False else ', machine BUSY'})")

        for v in variants:  # every run contended: keep them rather than nothing (flagged above)
            if not meas[v]:
                meas[v] = raw[v]
        log(f"\n| N | threads | pykolm | LAMMPS (T MPI ranks) | ratio pykolm/LAMMPS "
            f"(of medians) | ratio (median of paired) |")
        log("|---|---|---|---|---|---|")
        case = {"n": n, "checks": checks, "variants": {}, "lammps_neighbor_builds": {}, "runs": runs}
        for (code, t), xs in meas.items():
            case["variants"][f"{code}/{t}"] = bu.summary(xs)
        for k, v in nl_builds.items():
            case["lammps_neighbor_builds"][f"{k[0]}/{k[1]}"] = v
        for t in a.threads:
            p, l = meas[("pykolm", t)], meas[("lammps-mpi", t)]
            rm = statistics.median(p) / statistics.median(l)
            rp = statistics.median([x / y for x, y in zip(p, l)])
            log(f"| {n} | {t} | {bu.fmt_spread(bu.summary(p), 1e6)} M | "
                f"{bu.fmt_spread(bu.summary(l), 1e6)} M | {rm:.2f} | {rp:.2f} |")
            case["variants"][f"ratio/{t}"] = {"of_medians": rm, "median_of_paired": rp}
        for (code, t), xs in meas.items():
            if code == "pykolm-skin":  # like for like: this run over LAMMPS
                ratio = statistics.median(xs) / statistics.median(meas[("lammps-mpi", t)])
            elif code not in ("pykolm", "lammps-mpi"):  # pykolm over this run
                ratio = statistics.median(meas[("pykolm", t)]) / statistics.median(xs)
            else:
                continue
            log(f"| {n} | {t} | | {code}: {bu.fmt_spread(bu.summary(xs), 1e6)} M | {ratio:.2f} | |")
        if contended:
            log(f"  excluded as contended (CPU < {a.min_cpu:.0f}%/thread, someone else's job): "
                + ", ".join(f"{k[0]} T={k[1]}: {v}" for k, v in contended.items()))
        case["contended_excluded"] = {f"{k[0]}/{k[1]}": v for k, v in contended.items()}
        if nl_builds:
            log(f"  LAMMPS neighbour-list builds per {a.steps} steps: {nl_builds}")
        results["cases"].append(case)

    log("\nspread: (min-median)/median and (max-median)/median over repeats; M = 1e6 particle-steps/s")
    log("LAMMPS speeds quoted in issue 5 (M particle-steps/s): " +
        ", ".join(f"{k[0]} T={k[1]}: {v / 1e6:.1f}" for k, v in ISSUE_ANCHORS.items()))
    bu.write_report("throughput", results, lines)
    return 0


if __name__ == "__main__":
    sys.exit(main())
