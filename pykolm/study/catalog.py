"""What a sweep directory holds, read back: each run's status, parameters and
summary numbers as one pandas DataFrame (load_sweep), the catalogue files and
the status summary of ``pykolm status``.

A sweep directory DIR holds sweeps/HASH.toml and sweeps/HASH.json for every
sweep file run into it (HASH: of the file's text; the .json: how it ran:
workers, threads, start time, its points), sweep.toml and sweep.json (the
same, of the latest), and runs/KEY/ for every point: point.json (kind,
key, resolved config, axes),
the run's own files (config.toml, checkpoint.npz, result.h5, ...), run.log
(one line per start, resume, end or failure), error.json (the last failure,
while the run is not done) and lock (while a process runs it). Everything
here is rebuilt from those files each time, so it cannot disagree with them.
"""
import json
import math
import os
import socket
import time
from pathlib import Path

from .sweep import KINDS

RUNS = "runs"
POINT = "point.json"
LOCK = "lock"
LOG = "run.log"
ERROR = "error.json"
CHECKPOINT = "checkpoint.npz"
SWEEP_FILE = "sweep.toml"
SWEEP_INFO = "sweep.json"
SWEEPS = "sweeps"
CATALOG_CSV = "catalog.csv"
CATALOG_PARQUET = "catalog.parquet"
STATUSES = ("done", "failed", "running", "pending")

# a lock taken on another host is stale once its holder has not touched it
# for this long (the holder touches it every HEARTBEAT_S seconds)
HEARTBEAT_S = 30.0
STALE_AFTER_S = 600.0


# --------------------------------------------------------------------------- locks

def process_start(pid):
    """The start time of process `pid` in clock ticks since boot (Linux), or
    None where the system does not say: with the pid it names one process,
    whatever pid reuse does later."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as fh:
            return int(fh.read().rsplit(b")", 1)[1].split()[19])
    except (OSError, ValueError, IndexError):
        return None


def read_lock(path):
    """The holder recorded in a lock file (a dict), or None when there is no
    lock; a lock being written (empty or partial) reads as a fresh one."""
    try:
        text = Path(path).read_text(encoding="utf-8")
        mtime = os.stat(path).st_mtime
    except FileNotFoundError:
        return None
    return parse_lock(text, mtime)


def parse_lock(text, mtime):
    """The holder a lock file's `text` records (a dict, empty where it is
    being written), with its "text" and the file's "mtime"."""
    try:
        holder = json.loads(text)
    except ValueError:
        holder = {}
    if not isinstance(holder, dict):
        holder = {}
    holder["mtime"] = mtime
    holder["text"] = text
    return holder


def holder_alive(holder):
    """Whether the process that wrote a lock still runs: on this host its pid
    (and start time) tells; on another host, a heartbeat younger than
    STALE_AFTER_S."""
    if holder.get("host") == socket.gethostname() and isinstance(holder.get("pid"), int):
        pid = holder["pid"]
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return False
        except PermissionError:
            pass  # it exists, owned by someone else
        start = holder.get("start")
        return start is None or process_start(pid) in (None, start)
    return time.time() - holder["mtime"] < STALE_AFTER_S


# --------------------------------------------------------------------------- one run

def is_finished(run_dir, kind):
    """Whether a run directory holds every file a finished run of `kind`
    writes (each is written whole by an atomic rename, the result first)."""
    return all((Path(run_dir) / name).is_file() for name in kind.finished)


def run_status(run_dir, kind):
    """done, running (a live process holds the lock), failed (its last
    attempt left error.json) or pending (not started, or interrupted)."""
    run_dir = Path(run_dir)
    if is_finished(run_dir, kind):
        return "done"
    holder = read_lock(run_dir / LOCK)
    if holder is not None and holder_alive(holder):
        return "running"
    if (run_dir / ERROR).is_file():
        return "failed"
    return "pending"


def checkpoint_step(run_dir):
    """The step of a run's checkpoint (0 without a readable one): how far an
    unfinished run has come."""
    import numpy as np

    try:
        with np.load(Path(run_dir) / CHECKPOINT, allow_pickle=False) as data:
            return int(data["sim_step"])
    except (OSError, KeyError, ValueError, EOFError):
        return 0


