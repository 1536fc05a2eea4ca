"""A study's output file: checked before anything is solved, locked while a process works on
it, and only ever replaced whole.

- :func:`check_output` refuses, up front, an output that cannot be written: a directory, a
  read-only file, a directory that cannot be created or written in;
- :class:`OutputLock` (``<out>.lock``) keeps a second process off the output and its
  checkpoint while one works on them, and tells it which process that is;
- :func:`replacing` writes a file through a temporary file in the same directory, renamed over
  it once complete: a crash mid-write leaves the old file whole.
"""

from __future__ import annotations

import contextlib
import os
import re
import secrets
import shlex
import shutil
import stat
import sys
import time
from pathlib import Path

__all__ = ["LOCK_SUFFIX", "OutputInUseError", "OutputLock", "check_output", "lock_path",
           "replacing", "temporary_path"]

#: Appended to the output's name: the lock file that keeps a second process off it.
LOCK_SUFFIX = ".lock"
# <name>.<pid>.<8 hex digits>.tmp: unique per process and per call
_TEMPORARY = re.compile(r"\.(\d+)\.[0-9a-f]{8}\.tmp")


class OutputInUseError(OSError):
    """Another process holds the lock of the sweep's output."""


def lock_path(out: Path) -> Path:
    """The lock file of output ``out``: ``<out>.lock``.

    Parameters
    ----------
    out : Path
        The output file.
    """
    return out.with_name(out.name + LOCK_SUFFIX)


def temporary_path(path: Path) -> Path:
    """A fresh name beside ``path`` for writing it: ``<name>.<pid>.<random>.tmp``.

    Parameters
    ----------
    path : Path
        The file to be replaced.
    """
    return path.with_name(f"{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")


@contextlib.contextmanager
def replacing(path: Path):
    """Write ``path`` whole or not at all: yield a temporary path beside it to write, then
    rename it over ``path``; on any error (or interruption) the temporary file is removed
    and ``path`` is left as it was.

    Parameters
    ----------
    path : Path
        The file to write.

    Yields
    ------
    Path
        Where to write the new contents.
    """
    temporary = temporary_path(path)
    try:
        yield temporary
        fd = os.open(temporary, os.O_RDONLY)
        try:
            os.fsync(fd)  # on disk before it takes the old file's place
        finally:
            os.close(fd)
        if path.exists():
            with contextlib.suppress(OSError):
                shutil.copymode(path, temporary)  # keep the permissions it was given
        os.replace(temporary, path)
    except BaseException:
        with contextlib.suppress(OSError):
            temporary.unlink()
        raise


def check_output(out: Path) -> None:
    """Raise ValueError, with one line naming the file, if ``out`` cannot be written: it is
    a directory or not a regular file, it is read-only, or its directory is missing and
    cannot be created, or cannot be written in.  Nothing is created.

    Parameters
    ----------
    out : Path
        The output file.
    """
    name = f"out = {str(out)!r}"
    if out.is_dir():
        raise ValueError(f"{name} is a directory; expected a file name ending in .nc or .csv")
    if out.exists() or out.is_symlink():
        if not out.is_file():
            raise ValueError(f"{name} exists and is not a regular file")
        if not out.stat().st_mode & (stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH) or \
                not os.access(out, os.W_OK):
            raise ValueError(f"{name} is read-only; refusing to replace it (make it "
                             f"writable or choose another file)")
    directory = out.absolute().parent
    existing = directory
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise ValueError(f"{name} cannot be written: {str(existing)!r} is not a directory")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise ValueError(f"{name} cannot be written: no permission to write in "
                         f"{str(existing)!r}")


