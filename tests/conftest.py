"""Shared test helpers."""

from __future__ import annotations

import errno
import os


def fill_disk_after(monkeypatch, writes: int) -> None:
    """Make ``os.pwrite`` (how the store writes rows) fail with ENOSPC after ``writes`` calls,
    as a disk that fills up during a run; ``monkeypatch.undo()`` frees the space."""
    real = os.pwrite
    calls = [0]

    def filling(fd, data, offset):
        calls[0] += 1
        if calls[0] > writes:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(fd, data, offset)

    monkeypatch.setattr(os, "pwrite", filling)
