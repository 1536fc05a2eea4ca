"""What the tests that run flapsim as real processes share (tests/test_sweep_processes.py,
tests/test_sweep_interrupt.py, tests/test_dask.py; tests/test_explore_browser.py waits with
it too): waiting for a condition, the points a checkpoint holds, and the processes /proc
shows."""

from __future__ import annotations

import json
import os
import time
from pathlib import Path


def wait_for(condition, timeout, what):
    """Poll ``condition`` until it returns something true (returned); fail after ``timeout``
    seconds, naming ``what`` was awaited."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.01)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def saved_lines(partial: Path) -> list[dict]:
    """The point records of a sweep's checkpoint ``<out>.partial.jsonl`` (its header and a
    line being written left out); none while it does not exist."""
    try:
        lines = partial.read_text().splitlines()[1:]
    except FileNotFoundError:
        return []
    return [json.loads(line) for line in lines if line.endswith("}")]


def stat(pid: int):
    """(state, parent pid) of ``pid``, or None if it is gone."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    fields = text[text.rindex(")") + 2:].split()
    return fields[0], int(fields[1])


def children(pid: int) -> list[int]:
    """Processes whose parent is ``pid`` (a scan of /proc/*/stat), zombies left out."""
    found = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            state = stat(int(entry))
            if state is not None and state[1] == pid and state[0] != "Z":
                found.append(int(entry))
    return found


def alive(pid: int) -> bool:
    """Whether ``pid`` runs (it exists and is not a zombie)."""
    state = stat(pid)
    return state is not None and state[0] != "Z"
