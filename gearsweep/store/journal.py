"""Append-only journal of finished tasks, beside an unfinished store (``<store>.partial.journal``).

The stochastic part of a study is a sequence of rounds whose tasks depend on earlier results
(map refinement, verification, bisection on σ). Each finished task's result is appended here
under its content-derived id; a resumed run replays the same deterministic sequence and takes
every result it finds instead of recomputing it, so its numbers are bitwise those of an
uninterrupted run.

A record is ``MAGIC | length (8 bytes) | crc32 (4 bytes) | pickle``, written with one
``write`` on a file opened for appending. A process killed at any moment leaves at most one
torn record at the end; :meth:`Journal.load` stops at the first record that is short or fails
its checksum and cuts the file there.
"""

from __future__ import annotations

import os
import pickle
import struct
import zlib
from pathlib import Path
from typing import Any

MAGIC = b"GSJ1"
_HEADER = struct.Struct("<4sQI")


class Journal:
    """Finished task results by task id; see the module docstring.

    Parameters
    ----------
    path : the journal file (created on the first append)
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._results: dict[str, Any] = {}
        self._fd: int | None = None

    def load(self) -> int:
        """Read every intact record (later ones win); cut a torn tail. Returns the count."""
        if not self.path.exists():
            return 0
        data = self.path.read_bytes()
        pos = good = 0
        while pos + _HEADER.size <= len(data):
            magic, length, crc = _HEADER.unpack_from(data, pos)
            start, stop = pos + _HEADER.size, pos + _HEADER.size + length
            if magic != MAGIC or stop > len(data):
                break
            payload = data[start:stop]
            if zlib.crc32(payload) != crc:
                break
            try:
                task_id, result = pickle.loads(payload)
            except Exception:  # noqa: BLE001 - a record we cannot read ends the journal
                break
            self._results[task_id] = result
            pos = good = stop
        if good < len(data):
            with open(self.path, "r+b") as fh:
                fh.truncate(good)
        return len(self._results)

    def __contains__(self, task_id: str) -> bool:
        return task_id in self._results

    def __len__(self) -> int:
        return len(self._results)

    def get(self, task_id: str) -> Any:
        return self._results[task_id]

    def append(self, task_id: str, result: Any) -> None:
        """Record one finished task (one ``write`` call, so a kill tears at most this one)."""
        payload = pickle.dumps((task_id, result), protocol=pickle.HIGHEST_PROTOCOL)
        record = _HEADER.pack(MAGIC, len(payload), zlib.crc32(payload)) + payload
        if self._fd is None:
            self._fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
        view = memoryview(record)
        while view:
            written = os.write(self._fd, view)
            view = view[written:]
        self._results[task_id] = result

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def remove(self) -> None:
        self.close()
        self.path.unlink(missing_ok=True)


def count_records(path: str | Path) -> int:
    """Number of intact records in a journal file, without changing it (for ``info``)."""
    path = Path(path)
    if not path.exists():
        return 0
    data = path.read_bytes()
    pos = n = 0
    while pos + _HEADER.size <= len(data):
        magic, length, crc = _HEADER.unpack_from(data, pos)
        stop = pos + _HEADER.size + length
        if magic != MAGIC or stop > len(data) or zlib.crc32(data[pos + _HEADER.size : stop]) != crc:
            break
        pos, n = stop, n + 1
    return n
