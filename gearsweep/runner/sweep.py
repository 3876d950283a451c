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

import time
from collections.abc import Callable

import numpy as np

from gearsweep.config import Study
from gearsweep.records import HistoryRecord
from gearsweep.runner.plan import LinePlan, chunk_size
from gearsweep.runner.tasks import KeptHistory, SegmentResult, SweepSegment
from gearsweep.store import StoreWriter

#: points per task of a continuation line (the next segment starts from this one's end)
LINE_SEGMENT = 16


class SweepDriver:
    """Tasks of the sweep lines, maps and kept points still to do, and what to do with results.

    Parameters
    ----------
    study : the resolved study
    lines : the row groups (:func:`gearsweep.runner.plan.sweep_lines`)
    writer : the store being written
    jobs : worker processes (chunks are sized so that every worker gets several)
    progress : called with the number of points each result brings
    point_s : estimated single-core seconds of one point (the task size)
    lanes : points of one ensemble-kernel block (1: no ensemble); chunks are whole blocks
    """

    def __init__(
        self,
        study: Study,
        lines: list[LinePlan],
        writer: StoreWriter,
        jobs: int,
        progress: Callable[[int], None] | None = None,
        point_s: float = 0.05,
        lanes: int = 1,
    ) -> None:
        self.study = study
        self.lines = {line.group: line for line in lines}
        self.writer = writer
        self.jobs = jobs
        self.progress = progress
        self.batch_size = study.run.batch_size
        self.point_s = point_s
        self.lanes = lanes
        self._last_checkpoint = time.perf_counter()
        # chain (flat row indices in run order) of every continuation row, by group
        self._chain_of: dict[str, dict[int, np.ndarray]] = {}
        for line in lines:
            if line.continuation:
                self._chain_of[line.group] = {int(c[0]): c for c in line.chains()}

    def points_done(self) -> int:
        done = sum(int(self.writer.done(group).sum()) for group in self.lines)
        return done + sum(self.writer.history_done(i) for i in range(len(self.study.points or ())))

    def first_tasks(self) -> list:
        """Every independent chunk, the first open segment of each continuation line (one
        per map row), every kept point: all that is not done yet."""
        tasks: list = []
        for group, line in self.lines.items():
            done = self.writer.done(group)
            for chain in line.chains():
                todo = chain[~done[chain]]
                if todo.size == 0:
                    continue
                if not line.continuation:
                    size = self.batch_size or chunk_size(
                        todo.size, self.jobs, self.point_s, self.lanes
                    )
                    for c in range(0, todo.size, size):
                        tasks.append(self._segment(line, todo[c : c + size], False))
                else:
                    pos = int(np.flatnonzero(~done[chain])[0])
                    tasks.append(
                        self._next_segment(line, chain, pos, self._resume_state(line, chain, pos))
                    )
        for i, overrides in enumerate(self.study.points or ()):
            if not self.writer.history_done(i):
                tasks.append(KeptHistory(self.study, i, overrides))
        return tasks

    def _resume_state(self, line: LinePlan, chain: np.ndarray, pos: int) -> np.ndarray | None:
        """Start state of a continuation line resumed at position ``pos`` of its chain."""
        if pos == 0:
            return None
        prev = int(chain[pos - 1])
        status = int(self.writer.row(line.group, "status", prev))
        return self.writer.final_state(line.group, prev) if status == 0 else None

    def _segment(self, line: LinePlan, idx, continuation: bool, y_start=None) -> SweepSegment:
        return SweepSegment(
            self.study,
            line.group,
            tuple(int(i) for i in idx),
            tuple(line.assignments(self.study, int(i)) for i in idx),
            continuation,
            None if y_start is None else tuple(float(v) for v in y_start),
        )

    def _next_segment(self, line: LinePlan, chain: np.ndarray, pos: int, y_start) -> SweepSegment:
        size = self.batch_size or LINE_SEGMENT
        return self._segment(line, chain[pos : pos + size], True, y_start)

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
            self.writer.write_row(result.group, i, record)
        self._tick(len(result.indices))
        if not task.continuation:
            return []
        line = self.lines[result.group]
        n_col = len(line.values)
        last = result.indices[-1]
        chain = self._chain_of[result.group][(last // n_col) * n_col]
        pos = int(np.flatnonzero(chain == last)[0]) + 1
        if pos < chain.size:
            return [self._next_segment(line, chain, pos, result.last_state())]
        return []

    def _tick(self, n: int) -> None:
        now = time.perf_counter()
        if now - self._last_checkpoint > 2.0:
            self.writer.checkpoint_elapsed()
            self._last_checkpoint = now
        if self.progress is not None:
            self.progress(n)
