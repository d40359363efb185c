"""One pykolm measurement in a fresh interpreter (started by benchutil.run_child).

argv[1] is a JSON task:
  {"config": pickle path, "amplitude", "mode", "dt", "pre": untimed steps,
   "steps": timed steps, "threads", "dump": optional .npy path for final positions,
   "sample_every": optional, run with a bin sampler (bins of width ~1) every this many steps,
   "skin": optional, the Verlet skin (default pykolm's, "auto")}
or {"kind": "fire", "n", "phi", "seed", "ftol", "max_steps"}: time random_packing and
fire_minimize of a fresh packing.
Prints one line 'RESULT {json}'. OMP_NUM_THREADS is set by the parent before start.
Not run by hand: benchutil.run_child starts it.
"""
from __future__ import annotations

import json
import os
import pickle
import resource
import sys
import time


def rss_bytes() -> int:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024
    return 0


def main() -> None:
    task = json.loads(sys.argv[1])
    import numpy as np
    import pykolm

    pykolm.set_num_threads(int(task["threads"]))
    threads = pykolm.get_num_threads()

    if task.get("kind") == "fire":
        return fire(task, threads)
    rss0 = rss_bytes()
    with open(task["config"], "rb") as f:
        state = pickle.load(f)["state"]
    rss1 = rss_bytes()
    sim = pykolm.Simulation(state, pykolm.KolmogorovFlow(task["amplitude"], task["mode"]),
                            dt=task["dt"], skin=task.get("skin", "auto"))
    pre = int(task.get("pre", 0))
    if pre:
        sim.run(pre)
    rss2 = rss_bytes()
    steps = int(task["steps"])
    every = int(task.get("sample_every") or 0)
    sampler = None
    if every:
        from pykolm import _core
        sampler = _core.BinSampler(max(int(sim.L), 1), sim.L, steps // every + 2)
    c0 = os.times()
    t0 = time.perf_counter()
    sim.run(steps, sampler=sampler, every=every or 10)
    sec = time.perf_counter() - t0
    c1 = os.times()
    cpu = (c1.user - c0.user + c1.system - c0.system)
    rss3 = rss_bytes()
    n = len(state.positions)
    res = {"seconds": sec, "steps": steps, "n": n, "threads": threads,
           "particle_steps_per_s": n * steps / sec,
           "cpu_seconds": cpu, "cpu_pct_per_thread": 100 * cpu / sec / threads,
           "rebuilds": sim.n_rebuilds, "list_skin": sim._engine.list_skin,
           "rss_before_state": rss0, "rss_state": rss1, "rss_after_pre": rss2,
           "rss_after_run": rss3,
           "maxrss": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024}
    if task.get("dump"):
        np.save(task["dump"], np.ascontiguousarray(sim.state.positions, dtype=np.float64))
    print("RESULT " + json.dumps(res), flush=True)


def fire(task, threads) -> None:
    import pykolm
    rss0 = rss_bytes()
    t0 = time.perf_counter()
    st = pykolm.random_packing(int(task["n"]), float(task["phi"]), seed=int(task["seed"]))
    t1 = time.perf_counter()
    kw = {"ftol": float(task["ftol"])}
    if task.get("max_steps"):
        kw["max_steps"] = int(task["max_steps"])
    fr = pykolm.fire_minimize(st, **kw)
    t2 = time.perf_counter()
    res = {"packing_seconds": t1 - t0, "fire_seconds": t2 - t1, "steps": int(fr.steps),
           "converged": bool(fr.converged), "max_force": float(fr.max_force),
           "energy": float(fr.energy), "n": len(st.positions), "threads": threads,
           "rss_before": rss0, "maxrss": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024}
    print("RESULT " + json.dumps(res), flush=True)


if __name__ == "__main__":
    main()
