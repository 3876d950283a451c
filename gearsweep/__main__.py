"""The ``gearsweep`` command (console script) and ``python -m gearsweep``.

Before anything heavy is imported, SIGINT and SIGTERM are set to exit at once with
128 + signal number: a KeyboardInterrupt raised inside an import (numpy, numba) could surface
as another error with a traceback. Exiting is safe at any moment, because a store is never
half-written (see :mod:`gearsweep.store.writer`); a run installs its own handlers before it
computes (:mod:`gearsweep.runner.interrupt`), so that it stops at a safe point instead.
"""

import os
import signal


def _exit_now(signum, frame) -> None:
    os.write(2, b"interrupted\n")
    os._exit(128 + signum)


def main() -> None:
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, _exit_now)
    from gearsweep.cli import entry

    entry()


if __name__ == "__main__":
    main()
