"""Re-tabulate a bench_throughput.py JSON result, leaving out contended runs.

    python benchmarks/summarize.py [benchmarks/_work/results/throughput-*.json] [--min-cpu 90]

(default: the newest throughput JSON). A run is contended when its CPU use per thread
(LAMMPS's "% CPU use", or pykolm's process CPU time / wall time / threads) was below
--min-cpu: someone else's job shared the cores.
"""
from __future__ import annotations

import argparse
import glob
import json
import statistics
import sys

import benchutil as bu


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("json", nargs="?")
    ap.add_argument("--min-cpu", type=float, default=90.0)
    a = ap.parse_args(argv)
    path = a.json or sorted(glob.glob(str(bu.WORK / "results" / "throughput-*.json")))[-1]
    res = json.load(open(path))
    print(f"<!-- from {path} -->")
    print("| N | T | pykolm (M p-steps/s) | LAMMPS, T MPI ranks | pykolm / LAMMPS | "
          "LAMMPS without the flow | pykolm / LAMMPS-no-flow | runs kept (pykolm, LAMMPS, no-flow) |")
    print("|---:|---:|---:|---:|---:|---:|---:|---|")
    for case in res["cases"]:
        n = case["n"]
        for t in res["args"]["threads"]:
            got = {}
            for code in ("pykolm", "lammps-mpi", "lammps-mpi-noflow"):
                rs = [r for r in case.get("runs", []) if r["code"] == code and r["threads"] == t]
                keep = [r["pss"] for r in rs if r["cpu_pct"] is None or r["cpu_pct"] >= a.min_cpu]
                got[code] = (keep or [r["pss"] for r in rs], len(keep), len(rs))
            p, l, f = got["pykolm"], got["lammps-mpi"], got["lammps-mpi-noflow"]
            cell = lambda g: bu.fmt_spread(bu.summary(g[0]), 1e6) if g[0] else "-"  # noqa: E731
            rat = lambda x, y: f"{statistics.median(x[0]) / statistics.median(y[0]):.2f}" if x[0] and y[0] else "-"  # noqa: E731
            print(f"| {n} | {t} | {cell(p)} | {cell(l)} | {rat(p, l)} | {cell(f)} | {rat(p, f)} | "
                  f"{p[1]}/{p[2]}, {l[1]}/{l[2]}, {f[1]}/{f[2]} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
