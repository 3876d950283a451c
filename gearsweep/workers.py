"""The first thing a worker process runs: ignore SIGINT, and die with the parent.

Kept free of heavy imports (no numba, no gearsweep subpackage) so that it runs within a
fraction of a second of the worker's start, before the worker imports the kernels: a parent
killed by SIGKILL while its workers are still starting must not leave them behind.

Two mechanisms, so that neither a race nor a missing feature leaves an orphan: the kernel's
parent-death signal (Linux ``prctl(PR_SET_PDEATHSIG, SIGKILL)``), and a watchdog thread that
exits when the parent process id changes (the worker was re-parented).
"""

from __future__ import annotations

import ctypes
import os
import signal
import threading
import time

#: how often the watchdog checks that the parent is alive, s
WATCH_S = 0.25
_PR_SET_PDEATHSIG = 1


def _watch_parent(parent_pid: int) -> None:
    while True:
        if os.getppid() != parent_pid:
            os._exit(0)
        time.sleep(WATCH_S)


def init_worker(parent_pid: int) -> None:
    """Run at the start of every local worker (its executor's ``initializer``)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent decides what Ctrl-C stops
    # a forked worker inherits the run's SIGTERM handler (a flag only the parent reads):
    # SIGTERM ends a worker, as in a fresh interpreter
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    try:
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    except (OSError, AttributeError):  # not Linux: the watchdog alone
        pass
    if os.getppid() != parent_pid:  # the parent died before the signal was armed
        os._exit(0)
    threading.Thread(target=_watch_parent, args=(parent_pid,), daemon=True).start()
