"""Sweeps on dask.distributed (pykolm.study.runner), on a LocalCluster of 2 worker
processes listening on 127.0.0.1: results bit-identical to the same points
run one by one, a killed worker's run resumed elsewhere, an interrupted sweep
restarted without running a finished point again, failures recorded and
retried once, and the run directories' locks."""
import _thread
import json
import os
import signal
import socket
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

import pykolm
from pykolm.study import catalog, runner
from pykolm.runs.shear import load_shear_result, run_shear_job
from pykolm.study.sweep import Sweep, config_of, resolve

TINY = dict(kind="kolmogorov", N=64, phi=0.8, mode=1, amplitude=0.05, window=[0.5, 1.0], n_blocks=4,
            sample_every=5)
SHEAR = dict(kind="shear", N=64, phi=0.8, rate=0.01, window=[0.05, 0.1], samples=20, n_blocks=4)


def make_sweep(*parts):
    return Sweep(points=resolve({"part": [dict(p) for p in parts]}))


def run_dir(directory, point):
    return directory / catalog.RUNS / point.key


def serial(point, directory):
    """The point run on its own, as `pykolm run` / `pykolm shear` would, on one thread."""
    out = directory / point.key
    run = pykolm.run_kolmogorov if point.kind == "kolmogorov" else run_shear_job
    run(config_of(point, threads=1), output=out, progress=False)
    return out


def assert_same_result(a, b, kind):
    """Every measured number of the two runs' result.h5 is the same, bit for bit."""
    if kind == "kolmogorov":
        ra, rb = pykolm.load_result(a / "result.h5"), pykolm.load_result(b / "result.h5")
        groups = ("profiles", "errors", "fourier", "fourier_err", "series", "blocks")
        assert ra.momentum_residual == rb.momentum_residual
    else:
        ra, rb = load_shear_result(a / "result.h5"), load_shear_result(b / "result.h5")
        groups = ("mean", "err", "blocks", "series")
        assert ra.power_residual == rb.power_residual
    for group in groups:
        ga, gb = getattr(ra, group), getattr(rb, group)
        assert ga.keys() == gb.keys()
        for name in ga:
            np.testing.assert_array_equal(ga[name], gb[name], err_msg=f"{group}/{name}")
    np.testing.assert_array_equal(ra.final_state.positions, rb.final_state.positions)


def log_events(path):
    return [line.split()[1] for line in (path / catalog.LOG).read_text().splitlines()]


def test_two_workers_match_serial_runs_and_a_failure_does_not_stop_the_sweep(tmp_path):
    sweep = make_sweep({"base": TINY, "grid": {"seed": [0, 1, 2]}},
                       {"base": SHEAR, "grid": {"seed": [0]}})
    broken = sweep.points[2]
    # a damaged checkpoint: its run fails, is retried once, fails again
    run_dir(tmp_path / "sweep", broken).mkdir(parents=True)
    (run_dir(tmp_path / "sweep", broken) / "checkpoint.npz").write_bytes(b"not a checkpoint")
    outcome = runner.run_sweep(sweep, tmp_path / "sweep", workers=2, threads_per_worker=1,
                              progress=False)
    assert outcome.counts == {"done": 3, "failed": 1, "running": 0, "pending": 0}
    assert [key for key, _ in outcome.failures] == [broken.key]
    assert "not a readable checkpoint" in outcome.failures[0][1]
    assert log_events(run_dir(tmp_path / "sweep", broken)) == ["resume", "failed"] * 2
    for point in sweep.points:
        if point is not broken:
            assert_same_result(run_dir(tmp_path / "sweep", point), serial(point, tmp_path / "serial"),
                               point.kind)
            assert log_events(run_dir(tmp_path / "sweep", point)) == ["start", "done"]
    assert (tmp_path / "sweep" / catalog.CATALOG_CSV).is_file()


def test_a_killed_worker_s_run_is_resumed_and_matches_the_serial_run(tmp_path):
    long = dict(TINY, N=256, amplitude=0.02, window=[1.0, 20.0], checkpoint_every=200)
    sweep = make_sweep({"base": long, "grid": {"seed": [0, 1]}})
    directory = tmp_path / "sweep"
    killed = {}

    def kill_one_mid_run():
        deadline = time.monotonic() + 120
        while not killed and time.monotonic() < deadline:
            for point in sweep.points:
                holder = catalog.read_lock(run_dir(directory, point) / catalog.LOCK)
                if holder and holder.get("pid") not in (None, os.getpid()) \
                        and catalog.checkpoint_step(run_dir(directory, point)) > 0:
                    os.kill(holder["pid"], signal.SIGKILL)
                    killed[point.key] = holder["pid"]
                    return
            time.sleep(0.02)

    watcher = threading.Thread(target=kill_one_mid_run)
    watcher.start()
    outcome = runner.run_sweep(sweep, directory, workers=2, threads_per_worker=1, progress=False)
    watcher.join()
    assert len(killed) == 1, "no run was caught mid-run"
    assert outcome.counts["done"] == 2
    (key,) = killed
    events = log_events(directory / catalog.RUNS / key)
    assert events[0] == "start" and "resume" in events and events[-1] == "done"
    for point in sweep.points:
        assert_same_result(run_dir(directory, point), serial(point, tmp_path / "serial"), point.kind)


