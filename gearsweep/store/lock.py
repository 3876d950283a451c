"""One run per output: an advisory lock on ``<store>.lock`` held for the whole run.

The lock is taken before anything of the store is touched, so a second run into the same
output is refused without truncating the first one's files. ``flock`` locks die with their
process, so a run killed with SIGKILL never leaves a stale lock; the lock file itself is
removed when the run ends (and a leftover one is harmless).
"""

from __future__ import annotations

import errno
import fcntl
import os
from pathlib import Path


class OutputBusy(Exception):
    """Another run holds the output's lock."""


class OutputLock:
    """Exclusive, non-blocking lock of one store path (a context manager).

    Parameters
    ----------
    store : the final store path; the lock file is ``<store>.lock`` beside it
    """

    def __init__(self, store: str | Path) -> None:
        self.store = Path(store)
        self.path = self.store.with_name(self.store.name + ".lock")
        self._fd: int | None = None

    def acquire(self) -> None:
        """Take the lock; :class:`OutputBusy` if another run holds it, OSError if the
        folder cannot be written."""
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as exc:
                os.close(fd)
                if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                    raise OutputBusy(self._holder()) from None
                raise
            # the file may have been removed by the previous holder between open and flock
            try:
                same = os.stat(self.path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        self._fd = fd

    def _holder(self) -> str:
        try:
            pid = self.path.read_text().strip()
        except OSError:
            pid = ""
        who = f"process {pid}" if pid else "another process"
        return (
            f"{self.store}: another run ({who}) is writing this output; wait for it to end, "
            "or choose another --out"
        )

    def release(self) -> None:
        if self._fd is None:
            return
        try:
            self.path.unlink(missing_ok=True)
        finally:
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> OutputLock:
        self.acquire()
        return self

    def __exit__(self, *exc) -> None:
        self.release()
