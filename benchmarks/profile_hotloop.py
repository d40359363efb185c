"""Profile pykolm's hot loop (sim.run) on the throughput workload; LAMMPS's own breakdown too.

pykolm: `perf record` (software cpu-clock event: hardware counters are often not
exposed in VMs; check `perf stat -e instructions true`) of one fresh-interpreter
measurement, N = --n, --steps timed steps, 1 thread; `perf report` top symbols.
Falls back to `valgrind --tool=callgrind` on a small run (--callgrind-n/--callgrind-steps)
when perf is missing or --callgrind is given. LAMMPS: its "MPI task timing breakdown"
(Pair / Neigh / Comm / Output / Modify / Other) for the same configuration and steps.
The workload is bench_throughput.py's (phi = 0.82, Kolmogorov A = 1e-3, n = 2, dt = 0.1,
warmed-up configuration cached under benchmarks/_work/); the report goes to
benchmarks/_work/profile/.

    apt-get install linux-perf valgrind      # Debian; `perf` must run as root or with
                                             # kernel.perf_event_paranoid <= 1
    python benchmarks/profile_hotloop.py [--n 16384] [--steps 3000]
"""
from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys

import benchutil as bu
import lammps_driver as ld


def perf_profile(task: dict, out_prefix, top: int) -> str:
    data = f"{out_prefix}.perf.data"
    env = dict(os.environ, OMP_NUM_THREADS=str(task["threads"]))
    subprocess.run(["perf", "record", "-e", "cpu-clock", "-F", "2000", "-g", "-o", data, "--",
                    sys.executable, str(bu.CHILD), json.dumps(task)], env=env, check=True,
                   capture_output=True, text=True)
    rep = subprocess.run(["perf", "report", "-i", data, "--stdio", "--no-children",
                          "--sort", "dso,symbol", "-g", "none", "--percent-limit", "0.3"],
                         capture_output=True, text=True, check=True).stdout
    rows = [re.sub(r"(\s+-)+\s*$", "", l) for l in rep.splitlines()
            if l.strip() and not l.startswith("#")]
    return "\n".join(rows[:top])


def perf_source_lines(data: str, symbol: str, top: int) -> str:
    """perf annotate of `symbol`, instruction samples summed per source line (the
    extension carries line tables even without -g; inlined lines are attributed to the
    inlined function's line)."""
    ann = subprocess.run(["perf", "annotate", "-i", data, "--stdio", "-s", symbol],
                         capture_output=True, text=True).stdout
    src, acc = "?", {}
    for line in ann.splitlines():
        m = re.match(r"^\s+:\s+\d+\s+(.*)$", line)
        if m:
            src = m.group(1).strip()
            continue
        m = re.match(r"^\s+([0-9.]+)\s+:\s+[0-9a-f]+:", line)
        if m:
            acc[src] = acc.get(src, 0.0) + float(m.group(1))
    rows = sorted(acc.items(), key=lambda kv: -kv[1])[:top]
    return "\n".join(f"{v:6.2f}%  {k}" for k, v in rows)


def callgrind_profile(task: dict, out_prefix, top: int) -> str:
    out = f"{out_prefix}.callgrind.out"
    env = dict(os.environ, OMP_NUM_THREADS=str(task["threads"]))
    subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
                    sys.executable, str(bu.CHILD), json.dumps(task)], env=env, check=True,
                   capture_output=True, text=True)
    rep = subprocess.run(["callgrind_annotate", out], capture_output=True, text=True).stdout
    rows = [l for l in rep.splitlines() if "(" in l or "Ir" in l]
    return "\n".join(rows[:top + 5])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=16384)
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--threads", type=int, default=1)
    bu.add_workload_arguments(ap)
    ap.add_argument("--top", type=int, default=25)
    ap.add_argument("--callgrind", action="store_true")
    ap.add_argument("--callgrind-n", type=int, default=4096)
    ap.add_argument("--callgrind-steps", type=int, default=200)
    ap.add_argument("--no-lammps", action="store_true")
    a = ap.parse_args(argv)

    log, lines = bu.recorder()

    log(bu.machine_markdown(bu.machine_info()))
    use_perf = shutil.which("perf") and not a.callgrind
    n, steps = (a.n, a.steps) if use_perf else (a.callgrind_n, a.callgrind_steps)
    cfg = bu.warm_config(n, a.phi, a.seed, a.amplitude, a.mode, a.dt, a.warm, log=log)
    task = {"config": str(cfg), "amplitude": a.amplitude, "mode": a.mode, "dt": a.dt,
            "pre": 20, "steps": steps, "threads": a.threads}
    prefix = bu.WORK / "profile" / f"pykolm_N{n}_T{a.threads}"
    prefix.parent.mkdir(parents=True, exist_ok=True)
    if use_perf:
        log(f"## perf record -e cpu-clock, pykolm N={n}, {steps} steps (+20 untimed), "
            f"{a.threads} thread(s); whole process (incl. import and load)")
        top = perf_profile(task, prefix, a.top)
        log("```\n" + top + "\n```")
        sym = top.split("[.]")[1].split()[0] if "[.]" in top else None
        if sym:
            log(f"### {sym}: samples per source line (perf annotate)")
            log("```\n" + perf_source_lines(f"{prefix}.perf.data", sym, a.top) + "\n```")
    elif shutil.which("valgrind"):
        log(f"## callgrind, pykolm N={n}, {steps} steps, {a.threads} thread(s)")
        log("```\n" + callgrind_profile(task, prefix, a.top) + "\n```")
    else:
        log("neither perf nor valgrind found: apt-get install linux-perf valgrind")

    if not a.no_lammps:
        inst = ld.find_lammps()
        c = bu.load_state(cfg)
        r = ld.run_lammps(inst, c["positions"], c["radii"], c["L"], amplitude=a.amplitude,
                          mode=a.mode, dt=a.dt, steps=steps, procs=a.threads)
        txt = r.log.splitlines()
        i = next(k for k, l in enumerate(txt) if l.startswith("MPI task timing breakdown"))
        j = next(k for k, l in enumerate(txt) if k > i and l.startswith("Nlocal"))
        log(f"## LAMMPS timing breakdown, same configuration, {steps} steps, {a.threads} rank(s): "
            f"{r.particle_steps_per_s:.3e} particle-steps/s")
        log("```\n" + "\n".join(l for l in txt[i:j] if l.strip()) + "\n```")
    (prefix.with_suffix(".md")).write_text("\n".join(lines) + "\n")
    print(f"\nwrote {prefix.with_suffix('.md')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
