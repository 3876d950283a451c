"""The deterministic part of a run: sweep lines and kept points, written row by row.

Independent points are cut into chunks that run in parallel. A continuation line (forward,
backward) runs as a chain of segments, each submitted when the previous one returns,
because every point starts from the final state of the one before (seed 002); different
lines run in parallel. A resumed run skips the rows already marked done: an independent
point is independent of everything else, and a continuation line restarts from the last
done row's final state (or from the initial state when that row failed, as the
uninterrupted run did), so the numbers are bitwise those of an uninterrupted run.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from gearsweep.config import Study
from gearsweep.records import HistoryRecord
from gearsweep.runner.tasks import KeptHistory, SegmentResult, SweepSegment
from gearsweep.store import StoreWriter

#: points per task of a continuation line (the next segment starts from this one's end)
LINE_SEGMENT = 16
#: most points per task of an independent sweep
MAX_CHUNK = 64


class SweepDriver:
    """Tasks of the sweep lines and kept points still to do, and what to do with results.

    Parameters
    ----------
    study : the resolved study
    lines : {line name: values in sweep order}
    writer : the store being written
    jobs : worker processes (chunks are sized so that every worker gets several)
    progress : called with the number of points each result brings
    """

    def __init__(
        self,
        study: Study,
        lines: dict[str, np.ndarray],
        writer: StoreWriter,
        jobs: int,
        progress: Callable[[int], None] | None = None,
    ) -> None:
        self.study = study
        self.lines = lines
        self.writer = writer
        self.jobs = jobs
        self.progress = progress
        self.batch_size = study.run.batch_size
        self._last_checkpoint = time.perf_counter()

    def points_done(self) -> int:
        done = sum(int(self.writer.done(name).sum()) for name in self.lines)
        return done + sum(self.writer.history_done(i) for i in range(len(self.study.points or ())))

    def first_tasks(self) -> list:
        """Every independent chunk, the first segment of each continuation line, every kept
        point: all that is not done yet."""
        tasks: list = []
        for name in self.lines:
            todo = np.flatnonzero(~self.writer.done(name))
            if todo.size == 0:
                continue
            if name == "independent":
                size = self.batch_size or min(
                    MAX_CHUNK, max(1, math.ceil(todo.size / (8 * self.jobs)))
                )
                for c in range(0, todo.size, size):
                    idx = todo[c : c + size]
                    tasks.append(self._segment(name, idx, continuation=False))
            else:
                first = int(todo[0])
                tasks.append(self._next_segment(name, first, self._resume_state(name, first)))
        for i, overrides in enumerate(self.study.points or ()):
            if not self.writer.history_done(i):
                tasks.append(KeptHistory(self.study, i, overrides))
        return tasks

    def _resume_state(self, line: str, first: int) -> np.ndarray | None:
        """Start state of a continuation line resumed at row ``first``."""
        if first == 0:
            return None
        status = int(self.writer.row(line, "status", first - 1))
        return self.writer.final_state(line, first - 1) if status == 0 else None

    def _segment(self, line: str, idx, continuation: bool, y_start=None) -> SweepSegment:
        values = self.lines[line]
        return SweepSegment(
            self.study,
            line,
            tuple(int(i) for i in idx),
            tuple(float(values[i]) for i in idx),
            continuation,
            None if y_start is None else tuple(float(v) for v in y_start),
        )

    def _next_segment(self, line: str, start: int, y_start) -> SweepSegment:
        size = self.batch_size or LINE_SEGMENT
        idx = range(start, min(start + size, len(self.lines[line])))
        return self._segment(line, idx, continuation=True, y_start=y_start)

    def on_result(self, task, result) -> list:
        """Write a result; return the next segment of its continuation line, if any."""
        handler = {KeptHistory: self._write_history, SweepSegment: self._write_segment}
        return handler[type(task)](task, result)

    def _write_history(self, task: KeptHistory, result: HistoryRecord) -> list:
        self.writer.write_history(result)
        self._tick(1)
        return []

    def _write_segment(self, task: SweepSegment, result: SegmentResult) -> list:
        for i, record in zip(result.indices, result.records, strict=True):
            self.writer.write_point(result.line, i, record)
        self._tick(len(result.indices))
        nxt = result.indices[-1] + 1
        if task.continuation and nxt < len(self.lines[result.line]):
            return [self._next_segment(result.line, nxt, result.last_state())]
        return []

    def _tick(self, n: int) -> None:
        now = time.perf_counter()
        if now - self._last_checkpoint > 2.0:
            self.writer.checkpoint_elapsed()
            self._last_checkpoint = now
        if self.progress is not None:
            self.progress(n)