def test_an_interrupted_sweep_restarts_without_running_a_finished_point_again(tmp_path):
    # one short point and four long ones, so that the interrupt lands while
    # the long ones run, however loaded the machine is
    long = [0.5, 20.0]
    base = {k: v for k, v in TINY.items() if k != "window"}
    sweep = make_sweep({"base": base, "zip": {"seed": [0, 1, 2, 3, 4],
                                              "window": [TINY["window"], long, long, long, long]}})
    directory = tmp_path / "sweep"

    def interrupt_after_the_first_result():
        while not any(catalog.is_finished(run_dir(directory, p), pykolm.study.sweep.KINDS["kolmogorov"])
                      for p in sweep.points):
            time.sleep(0.02)
        _thread.interrupt_main()

    watcher = threading.Thread(target=interrupt_after_the_first_result)
    watcher.start()
    with pytest.raises(KeyboardInterrupt):
        runner.run_sweep(sweep, directory, workers=2, threads_per_worker=1, progress=False)
    watcher.join()
    finished = {p.key: log_events(run_dir(directory, p)) for p in sweep.points
                if catalog.run_status(run_dir(directory, p), pykolm.study.sweep.KINDS["kolmogorov"]) == "done"}
    assert 1 <= len(finished) < len(sweep.points)
    outcome = runner.run_sweep(sweep, directory, workers=2, threads_per_worker=1, progress=False)
    assert outcome.counts["done"] == len(sweep.points)
    assert outcome.ran == len(sweep.points) - len(finished)
    for point in sweep.points:
        events = log_events(run_dir(directory, point))
        if point.key in finished:
            assert events == finished[point.key] == ["start", "done"]
        else:
            assert events[-1] == "done" and events.count("done") == 1


def test_a_finished_point_is_skipped_whatever_its_threads(tmp_path, restore_threads):
    (point,) = resolve({"base": TINY})
    runner.prepare(Sweep(points=(point,)), tmp_path, {})
    assert runner.run_point(tmp_path, point, threads=1)["outcome"] == "done"
    assert runner.run_point(tmp_path, point, threads=2)["outcome"] == "skipped"
    assert log_events(run_dir(tmp_path, point)) == ["start", "done"]
    assert_same_result(run_dir(tmp_path, point), serial(point, tmp_path / "serial"), "kolmogorov")


def sleeper():
    return subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])


def write_lock(path, pid, start):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(dict(host=socket.gethostname(), pid=pid, start=start, token="x")))


def take_in_a_thread(lock, poll):
    """(the thread, an Event set once it holds the lock) of a thread that takes
    the RunLock `lock` and releases it at once."""
    acquired = threading.Event()

    def take():
        with runner.RunLock(lock, poll=poll):
            acquired.set()

    taker = threading.Thread(target=take)
    taker.start()
    return taker, acquired


def test_a_live_lock_is_waited_for_and_a_dead_one_broken(tmp_path):
    lock = tmp_path / "run" / catalog.LOCK
    proc = sleeper()
    try:
        write_lock(lock, proc.pid, catalog.process_start(proc.pid))
        assert catalog.holder_alive(catalog.read_lock(lock))
        taker, acquired = take_in_a_thread(lock, poll=0.05)
        assert not acquired.wait(0.5)   # held by a live process
        proc.kill()
        proc.wait()
        assert acquired.wait(10)        # its holder died: broken, taken, released
        taker.join()
        assert not lock.exists()
    finally:
        proc.kill()
        proc.wait()


@pytest.mark.skipif(catalog.process_start(os.getpid()) is None, reason="no /proc/PID/stat start times")
def test_a_lock_of_a_reused_pid_or_a_silent_host_is_stale(tmp_path):
    lock = tmp_path / catalog.LOCK
    # this process's pid, with another start time: the pid was reused
    write_lock(lock, os.getpid(), catalog.process_start(os.getpid()) + 1)
    assert not catalog.holder_alive(catalog.read_lock(lock))
    lock.write_text(json.dumps(dict(host="another-host", pid=1, token="x")))
    assert catalog.holder_alive(catalog.read_lock(lock))
    old = time.time() - catalog.STALE_AFTER_S - 1
    os.utime(lock, (old, old))
    assert not catalog.holder_alive(catalog.read_lock(lock))
    with runner.RunLock(lock) as held:
        assert held.held() and json.loads(lock.read_text())["pid"] == os.getpid()
    assert not lock.exists()


