"""Interruption by SIGINT (Ctrl-C) or SIGTERM, handled at safe points only.

While a run is going, both signals only set a flag (:func:`catch_signals`). The runner checks
it between points and between task results (:func:`check`) and raises :class:`Interrupted`
there, so that a signal never lands inside a compiled kernel (where it would surface as a
``SystemError`` and be recorded as a failed point) and the store is left with whole rows only.
Worker processes ignore SIGINT (a terminal sends it to the whole process group): the parent
decides, and stops them.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager

_requested = 0


class Interrupted(Exception):
    """The run was asked to stop (``signum`` is SIGINT or SIGTERM)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum

    @property
    def exit_code(self) -> int:
        """130 for SIGINT, 143 for SIGTERM (128 + signal number)."""
        return 128 + self.signum


def requested() -> int:
    """The signal number asked for, 0 if none."""
    return _requested


def check() -> None:
    """Raise :class:`Interrupted` if a signal arrived."""
    if _requested:
        raise Interrupted(_requested)


def _handler(signum, frame) -> None:
    global _requested
    if not _requested:
        _requested = signum


@contextmanager
def catch_signals() -> Iterator[None]:
    """Turn SIGINT and SIGTERM into the flag for the duration (main thread only; elsewhere a
    no-op). The previous handlers come back afterwards."""
    global _requested
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _requested = 0
    previous = {s: signal.signal(s, _handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
        _requested = 0
