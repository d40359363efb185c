"""Shared helpers of the pykolm benchmarks: machine info, statistics, the pykolm child
process (one fresh interpreter per measurement, OMP_NUM_THREADS set before import), and
the cache of relaxed / warmed-up configurations under benchmarks/_work/. Imported by the
benchmark scripts; not run by itself."""
from __future__ import annotations

import datetime as _dt
import json
import os
import pickle
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
WORK = HERE / "_work"
CHILD = HERE / "pykolm_child.py"


# ----------------------------------------------------------------------------- machine
def _cmd(args) -> str:
    try:
        return subprocess.run(args, capture_output=True, text=True, timeout=30).stdout.strip()
    except Exception:  # noqa: BLE001 - information only
        return ""


def machine_info() -> dict:
    lscpu = _cmd(["lscpu"])
    info = {}
    for line in lscpu.splitlines():
        k, _, v = line.partition(":")
        info[k.strip()] = v.strip()
    try:
        mem = next(l for l in open("/proc/meminfo") if l.startswith("MemTotal")).split()[1]
        mem_gib = int(mem) / 2**20
    except Exception:  # noqa: BLE001
        mem_gib = float("nan")
    try:
        import pykolm
        pv = getattr(pykolm, "__version__", "?")
    except Exception:  # noqa: BLE001
        pv = "not importable"
    return {
        "date": _dt.datetime.now().astimezone().isoformat(timespec="seconds"),
        "cpu_model": info.get("Model name", platform.processor()),
        "cpus": os.cpu_count(),
        "threads_per_core": info.get("Thread(s) per core", "?"),
        "l2": info.get("L2 cache", "?"), "l3": info.get("L3 cache", "?"),
        "hypervisor": info.get("Hypervisor vendor", "none"),
        "mem_gib": round(mem_gib, 1),
        "kernel": platform.release(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "pykolm": pv,
        "git": _cmd(["git", "-C", str(HERE), "rev-parse", "--short", "HEAD"]),
    }


def machine_markdown(m: dict) -> str:
    return (f"- machine: {m['cpu_model']}, {m['cpus']} CPUs ({m['threads_per_core']} thread/core, "
            f"hypervisor {m['hypervisor']}), L2 {m['l2']}, L3 {m['l3']}, {m['mem_gib']} GiB, "
            f"Linux {m['kernel']}\n"
            f"- python {m['python']}, numpy {m['numpy']}, pykolm {m['pykolm']} (git {m['git']})\n"
            f"- date: {m['date']}\n")


# ----------------------------------------------------------------------------- quiet machine
def _cpu_times():
    with open("/proc/stat") as f:
        v = [int(x) for x in f.readline().split()[1:]]
    idle = v[3] + v[4]
    return sum(v), idle


def busy_fraction(interval: float = 1.0) -> float:
    """Fraction of all CPUs busy (anyone's work) over `interval` seconds."""
    t0, i0 = _cpu_times()
    time.sleep(interval)
    t1, i1 = _cpu_times()
    return 1.0 - (i1 - i0) / max(t1 - t0, 1)


def wait_quiet(max_wait: float = 600.0, threshold: float = 0.15, log=print) -> dict:
    """Wait (up to max_wait s) until the machine is idle: other people's jobs on a
    2-core box ruin a timing (an oversubscribed OpenMP barrier is 10x slower).
    Returns {"waited": s, "busy": last busy fraction, "quiet": bool}."""
    t0 = time.perf_counter()
    warned = False
    while True:
        b = busy_fraction(1.0)
        waited = time.perf_counter() - t0
        if b < threshold:
            return {"waited": waited, "busy": b, "quiet": True}
        if waited > max_wait:
            log(f"    machine still {b:.0%} busy after {waited:.0f}s: measuring anyway (flagged)")
            return {"waited": waited, "busy": b, "quiet": False}
        if not warned:
            log(f"    machine {b:.0%} busy (someone else's job): waiting up to {max_wait:.0f}s")
            warned = True
        time.sleep(2.0)


# ----------------------------------------------------------------------------- stats
def summary(xs) -> dict:
    xs = [float(x) for x in xs]
    return {"median": statistics.median(xs), "min": min(xs), "max": max(xs), "n": len(xs),
            "values": xs}


def fmt_spread(s: dict, scale: float = 1.0, fmt: str = "{:.3g}") -> str:
    med = s["median"] / scale
    lo = (s["median"] - s["min"]) / s["median"] * 100 if s["median"] else 0
    hi = (s["max"] - s["median"]) / s["median"] * 100 if s["median"] else 0
    return f"{fmt.format(med)} (-{lo:.0f}%/+{hi:.0f}%)"


# ----------------------------------------------------------------------------- pykolm child
def run_child(task: dict, threads: int, timeout: float | None = None) -> dict:
    """Run one pykolm measurement in a fresh interpreter with OMP_NUM_THREADS = threads."""
    env = dict(os.environ)
    env["OMP_NUM_THREADS"] = str(threads)
    env["PYKOLM_NUM_THREADS"] = str(threads)
    task = dict(task, threads=threads)
    p = subprocess.run([sys.executable, str(CHILD), json.dumps(task)], env=env,
                       capture_output=True, text=True, timeout=timeout)
    if p.returncode != 0:
        raise RuntimeError(f"pykolm child failed ({p.returncode}):\n{p.stdout[-3000:]}\n{p.stderr[-3000:]}")
    line = [l for l in p.stdout.splitlines() if l.startswith("RESULT ")][-1]
    return json.loads(line[len("RESULT "):])


# ----------------------------------------------------------------------------- configurations
def state_arrays(state):
    pos = np.ascontiguousarray(state.positions, dtype=np.float64)
    rad = np.ascontiguousarray(state.radii, dtype=np.float64)
    return pos, rad, float(state.L)


def save_state(path: Path, state, **meta) -> None:
    pos, rad, L = state_arrays(state)
    from pykolm.runs.atomic import atomic_path
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        pickle.dump({"state": state, "positions": pos, "radii": rad, "L": L, "meta": meta}, f,
                    protocol=pickle.HIGHEST_PROTOCOL)


def load_state(path: Path) -> dict:
    with open(path, "rb") as f:
        return pickle.load(f)


def warm_config(n: int, phi: float, seed: int, amplitude: float, mode: int, dt: float,
                warm_steps: int, ftol: float = 1e-12, cache: bool = True, log=print) -> Path:
    """random_packing + fire_minimize + warm_steps Euler steps under the flow, in pykolm
    (in this process, all cores), cached under _work/configs. Returns the pickle's path."""
    import pykolm
    ver = getattr(pykolm, "__version__", "0")
    key = f"N{n}_phi{phi}_s{seed}_A{amplitude}_n{mode}_dt{dt}_w{warm_steps}_f{ftol}_v{ver}"
    path = WORK / "configs" / f"{key}.pkl"
    if cache and path.exists():
        log(f"  using cached configuration {path.name}")
        return path
    t0 = time.perf_counter()
    st = pykolm.random_packing(n, phi, seed=seed)
    t1 = time.perf_counter()
    fr = pykolm.fire_minimize(st, ftol=ftol)
    t2 = time.perf_counter()
    log(f"  N={n}: random_packing {t1 - t0:.2f}s, FIRE {t2 - t1:.2f}s "
        f"({fr.steps} steps, converged={fr.converged}, max force {fr.max_force:.2e})")
    sim = pykolm.Simulation(fr.state, pykolm.KolmogorovFlow(amplitude, mode), dt=dt)
    sim.run(warm_steps)
    t3 = time.perf_counter()
    log(f"  warm-up {warm_steps} steps {t3 - t2:.2f}s")
    save_state(path, sim.state, fire_steps=int(fr.steps), fire_seconds=t2 - t1,
               fire_max_force=float(fr.max_force), fire_converged=bool(fr.converged),
               warm_steps=warm_steps)
    return path


def tiled_config(base: Path, k: int, log=print) -> Path:
    """A k x k tiling of a cached configuration (a relaxed / warmed periodic state stays
    one when tiled): N = k^2 N_base in a box k L. Cached next to the base."""
    import pykolm
    path = base.with_name(base.stem + f"_tiled{k}x{k}.pkl")
    if path.exists():
        log(f"  using cached configuration {path.name}")
        return path
    c = load_state(base)
    pos, rad, L = c["positions"], c["radii"], c["L"]
    shifts = np.array([(i, j) for j in range(k) for i in range(k)], dtype=np.float64) * L
    tpos = (pos[None, :, :] + shifts[:, None, :]).reshape(-1, 2)
    st = pykolm.State(tpos, np.tile(rad, k * k), k * L)
    save_state(path, st, tiled_from=base.name, k=k)
    log(f"  N={len(tpos)}: {k}x{k} tiling of {base.name}")
    return path


def write_report(name: str, obj, lines) -> Path:
    """results/NAME-STAMP.json (obj) and .md (the logged lines); prints where."""
    out = WORK / "results"
    out.mkdir(parents=True, exist_ok=True)
    stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    p = out / f"{name}-{stamp}.json"
    p.write_text(json.dumps(obj, indent=1, default=float))
    p.with_suffix(".md").write_text("\n".join(lines) + "\n")
    print(f"\nwrote {p} and {p.with_suffix('.md')}")
    return p


def add_workload_arguments(ap) -> None:
    """The workload options shared by the benchmark scripts: warm-up steps, packing
    fraction, Kolmogorov amplitude and mode, time step, packing seed."""
    ap.add_argument("--warm", type=int, default=3000, help="warm-up steps under the flow")
    ap.add_argument("--phi", type=float, default=0.82)
    ap.add_argument("--amplitude", type=float, default=1e-3)
    ap.add_argument("--mode", type=int, default=2)
    ap.add_argument("--dt", type=float, default=0.1)
    ap.add_argument("--seed", type=int, default=0, help="random_packing seed")


def recorder():
    """(log, lines): log(s) prints s at once and keeps it in lines for the report."""
    lines = []

    def log(s=""):
        print(s, flush=True)
        lines.append(s)

    return log, lines