class OutputLock:
    """An exclusive lock on a sweep's output: ``<out>.lock``, holding the PID and command of
    the process that holds it, removed on :meth:`release`.

    The lock is ``flock`` on the file (released by the system when its holder dies, so a
    lock file left by a killed process takes nobody's turn).  Use :meth:`acquire`.

    Parameters
    ----------
    out : Path
        The output file.
    fd : int
        The locked, open lock file.
    """

    def __init__(self, out: Path, fd: int):
        self.out = out
        self.path = lock_path(out)
        self.fd = fd

    @classmethod
    def acquire(cls, out: Path) -> OutputLock:
        """Take the lock of ``out``, creating its directory if needed, and remove the
        temporary files that dead processes left beside it.

        Parameters
        ----------
        out : Path
            The output file.

        Returns
        -------
        OutputLock

        Raises
        ------
        OutputInUseError
            If another process holds it (the message names that process).
        ValueError
            If the directory cannot be created or the lock file cannot be written there.
        """
        path = lock_path(out)
        try:
            out.parent.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise ValueError(f"out = {str(out)!r} cannot be written: cannot create the "
                             f"directory {str(out.parent)!r} ({error.strerror or error})"
                             ) from None
        while True:
            try:
                fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
            except OSError as error:
                raise ValueError(f"out = {str(out)!r} cannot be written: cannot create "
                                 f"files in {str(out.parent)!r} ({error.strerror or error})"
                                 ) from None
            try:
                _lock(fd)
            except BlockingIOError:
                holder = _holder(fd)
                os.close(fd)
                raise OutputInUseError(
                    f"out = {str(out)!r} is in use by another flapsim process ({holder}); "
                    f"wait for it to finish, or stop it") from None
            except BaseException:
                os.close(fd)
                raise
            # the holder may have removed the file between our open and our lock: then the
            # lock is on a file nobody else will see, and the file at ``path`` is anew
            try:
                same = os.path.samestat(os.fstat(fd), os.stat(path))
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        command = shlex.join(sys.argv).replace("\n", " ")[:500]
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()} {command}\n".encode("utf-8", "replace"))
        lock = cls(out, fd)
        lock.remove_stale_temporaries()
        return lock

    def remove_stale_temporaries(self) -> None:
        """Delete the temporary files of this output (and its checkpoint) that a process no
        longer running left behind (killed while writing)."""
        directory = self.out.parent
        prefix = self.out.name
        for entry in os.listdir(directory):
            if not entry.startswith(prefix):
                continue
            rest = entry[len(prefix):]
            if rest.startswith(".partial.jsonl."):
                rest = rest[len(".partial.jsonl"):]
            match = _TEMPORARY.fullmatch(rest)
            if match and not _running(int(match.group(1))):
                with contextlib.suppress(OSError):
                    (directory / entry).unlink()

    def release(self) -> None:
        """Remove the lock file and release the lock (idempotent)."""
        if self.fd is None:
            return
        with contextlib.suppress(OSError):
            self.path.unlink()  # while still locked: nobody can take it in between
        os.close(self.fd)
        self.fd = None


def _lock(fd: int) -> None:
    """flock(LOCK_EX | LOCK_NB), or its Windows equivalent; BlockingIOError when held."""
    try:
        import fcntl
    except ImportError:  # Windows
        import msvcrt

        try:
            msvcrt.locking(fd, msvcrt.LK_NBLCK, 1)
        except OSError:
            raise BlockingIOError from None
        return
    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)


def _holder(fd: int) -> str:
    """``PID <pid>: <command>`` from a lock file another process holds."""
    text = ""
    for _ in range(50):  # it writes its PID just after taking the lock
        try:
            os.lseek(fd, 0, os.SEEK_SET)
            text = os.read(fd, 4096).decode("utf-8", "replace").strip()
        except OSError:  # Windows: the holder's locked byte cannot be read
            break
        if text:
            break
        time.sleep(0.01)
    pid, _, command = text.partition(" ")
    if not pid.isdigit():
        return "PID unknown"
    return f"PID {pid}: {command}" if command else f"PID {pid}"


def _running(pid: int) -> bool:
    if pid == os.getpid():
        return False  # a file of ours that an earlier sweep of this process left
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # exists, not ours
        return True
    return True
