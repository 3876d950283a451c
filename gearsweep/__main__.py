"""The ``gearsweep`` command (console script) and ``python -m gearsweep``.

Before anything heavy is imported, SIGINT and SIGTERM are set to exit at once with
128 + signal number: a KeyboardInterrupt raised inside an import (numpy, numba) could surface
as another error with a traceback. Exiting is safe at any moment, because a store is never
half-written (see :mod:`gearsweep.store.writer`); a run installs its own handlers before it
computes (:mod:`gearsweep.runner.interrupt`), so that it stops at a safe point instead.

When the command is over, the process leaves without tearing the interpreter down
(:func:`_leave`): freeing numba's compiler state module by module took 0.15-0.2 s of a
1.1 s run.
"""

import atexit
import os
import signal
import sys
import threading


def _exit_now(signum, frame) -> None:
    os.write(2, b"interrupted\n")
    os._exit(128 + signum)


def _exit_code(code: object) -> int:
    """The exit status ``sys.exit(code)`` gives (None: 0; a message: printed, 1)."""
    if code is None:
        return 0
    if isinstance(code, int):
        return code
    print(code, file=sys.stderr)
    return 1


def _leave(code: object) -> None:
    """Exit with ``code`` as ``sys.exit`` would, minus the interpreter's teardown: the exit
    handlers run (weakref finalizers, logging, multiprocessing, h5py), the standard streams
    are flushed, and the process ends. Only when this thread is the last one: with any other
    thread alive (a Dask client, an executor still shutting down), the normal exit joins it."""
    if threading.active_count() > 1:
        sys.exit(code)
    status = _exit_code(code)
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # closed or broken pipe: as the normal exit ignores it
            pass
    os._exit(status)


def main() -> None:
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, _exit_now)
    from gearsweep.cli import entry

    try:
        entry()
    except SystemExit as exc:
        _leave(exc.code)
    _leave(0)


if __name__ == "__main__":
    main()
