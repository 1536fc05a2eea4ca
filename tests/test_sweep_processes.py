"""Sweeps as real processes: killed while writing, run twice at once, killed leaving workers."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import xarray as xr

from processes import alive, children, wait_for

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(),
                                reason="finds processes through /proc")

PYTHON = [sys.executable, "-m", "flapsim.cli"]


def run(*args):
    return subprocess.run([*PYTHON, *args], capture_output=True, text=True, timeout=300)










def cmdline(pid: int) -> bytes:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return b""


# -- 1. SIGKILL during the final write ----------------------------------------------------------

# the flapsim command, its NetCDF write made slow: half the file is on disk when it is killed
SLOW_WRITE = """
import os, sys, time
import xarray as xr
from flapsim.cli import main

original = xr.Dataset.to_netcdf

def slow(self, path, *args, **kwargs):
    original(self, path, *args, **kwargs)
    with open(path, "r+b") as f:
        f.truncate(os.path.getsize(path) // 2)
    print(path, flush=True)
    time.sleep(120)

xr.Dataset.to_netcdf = slow
sys.exit(main(sys.argv[1:]))
"""


def test_sigkill_during_the_final_write_keeps_the_old_output(tmp_path):
    """A sweep killed while it writes ``x.nc`` over the complete file of an earlier run
    leaves that file intact; the next run clears the dead process's temporary file and its
    lock, and writes the output from the checkpoint without solving again."""
    out = tmp_path / "x.nc"
    args = ["sweep", "--vary", "frequency=20,21,22", "--workers", "1", "--no-progress",
            "--out", str(out)]
    assert run(*args).returncode == 0
    before = out.read_bytes()

    writer = subprocess.Popen([sys.executable, "-c", SLOW_WRITE, *args],
                              stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        written = Path(writer.stdout.readline().strip())  # half of it is on disk
    finally:
        writer.kill()
        writer.wait()
    assert written.parent == tmp_path and written != out
    assert out.read_bytes() == before
    with xr.open_dataset(out) as ds:
        assert ds.sizes["frequency"] == 3

    result = run(*args)
    assert result.returncode == 0, result.stderr
    assert sorted(os.listdir(tmp_path)) == ["x.nc"]
    with xr.open_dataset(out) as ds:
        assert ds.sizes["frequency"] == 3


# -- 3. one process per output -----------------------------------------------------------------


def test_a_second_process_is_told_which_process_holds_the_output(tmp_path):
    """While a sweep runs, the same sweep and another sweep to the same output are both
    refused with one line naming the PID that holds it (not told to delete its checkpoint,
    which is in use), and they leave its lock and checkpoint alone."""
    out = tmp_path / "x.nc"
    lock, partial = tmp_path / "x.nc.lock", tmp_path / "x.nc.partial.jsonl"
    long = ["sweep", "--vary", "force_amplitude=1,1.5,2", "--vary", "frequency=15:35:601",
            "--both", "--workers", "1", "--no-progress", "--out", str(out)]
    first = subprocess.Popen([*PYTHON, *long], stderr=subprocess.DEVNULL)
    try:
        wait_for(lambda: lock.exists() and lock.read_text().startswith(f"{first.pid} "), 60,
                 "the first sweep to take its lock")
        wait_for(partial.exists, 60, "its checkpoint")
        held = lock.read_text()
        assert "flapsim" in held and "--vary" in held
        others = [subprocess.Popen([*PYTHON, *args], stderr=subprocess.PIPE, text=True)
                  for args in (long, ["sweep", "--vary", "frequency=20,21", "--no-progress",
                                      "--out", str(out)])]
        results = [(p.wait(timeout=120), p.stderr.read()) for p in others]
        assert first.poll() is None, "the first sweep finished before the others ran"
        for status, err in results:
            assert status == 2, err
            lines = err.strip().splitlines()
            assert len(lines) == 1, lines
            assert f"PID {first.pid}" in lines[0] and str(out) in lines[0], lines[0]
            assert "in use" in lines[0] and "delete" not in lines[0]
        assert lock.read_text() == held and partial.exists()
        assert sorted(os.listdir(tmp_path)) == ["x.nc.lock", "x.nc.partial.jsonl"]
    finally:
        first.kill()
        first.wait()


def test_the_lock_of_a_killed_sweep_does_not_block(tmp_path):
    """A sweep killed outright leaves its lock file behind, unlocked: the rerun takes it
    over and resumes."""
    out = tmp_path / "x.csv"
    args = ["sweep", "--vary", "force_amplitude=1,1.5", "--vary", "frequency=15:35:61",
            "--both", "--workers", "1", "--no-progress", "--out", str(out)]
    process = subprocess.Popen([*PYTHON, *args], stderr=subprocess.DEVNULL)
    partial = Path(f"{out}.partial.jsonl")
    try:
        wait_for(lambda: partial.exists() and len(partial.read_text().splitlines()) > 1, 60,
                 "a saved point")
    finally:
        process.kill()
        process.wait()
    assert Path(f"{out}.lock").exists() and not out.exists()
    result = run(*args)
    assert result.returncode == 0, result.stderr
    assert sorted(os.listdir(tmp_path)) == ["x.csv"]


# -- 5. workers die with their parent ----------------------------------------------------------


def test_workers_exit_when_their_parent_is_killed(tmp_path):
    """SIGKILL the parent of a 2-worker sweep: both workers are gone within a few seconds."""
    args = ["sweep", "--vary", "force_amplitude=1,1.5,2,2.5", "--vary", "frequency=15:35:401",
            "--both", "--workers", "2", "--no-progress", "--out", str(tmp_path / "x.nc")]
    parent = subprocess.Popen([*PYTHON, *args], stderr=subprocess.DEVNULL)
    workers = []
    try:
        own = wait_for(lambda: cmdline(parent.pid), 10, "the sweep to start")

        def forked():
            found = [c for c in children(parent.pid) if cmdline(c) == own]
            return found if len(found) == 2 else None

        workers = wait_for(forked, 120, "two worker processes")
        start = time.monotonic()
        parent.kill()
        parent.wait()
        wait_for(lambda: not any(alive(w) for w in workers), 5,
                 "the workers to exit after their parent was killed")
        print(f"workers gone {time.monotonic() - start:.3f} s after the parent's SIGKILL")
    finally:
        parent.kill()
        parent.wait()
        for worker in workers:  # started by this test (through the sweep); never left behind
            if alive(worker):
                os.kill(worker, signal.SIGKILL)


FALLBACK = """
import os, sys, time
from flapsim.studies.execute import exit_with_parent

parent = os.getpid()
child = os.fork()
if child == 0:
    if sys.argv[1] == "through":  # started through another process, as by a fork server
        if os.fork() != 0:
            time.sleep(60)
            os._exit(0)
        print(os.getpid(), flush=True)
    exit_with_parent(parent, interval=0.05, prctl=sys.argv[2] == "prctl")
    time.sleep(60)
    os._exit(0)
if sys.argv[1] == "direct":
    print(child, flush=True)
time.sleep(60)
"""


@pytest.mark.parametrize("start, watch", [("direct", "thread"), ("through", "thread"),
                                          ("through", "prctl")])
def test_a_worker_exits_when_the_process_it_works_for_dies(start, watch):
    """Without prctl, a daemon thread polling the parent PID ends the worker; a worker
    started through another process (whose parent is not the one it works for) is not
    ended while that one lives, and is once it dies."""
    middle = subprocess.Popen([sys.executable, "-c", FALLBACK, start, watch],
                              stdout=subprocess.PIPE, text=True)
    worker, between = None, []
    try:
        worker = int(middle.stdout.readline())
        between = [p for p in children(middle.pid) if p != worker]
        time.sleep(0.3)
        assert alive(worker), "the watcher ended a worker whose parent is alive"
        start_time = time.monotonic()
        middle.kill()
        middle.wait()
        wait_for(lambda: not alive(worker), 3, "the worker to exit")
        print(f"worker gone {time.monotonic() - start_time:.3f} s after its parent's SIGKILL")
    finally:
        middle.kill()
        middle.wait()
        for pid in [worker, *between]:
            if pid is not None and alive(pid):
                os.kill(pid, signal.SIGKILL)