def read_json(path):
    """A JSON file as a dict, or None if it is missing or not a JSON table."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def kolmogorov_summary(path):
    """The summary numbers of a Kolmogorov result.h5: |c_m| of each profile's
    Fourier coefficients at m q_n (m = 1, 2, 3) with their block errors, the
    profiles' means of the stresses and area fraction, the momentum
    residuals, the steady-state verdict and what the run recorded of itself."""
    import h5py
    import numpy as np

    row = {}
    with h5py.File(path, "r") as f:
        for name in ("wall_time", "threads_used", "steps", "resumed", "pykolm_version",
                     "pykolm_source", "momentum_residual", "momentum_residual_mop", "steady",
                     "steady_details", "fire_converged", "L", "q_n", "n_bins"):
            if name in f.attrs:
                row[name] = _plain(f.attrs[name])
        for name in f.get("fourier", {}):
            if name.endswith("_err"):
                continue
            c = f["fourier"][name][()]
            err = f["fourier"].get(name + "_err")
            for m, (re, im) in enumerate(c, 1):
                row[f"{name}_c{m}"] = math.hypot(re, im)
                if err is not None:
                    row[f"{name}_c{m}_err"] = float(err[m - 1])
        profiles = f.get("profiles", {})
        for name in ("sigma_xy", "sigma_yy", "sigma_xx", "phi"):
            if name in profiles:
                row[f"mean_{name}"] = float(np.mean(profiles[name][()]))
    return row


def shear_summary(path):
    """The summary numbers of a simple-shear result.h5: the steady means
    (steady/NAME) with their block errors (NAME_err), and every number, flag
    and short string among its attributes (power residual, energy drift,
    steady-state verdict, wall time, versions) but the config they repeat."""
    import h5py

    row = {}
    config_keys = set(KINDS["shear"].config_class().__dataclass_fields__) | {"config_json", "kind", "units"}
    with h5py.File(path, "r") as f:
        for name, value in f.attrs.items():
            value = _plain(value)
            if name not in config_keys and (isinstance(value, (bool, int, float))
                                          or isinstance(value, str) and len(value) <= 200):
                row[name] = value
        steady = f.get("steady", {})
        for name in steady:
            if steady[name].shape == ():
                row[f"steady_{name}"] = float(steady[name][()])
    return row


def _plain(value):
    import numpy as np

    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace")
    return value


def read_point(run_dir):
    """(point.json of a run directory as a dict, None), or (None, why it is
    damaged: missing, not JSON, not a table, an unknown kind, no config)."""
    try:
        text = (Path(run_dir) / POINT).read_text(encoding="utf-8")
    except FileNotFoundError:
        return None, f"it has no {POINT}"
    except (OSError, UnicodeDecodeError) as exc:
        return None, f"its {POINT} cannot be read ({' '.join(str(exc).split())})"
    try:
        point = json.loads(text)
    except ValueError as exc:
        return None, f"its {POINT} is not JSON ({exc})"
    if not isinstance(point, dict):
        return None, f"its {POINT} is not a JSON table"
    if point.get("kind") not in KINDS:
        return None, (f"its {POINT} has kind {point.get('kind')!r}, not one of "
                      f"{', '.join(sorted(KINDS))}")
    if not isinstance(point.get("config"), dict):
        return None, f"its {POINT} has no config table"
    return point, None


def damaged_runs(directory):
    """(folder name, why) of each run folder of a sweep directory whose
    point.json cannot be read (read_point): such runs are not in the catalogue."""
    found = ((run_dir.name, read_point(run_dir)[1]) for run_dir in run_directories(directory))
    return [(name, why) for name, why in found if why is not None]


def run_row(run_dir):
    """The catalogue row of one run directory, or None if its point.json
    cannot be read (damaged_runs names those)."""
    run_dir = Path(run_dir)
    point, _ = read_point(run_dir)
    if point is None:
        return None
    kind = KINDS[point["kind"]]
    row = {"key": point.get("key", run_dir.name), "kind": kind.name,
           "status": run_status(run_dir, kind), "part": point.get("part")}
    row.update(point["config"])
    row["particle_steps"] = point.get("particle_steps")
    row["steps_done"] = checkpoint_step(run_dir) if row["status"] != "done" else point.get("steps")
    error = read_json(run_dir / ERROR)
    row["error"] = error.get("error") if error and row["status"] != "done" else None
    row["attempts"] = _count_log(run_dir, ("start", "resume"))
    if row["status"] == "done":
        try:
            summary = kind.read_summary(run_dir / kind.result)
        except (OSError, KeyError, ValueError) as exc:
            summary = {"summary_error": f"{kind.result} unreadable: {exc}"}
        clash = set(summary) & set(row)
        row.update({(f"result_{k}" if k in clash else k): v for k, v in summary.items()})
    row["directory"] = str(run_dir)
    return row


def _count_log(run_dir, events):
    try:
        lines = (Path(run_dir) / LOG).read_text(encoding="utf-8").splitlines()
    except OSError:
        return 0
    return sum(1 for line in lines if len(line.split()) > 1 and line.split()[1] in events)


# --------------------------------------------------------------------------- a sweep

def run_directories(directory):
    runs = Path(directory) / RUNS
    return sorted(p for p in runs.iterdir() if p.is_dir()) if runs.is_dir() else []


def load_sweep(directory):
    """One row per run of the sweep directory `directory` (a pandas DataFrame):
    key, kind, status ("done", "failed", "running", "pending"), part, every
    config parameter under its name, particle_steps, steps_done, error,
    attempts, and for done runs the summary numbers of their result file
    (for Kolmogorov runs: wall_time, threads_used, pykolm_version,
    pykolm_source, NAME_cM and NAME_cM_err for the Fourier amplitudes,
    mean_sigma_xy, mean_sigma_yy, ..., momentum_residual(_mop), steady)."""
    import pandas as pd

    directory = Path(directory)
    if not (directory / RUNS).is_dir():
        raise FileNotFoundError(f"{str(directory)!r} is not a sweep directory: it has no {RUNS}/")
    rows = [row for row in map(run_row, run_directories(directory)) if row is not None]
    frame = pd.DataFrame(rows)
    if frame.empty:
        return pd.DataFrame(columns=["key", "kind", "status"])
    return frame


def write_catalog(directory, frame=None):
    """DIR/catalog.csv, and DIR/catalog.parquet where pyarrow is importable,
    each written atomically; returns the paths written."""
    from ..runs.atomic import atomic_path

    directory = Path(directory)
    frame = load_sweep(directory) if frame is None else frame
    written = []
    with atomic_path(directory / CATALOG_CSV) as tmp:
        frame.to_csv(tmp, index=False)
    written.append(directory / CATALOG_CSV)
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        return written
    with atomic_path(directory / CATALOG_PARQUET) as tmp:
        frame.astype({c: str for c in frame.columns if frame[c].dtype == object}).to_parquet(tmp, index=False)
    written.append(directory / CATALOG_PARQUET)
    return written


def sweep_files(directory):
    """The sweep files run into a sweep directory, sweeps/HASH.toml in name
    order (a directory of an older pykolm: its sweep.toml, if any)."""
    directory = Path(directory)
    kept = sorted((directory / SWEEPS).glob("*.toml"))
    return kept or [p for p in (directory / SWEEP_FILE,) if p.is_file()]


def summarize(directory):
    """What ``pykolm status`` prints: counts by status (damaged: a run folder
    whose point.json cannot be read), each failure with its one-line error,
    each damaged folder with why, the time left at the rate the finished
    runs had with the latest sweep's workers, and the sweep files run into
    the directory."""
    frame = load_sweep(directory)
    damaged = damaged_runs(directory)
    files = sweep_files(directory)
    noun = f"{len(files)} sweep file{'s' if len(files) != 1 else ''}"
    if frame.empty and not damaged:
        return f"sweep {directory}: no runs ({noun})"
    counts = {s: int((frame["status"] == s).sum()) for s in STATUSES}
    total = len(frame) + len(damaged)
    lines = [f"sweep {directory}: {total} run{'s' if total != 1 else ''}: "
             + ", ".join([f"{counts[s]} {s}" for s in STATUSES]
                         + ([f"{len(damaged)} damaged"] if damaged else []))]
    for row in frame[frame["status"] == "failed"].itertuples():
        lines.append(f"  failed {row.key}: {row.error}")
    for name, why in damaged:
        lines.append(f"  damaged {name}: {why}")
    lines.append(f"  time left: {time_left(frame, directory, len(damaged))}")
    latest = read_json(Path(directory) / SWEEP_INFO) or {}
    lines.append(f"  {noun} in this directory" + (f"; the latest ran with {latest['workers']} worker"
                                                  f"{'s' if latest['workers'] != 1 else ''}"
                                                  if isinstance(latest.get("workers"), int) else ""))
    return "\n".join(lines)


def time_left(frame, directory, damaged=0):
    """The particle-steps left over the rate of the finished runs (particle-
    steps per second of wall time), shared by the workers of the latest
    sweep (its sweep.json); `damaged` runs, of unknown size, are not counted."""
    left = frame[frame["status"] != "done"]
    uncounted = f"; {damaged} damaged run{'s' if damaged != 1 else ''} not counted" if damaged else ""
    if left.empty:
        return f"unknown ({damaged} damaged run{'s' if damaged != 1 else ''})" if damaged \
            else "none (every run is done)"
    done = frame[frame["status"] == "done"]
    if done.empty or "wall_time" not in done or not (done["wall_time"] > 0).any():
        return f"unknown (no finished run to take a rate from{uncounted})"
    rate = done["particle_steps"].sum() / done["wall_time"].sum()
    remaining = (left["particle_steps"] - left["steps_done"].fillna(0) * left["N"]).clip(lower=0).sum()
    info = read_json(Path(directory) / SWEEP_INFO) or {}
    workers = info.get("workers") or 1
    seconds = remaining / rate / workers
    return (f"about {format_seconds(seconds)} ({remaining:.3g} particle-steps at "
            f"{rate:.3g} per second per run, {workers} worker{'s' if workers != 1 else ''}{uncounted})")


def format_seconds(seconds):
    if not math.isfinite(seconds):
        return "unknown"
    if seconds < 10:
        return f"{seconds:.2g} s"
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    if seconds < 172800:
        return f"{seconds / 3600:.1f} h"
    return f"{seconds / 86400:.1f} days"
