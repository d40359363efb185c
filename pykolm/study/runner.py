"""Running a sweep on dask.distributed: one task per point, each in
DIR/runs/KEY/, skipped when finished, resumed from its checkpoint when
interrupted, started afresh otherwise.

A LocalCluster (worker processes, one task at a time each, listening on
127.0.0.1 only) is the default; any running scheduler can be given instead.
A failed run leaves error.json and is retried once; the sweep goes on. A
worker killed by the OS is replaced by distributed, which gives its task to
another worker (after distributed.scheduler.allowed-failures deaths the task
counts as failed). A lock file per run directory keeps two processes (two
sweeps, or a rescheduled task and a stalled one) from writing one run.
"""
import contextlib
import dataclasses
import hashlib
import json
import logging
import os
import socket
import tempfile
import threading
import time
import traceback
import uuid
from pathlib import Path

from . import catalog
from .catalog import CHECKPOINT, ERROR, LOCK, LOG, POINT, RUNS, SWEEP_FILE, SWEEP_INFO, SWEEPS
from .._core import available_cores
from ..runs.atomic import atomic_path
from .sweep import KINDS

# how often the driver looks at the futures and at the running runs' checkpoints
POLL_S = 0.1
PROGRESS_S = 2.0


def plan_workers(workers=None, threads_per_worker=None, cores=None):
    """(workers, threads per worker) of a LocalCluster: their product is the
    cores when either or neither is given (neither: one thread per worker,
    the most runs at once)."""
    cores = cores or available_cores()
    if workers is None and threads_per_worker is None:
        return cores, 1
    if workers is None:
        return max(1, cores // threads_per_worker), threads_per_worker
    if threads_per_worker is None:
        return workers, max(1, cores // workers)
    return workers, threads_per_worker


# --------------------------------------------------------------------------- locks

# a stale lock is broken under this second lock file (PATH + BREAKER), held
# only while its holder checks and removes the stale one
BREAKER = ".break"
# a process waiting for a live holder says so once, then at most this often
WAIT_LOG_S = 300.0
log = logging.getLogger(__name__)


class RunLock:
    """An exclusive lock on a run directory: a file created with O_EXCL (which
    network file systems honour, unlike flock) that records host, pid,
    process start time, a token and the time it was taken. A lock whose
    holder is gone (catalog.holder_alive) is broken (_break_stale); a live
    one is waited for, logging 'waiting for the lock of RUN held by
    HOST/PID since TIME' once and then every WAIT_LOG_S seconds. While held,
    a thread touches the file every catalog.HEARTBEAT_S seconds, so that
    other hosts can tell a live holder from a dead one."""

    def __init__(self, path, poll=1.0):
        self.path, self.poll = Path(path), poll
        self.token = uuid.uuid4().hex
        self._stop = threading.Event()
        self._beat = None

    def __enter__(self):
        self.path.parent.mkdir(parents=True, exist_ok=True)
        logged = None   # (holder's text, when it was logged)
        while _create(self.path, self._record()) is None:
            holder = catalog.read_lock(self.path)
            if holder is None:
                continue   # released in between: try again
            if catalog.holder_alive(holder):
                if (logged is None or logged[0] != holder["text"]
                        or time.monotonic() - logged[1] >= WAIT_LOG_S):
                    log.warning("waiting for the lock of %s held by %s", self.path.parent,
                                describe_holder(holder))
                    logged = (holder["text"], time.monotonic())
                time.sleep(self.poll)
            elif not _break_stale(self.path, self._record()):
                time.sleep(min(self.poll, 0.01))   # another process is breaking it
        self._beat = threading.Thread(target=self._heartbeat, daemon=True)
        self._beat.start()
        return self

    def _record(self):
        """What the lock file records: this process, the token, the time now."""
        return json.dumps(dict(host=socket.gethostname(), pid=os.getpid(),
                               start=catalog.process_start(os.getpid()), token=self.token,
                               time=time.time()))

    def _heartbeat(self):
        while not self._stop.wait(catalog.HEARTBEAT_S):
            if self.held():
                with contextlib.suppress(OSError):
                    os.utime(self.path)

    def held(self):
        holder = catalog.read_lock(self.path)
        return holder is not None and holder.get("token") == self.token

    def __exit__(self, *exc):
        self._stop.set()
        self._beat.join()
        if self.held():
            self.path.unlink(missing_ok=True)


def describe_holder(holder):
    """'HOST/PID since TIME' of a lock's holder (TIME: when it took the lock,
    else when the file last changed)."""
    taken = holder.get("time")
    taken = taken if isinstance(taken, (int, float)) else holder["mtime"]
    return (f"{holder.get('host', 'an unknown host')}/{holder.get('pid', '?')} since "
            f"{time.strftime('%Y-%m-%dT%H:%M:%S', time.localtime(taken))}")


def _create(path, text):
    """Create `path` with O_EXCL and write `text` into it; its inode, or None
    if it exists."""
    try:
        fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
    except FileExistsError:
        return None
    with os.fdopen(fd, "w", encoding="utf-8") as fh:
        fh.write(text)
        fh.flush()
        return os.fstat(fh.fileno()).st_ino


def _read_with_inode(path):
    """(inode, lock record as catalog.read_lock gives it) of the file at
    `path` as one opened file, or None if there is none."""
    try:
        with open(path, encoding="utf-8") as fh:
            st = os.fstat(fh.fileno())
            text = fh.read()
    except FileNotFoundError:
        return None
    return st.st_ino, catalog.parse_lock(text, st.st_mtime)


def _unlink_if(path, inode):
    """Remove `path` if it is still the file `inode`."""
    with contextlib.suppress(FileNotFoundError):
        if os.stat(path).st_ino == inode:
            os.unlink(path)


def _break_stale(path, record):
    """Remove the lock `path` if its holder is gone, holding the breaker lock
    PATH + BREAKER (recording `record`) while checking: within it, no other
    process removes `path`, so the file found dead is the one removed (its
    inode compared before unlinking); a lock is never moved or put back.
    Returns False if another process holds the breaker (a breaker whose
    holder is gone is removed the same way, for the next try)."""
    breaker = path.with_name(path.name + BREAKER)
    mine = _create(breaker, record)
    if mine is None:
        found = _read_with_inode(breaker)
        if found is not None and not catalog.holder_alive(found[1]):
            _unlink_if(breaker, found[0])
        return False
    try:
        found = _read_with_inode(path)
        if found is not None and not catalog.holder_alive(found[1]):
            _unlink_if(path, found[0])
    finally:
        _unlink_if(breaker, mine)
    return True


# --------------------------------------------------------------------------- one point

def log_event(run_dir, event, **details):
    """Append one line 'TIME EVENT key=value ...' to the run's run.log."""
    stamp = time.strftime("%Y-%m-%dT%H:%M:%S")
    text = " ".join([stamp, event] + [f"{k}={v}" for k, v in details.items()])
    with open(Path(run_dir) / LOG, "a", encoding="utf-8") as fh:
        fh.write(" ".join(text.split()) + "\n")


def one_line(exc):
    text = " ".join((str(exc) or type(exc).__name__).split())
    return f"{type(exc).__name__}: {text}"


def record_failure(run_dir, error, attempt, details=""):
    """error.json (written atomically) and a 'failed' line in run.log."""
    with atomic_path(Path(run_dir) / ERROR) as tmp:
        tmp.write_text(json.dumps(dict(error=error, attempt=attempt, host=socket.gethostname(),
                                       time=time.time(), details=details)), encoding="utf-8")
    log_event(run_dir, "failed", attempt=attempt, error=json.dumps(error))


def _threads_per_task():
    """OpenMP threads of a run on a worker the sweep did not start: its cores
    shared by the tasks it runs at once."""
    try:
        from distributed import get_worker
        tasks = get_worker().state.nthreads
    except (ImportError, ValueError, AttributeError):
        tasks = 1
    return max(1, available_cores() // max(1, tasks))


def run_point(directory, point, threads=None, attempt=1):
    """Run one point of a sweep in directory/runs/KEY/ (the dask task).

    Returns a dict: key, outcome ("done", "skipped": it was finished, or
    "failed"), error (one line), wall (seconds). A run's own failure is
    recorded (error.json, run.log) and returned, never raised.
    """
    run_dir = Path(directory) / RUNS / point.key
    kind = KINDS[point.kind]
    t0 = time.perf_counter()
    with RunLock(run_dir / LOCK):
        if catalog.is_finished(run_dir, kind):
            return dict(key=point.key, outcome="skipped", error=None, wall=0.0)
        # the config its first sweep wrote: the same result keys, and the
        # checkpoint cadence its checkpoint was written with
        saved = catalog.read_json(run_dir / POINT)
        config = dict(saved["config"] if saved else point.config)
        config["threads"] = threads or _threads_per_task()
        resume = (run_dir / CHECKPOINT).is_file()
        log_event(run_dir, "resume" if resume else "start", attempt=attempt,
                  host=socket.gethostname(), pid=os.getpid(), threads=config["threads"])
        try:
            kind.execute(kind.config_class().from_dict(config), run_dir, resume=resume)
        except Exception as exc:  # a failed run is recorded; the sweep goes on
            error = one_line(exc)
            record_failure(run_dir, error, attempt, traceback.format_exc())
            return dict(key=point.key, outcome="failed", error=error, wall=time.perf_counter() - t0)
        (run_dir / ERROR).unlink(missing_ok=True)
        wall = time.perf_counter() - t0
        log_event(run_dir, "done", attempt=attempt, wall=f"{wall:.3f}s")
        return dict(key=point.key, outcome="done", error=None, wall=wall)


# --------------------------------------------------------------------------- a sweep

@dataclasses.dataclass
class SweepOutcome:
    """What a sweep did. counts: status -> runs of this sweep's points;
    failures: (key, error) of its failed runs; ran: run attempts made now (retries included);
    catalog: the catalogue files written."""

    directory: Path
    counts: dict
    failures: list
    ran: int
    catalog: list


def prepare(sweep, directory, info):
    """Each point's runs/KEY/point.json (kept where a run directory has one:
    its first sweep's config); the sweep file as DIR/sweeps/HASH.toml and
    how it runs (`info`, its points, the start time) as DIR/sweeps/HASH.json,
    HASH of its text (sweep_text), kept for every sweep run into DIR; and
    the same as DIR/sweep.toml and DIR/sweep.json, the latest sweep's."""
    directory = Path(directory)
    for point in sweep.points:
        path = directory / RUNS / point.key / POINT
        if not path.is_file():
            with atomic_path(path) as tmp:
                tmp.write_text(json.dumps(dict(kind=point.kind, key=point.key, config=point.config,
                                               axes=point.axes, part=point.part, steps=point.steps,
                                               particle_steps=point.particle_steps), indent=1),
                               encoding="utf-8")
    text = sweep_text(sweep)
    digest = hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]
    record = json.dumps(dict(info, sweep_file=str(Path(sweep.path).resolve()) if sweep.path else "",
                             sweep_hash=digest, started=time.time(), points=[p.key for p in sweep.points]),
                        indent=1)
    for toml, record_path in ((directory / SWEEPS / f"{digest}.toml", directory / SWEEPS / f"{digest}.json"),
                              (directory / SWEEP_FILE, directory / SWEEP_INFO)):
        with atomic_path(toml) as tmp:
            tmp.write_text(text, encoding="utf-8")
        with atomic_path(record_path) as tmp:
            tmp.write_text(record, encoding="utf-8")


def sweep_text(sweep):
    """The sweep file's text; for a Sweep made in Python (no text), a TOML
    record of its points' keys."""
    if sweep.text:
        return sweep.text
    keys = ", ".join(json.dumps(p.key) for p in sweep.points)
    return f"# a sweep made in Python, not from a file: the keys of its points\nkeys = [{keys}]\n"


@contextlib.contextmanager
def connect(scheduler=None, workers=None, threads_per_worker=None):
    """A distributed Client: of the scheduler at `scheduler`, or of a
    LocalCluster of `workers` processes running one task each, on 127.0.0.1
    only, without a memory limit (the nanny would kill a long run at it)."""
    from distributed import Client, LocalCluster

    if scheduler is not None:
        with Client(scheduler) as client:
            yield client
        return
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address="127.0.0.1:0", memory_limit=0,
                      silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
        yield client


def run_sweep(sweep, directory, *, workers=None, threads_per_worker=None, scheduler=None,
              progress=True, retries=1):
    """Run every point of `sweep` (a pykolm.study.sweep.Sweep) into `directory`
    and write its catalogue; returns a SweepOutcome.

    Without `scheduler`, a LocalCluster of plan_workers(workers,
    threads_per_worker) runs them; with one (an address), its workers do,
    each run with threads_per_worker OpenMP threads (None: the worker's
    cores over its task slots). retries: attempts after a failure.
    KeyboardInterrupt cancels the tasks, closes the cluster and propagates;
    every checkpoint stays as written.
    """
    directory = Path(directory)
    if scheduler is None:
        workers, threads = plan_workers(workers, threads_per_worker)
    else:
        threads = threads_per_worker
    info = dict(workers=workers, threads_per_worker=threads, scheduler=scheduler or "local")
    prepare(sweep, directory, info)
    todo = [p for p in sweep.points
            if not catalog.is_finished(directory / RUNS / p.key, KINDS[p.kind])]
    ran = 0
    if todo:
        with connect(scheduler, workers, threads) as client:
            ran = _execute(client, sweep, todo, directory, threads, progress, retries)
    frame = catalog.load_sweep(directory)
    written = catalog.write_catalog(directory, frame)
    mine = frame[frame["key"].isin([p.key for p in sweep.points])]
    counts = {s: int((mine["status"] == s).sum()) for s in catalog.STATUSES}
    failures = [(row.key, row.error) for row in mine[mine["status"] == "failed"].itertuples()]
    return SweepOutcome(directory=directory, counts=counts, failures=failures, ran=ran,
                        catalog=written)


def _execute(client, sweep, todo, directory, threads, progress, retries):
    from distributed import KilledWorker, as_completed
    from tqdm.auto import tqdm

    by_key = {p.key: p for p in sweep.points}
    total = sum(p.particle_steps for p in sweep.points)
    finished = total - sum(p.particle_steps for p in todo)
    partial = {p.key: catalog.checkpoint_step(directory / RUNS / p.key) * p.config["N"] for p in todo}
    tag = uuid.uuid4().hex[:8]

    def submit(point, attempt):
        future = client.submit(run_point, str(directory), point, threads, attempt, pure=False,
                               key=f"pykolm-run-{point.key}-{attempt}-{tag}")
        attempts[future.key] = (point, attempt)
        submitted.append(future)
        return future

    attempts, submitted = {}, []
    futures = as_completed([submit(p, 1) for p in todo])
    runs_done, runs_failed, ran = len(sweep.points) - len(todo), 0, 0
    bar = tqdm(total=total, initial=finished + sum(partial.values()), disable=not progress,
               unit="particle-step", unit_scale=True, dynamic_ncols=True, desc="sweep")
    bar.set_postfix_str(f"runs {runs_done}/{len(sweep.points)}")
    looked = time.monotonic()
    try:
        while not futures.is_empty():
            for future in futures.next_batch(block=False) if futures.has_ready() else ():
                point, attempt = attempts.pop(future.key)
                try:
                    outcome = future.result()
                except KilledWorker as exc:
                    error = f"KilledWorker: the workers running it died ({exc})"
                    record_failure(directory / RUNS / point.key, error, attempt)
                    outcome = dict(key=point.key, outcome="failed", error=error)
                ran += outcome["outcome"] != "skipped"
                if outcome["outcome"] == "failed" and attempt <= retries:
                    futures.add(submit(point, attempt + 1))
                    continue
                runs_done += outcome["outcome"] != "failed"
                runs_failed += outcome["outcome"] == "failed"
                finished += point.particle_steps
                partial.pop(point.key, None)
                bar.set_postfix_str(f"runs {runs_done}/{len(sweep.points)}"
                                    + (f", {runs_failed} failed" if runs_failed else ""),
                                    refresh=False)
                bar.update(finished + sum(partial.values()) - bar.n)
            if time.monotonic() - looked > PROGRESS_S:
                looked = time.monotonic()
                for key in partial:
                    run_dir = directory / RUNS / key
                    if (run_dir / LOCK).exists():
                        partial[key] = max(partial[key], catalog.checkpoint_step(run_dir)
                                           * by_key[key].config["N"])
                bar.update(finished + sum(partial.values()) - bar.n)
            time.sleep(POLL_S)
    except KeyboardInterrupt:
        client.cancel(submitted, force=True)
        raise
    finally:
        bar.close()
    return ran


# --------------------------------------------------------------------------- estimates

@dataclasses.dataclass(frozen=True)
class Rate:
    """Run time model of one OpenMP thread: per_run + per_particle_step x
    N x steps seconds; how: where the numbers come from."""

    per_run: float
    per_particle_step: float
    how: str

    def seconds(self, particle_steps, threads=1):
        """The estimated wall time of one run of `particle_steps` on `threads` threads."""
        return self.per_run + self.per_particle_step * particle_steps / threads


def calibrate(phi=0.82):
    """A Rate measured now on this machine, on one thread: a small and a
    larger Kolmogorov run at area fraction `phi` (about a second in all),
    after a warm-up run that is not timed."""
    from ..runs.config import KolmogorovConfig
    from ..runs.kolmogorov import run_kolmogorov

    shapes = {"warm-up": (64, 0.05, (0.5, 1.0)), "small": (64, 0.05, (0.5, 1.0)),
              "large": (2048, 0.05, (2.0, 12.0))}
    timed = {}
    with tempfile.TemporaryDirectory(prefix="pykolm-calibrate-") as tmp:
        for name, (n, amplitude, window) in shapes.items():
            cfg = KolmogorovConfig(N=n, phi=phi, amplitude=amplitude, mode=1, window=window,
                                   n_blocks=4, sample_every=5, threads=1)
            t0 = time.perf_counter()
            run_kolmogorov(cfg, output=Path(tmp) / name, progress=False)
            timed[name] = (time.perf_counter() - t0, n * cfg.window_steps[1])
    (t_small, ps_small), (t_large, ps_large) = timed["small"], timed["large"]
    per_step = max(0.0, (t_large - t_small) / (ps_large - ps_small))
    per_run = max(0.0, t_small - per_step * ps_small)
    return Rate(per_run, per_step, f"measured now by two calibration runs at phi={phi:g} on one "
                                   f"thread of {socket.gethostname()}")