def test_plan_workers_fills_the_cores():
    assert runner.plan_workers(cores=8) == (8, 1)
    assert runner.plan_workers(workers=2, cores=8) == (2, 4)
    assert runner.plan_workers(threads_per_worker=4, cores=8) == (2, 4)
    assert runner.plan_workers(threads_per_worker=16, cores=8) == (1, 16)
    assert runner.plan_workers(3, 5, cores=8) == (3, 5)


def dead_pid():
    """The pid of a process that has exited."""
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_a_live_holder_is_waited_for_with_a_log_line_every_few_minutes(tmp_path, monkeypatch, caplog):
    """The holder is a real process holding a RunLock; the waiter logs its wait
    once, then every WAIT_LOG_S (here 0.4 s) however often it looks (every
    0.02 s), and takes the lock once the holder is killed."""
    lock = tmp_path / "run" / catalog.LOCK
    holder = subprocess.Popen([sys.executable, "-c", textwrap.dedent(f"""
        import sys, time
        from pykolm.study import runner
        with runner.RunLock({str(lock)!r}):
            print("held", flush=True)
            time.sleep(60)
        """)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline() == "held\n"
        record = json.loads(lock.read_text())
        monkeypatch.setattr(runner, "WAIT_LOG_S", 0.4)
        with caplog.at_level("WARNING", logger="pykolm.study.runner"):
            taker, acquired = take_in_a_thread(lock, poll=0.02)
            assert not acquired.wait(1.0)
            holder.kill()
            holder.wait()
            assert acquired.wait(10)
            taker.join()
        since = time.strftime("%Y-%m-%dT%H:%M:%S", time.localtime(record["time"]))
        expected = (f"waiting for the lock of {lock.parent} held by {socket.gethostname()}/{holder.pid} "
                    f"since {since}")
        waits = [r.getMessage() for r in caplog.records]
        assert 2 <= len(waits) <= 4 and set(waits) == {expected}
        assert not lock.exists() and not lock.with_name(lock.name + runner.BREAKER).exists()
    finally:
        holder.kill()
        holder.wait()


RACER = """
import json, os, sys, time
from pathlib import Path
from pykolm.study import runner
lock, inside, dead, rounds = Path(sys.argv[1]), Path(sys.argv[2]), sys.argv[3], int(sys.argv[4])
clashes = 0
while not Path(sys.argv[5]).exists():   # start together
    time.sleep(0.001)
for _ in range(rounds):
    with runner.RunLock(lock, poll=0.001):
        try:
            fd = os.open(inside, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            clashes += 1
        else:
            time.sleep(0.001)
            os.close(fd)
            os.unlink(inside)
        lock.write_text(dead)   # the holder dies: its lock stays behind, stale
print(clashes)
"""


def test_breakers_racing_for_stale_locks_never_let_two_processes_hold_one(tmp_path):
    """Three processes take a lock whose holder is dead, each leaving it stale
    again (as a killed holder does), 150 times: every take breaks a stale lock
    while the others race to break it too. One process at a time holds it."""
    lock, inside, go = tmp_path / catalog.LOCK, tmp_path / "inside", tmp_path / "go"
    dead = json.dumps(dict(host=socket.gethostname(), pid=dead_pid(), start=None, token="dead"))
    lock.write_text(dead)
    racers = [subprocess.Popen([sys.executable, "-c", RACER, str(lock), str(inside), dead, "150", str(go)],
                               stdout=subprocess.PIPE, text=True) for _ in range(3)]
    time.sleep(1.5)   # their imports
    go.touch()
    clashes = [int(r.communicate(timeout=120)[0]) for r in racers]
    assert all(r.returncode == 0 for r in racers)
    assert clashes == [0, 0, 0]
    assert lock.read_text() == dead and not inside.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([catalog.LOCK, "go"])


def test_a_breaker_whose_holder_died_is_broken_and_a_live_one_waited_for(tmp_path):
    lock = tmp_path / catalog.LOCK
    breaker = lock.with_name(lock.name + runner.BREAKER)
    write_lock(lock, dead_pid(), None)
    proc = sleeper()
    try:
        write_lock(breaker, proc.pid, catalog.process_start(proc.pid))
        taker, acquired = take_in_a_thread(lock, poll=0.02)
        assert not acquired.wait(0.5)    # a live process is breaking it
        proc.kill()
        proc.wait()
        assert acquired.wait(10)         # the breaker died: its file is removed, the lock broken
        taker.join()
        assert not lock.exists() and not breaker.exists()
    finally:
        proc.kill()
        proc.wait()
