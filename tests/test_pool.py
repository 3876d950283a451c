"""The task pool: where its tasks run, and its forked workers when one dies in the middle of
writing its result.

A forked worker that is killed while it writes a result leaves part of a message in the result
pipe; the executor's manager thread then waits for the rest. These tests put a worker in that
state on purpose (it writes a message header promising more bytes than it sends) and check
that leaving the pool, and a worker's death, are still handled at once.
"""

from __future__ import annotations

import os
import signal
import struct
import sys
import threading
import time
from pathlib import Path

import pytest

from gearsweep.runner.pool import TaskPool, fork_available
from gearsweep.runner.tasks import execute

pytestmark = pytest.mark.skipif(not fork_available(), reason="forked workers need Linux")

#: how long a pool may take to stop or recover before the test calls it hung, s
HANG_S = 30.0


def _write_half_a_result() -> None:
    """In a forked worker: write the start of a result message to the executor's result pipe
    (a header announcing 1 MiB, then 16 bytes), as a worker killed mid-write leaves it."""
    frame = sys._getframe()
    while "result_queue" not in frame.f_locals:
        frame = frame.f_back
    writer = frame.f_locals["result_queue"]._writer
    os.write(writer.fileno(), struct.pack("!i", 1 << 20) + b"x" * 16)


class _HalfWritten:
    """Writes half a result, says so through ``marker``, then dies (``die``) or waits."""

    def __init__(self, marker: str, die: bool) -> None:
        self.marker = marker
        self.die = die

    def run(self) -> str:
        if Path(self.marker).exists():  # the second attempt computes normally
            return "computed"
        _write_half_a_result()
        Path(self.marker).touch()
        if self.die:
            os.kill(os.getpid(), signal.SIGKILL)
        time.sleep(3 * HANG_S)
        return "never"

    def failed(self, message: str) -> str:
        return f"failed: {message}"


class _Here:
    """Says where it ran: ``"here"`` in the test's process, else the worker's pid."""

    def __init__(self, parent: int | None = None, seconds: float = 0.0) -> None:
        self.parent = os.getpid() if parent is None else parent
        self.seconds = seconds

    def run(self) -> str | int:
        time.sleep(self.seconds)
        return "here" if os.getpid() == self.parent else os.getpid()

    def failed(self, message: str) -> str:
        return f"failed: {message}"


def _wait_for(path: Path) -> None:
    deadline = time.monotonic() + HANG_S
    while not path.exists():
        assert time.monotonic() < deadline, "the worker never started its task"
        time.sleep(0.01)
    time.sleep(0.3)  # the manager thread has read the header and waits for the rest


def _unblock(executor) -> None:
    """What the fix does, done by hand so that a failing test does not hang the session."""
    queue = getattr(executor, "_result_queue", None)
    if queue is not None:
        queue._writer.close()


def _hangs(target, seen: dict) -> bool:
    """Run ``target`` in a thread: whether it was still running after :data:`HANG_S`. A hung
    one is then freed (:func:`_unblock` on ``seen["executor"]``) so that the session goes on."""
    thread = threading.Thread(target=target, daemon=True)
    thread.start()
    thread.join(HANG_S)
    hung = thread.is_alive()
    if hung:
        _unblock(seen["executor"])
        thread.join(HANG_S)
    return hung


class _Leave(Exception):
    pass


def test_leaving_the_pool_kills_a_worker_caught_writing_its_result(tmp_path):
    marker = tmp_path / "written"
    pool = TaskPool(jobs=2, start_method="fork")
    seen: dict = {}

    def run_and_leave() -> None:
        try:
            with pool:
                seen["executor"] = pool._executor
                pool._executor.submit(execute, _HalfWritten(str(marker), die=False))
                _wait_for(marker)
                raise _Leave  # what SIGTERM does: Interrupted raised inside the pool
        except _Leave:
            seen["left"] = True

    hung = _hangs(run_and_leave, seen)
    assert not hung, "leaving the pool waited for a result the killed worker never finished"
    assert seen.get("left")


def test_a_worker_dying_while_writing_its_result_costs_only_its_task(tmp_path):
    marker = tmp_path / "written"
    pool = TaskPool(jobs=2, start_method="fork")
    results: list = []
    seen: dict = {}

    def run() -> None:
        with pool:
            seen["executor"] = pool._executor
            tasks = [_HalfWritten(str(marker), die=True), _Here()]  # the second is the parent's
            pool.run(tasks, lambda _task, result: results.append(result))

    hung = _hangs(run, seen)
    assert not hung, "the pool never noticed its worker had died"
    assert len(results) == 2 and "computed" in results, results
    assert pool.restarts == 1


def test_two_lines_on_two_jobs_run_side_by_side():
    """Two tasks on ``-j 2`` (one worker beside the parent): one runs here while the other runs
    on the worker, as two continuation lines (directions, cases) should. Handing both to the
    worker, as the pool once did, ran them one after the other."""
    results: list = []
    with TaskPool(jobs=2, start_method="fork") as pool:
        pool.run([_Here(seconds=0.5), _Here(seconds=0.5)], lambda _t, r: results.append(r))
    on_worker = [r for r in results if r != "here"]
    assert results.count("here") == 1, f"expected one task here, one on the worker: {results}"
    assert len(on_worker) == 1 and isinstance(on_worker[0], int), results


def test_a_pool_broken_before_a_task_is_handed_over_runs_it_on_a_new_one():
    """A worker that dies between two looks at the pool breaks the executor: the next task
    handed to it is refused (BrokenProcessPool from ``submit``, not from a future). That task
    never ran: the pool is restarted and it runs there."""
    results: list = []
    with TaskPool(jobs=2, start_method="fork") as pool:
        executor = pool._executor
        (worker,) = executor._processes.values()
        worker.kill()
        deadline = time.monotonic() + HANG_S
        while not executor._broken:
            assert time.monotonic() < deadline, "the executor never noticed its dead worker"
            time.sleep(0.01)
        pool.run([_Here(), _Here()], lambda _t, r: results.append(r))
    assert len(results) == 2 and results.count("here") == 1, results
    assert pool.restarts == 1


# -- running ahead -------------------------------------------------------------------------


class _Ahead(_Here):
    """A :class:`_Here` with the ``task_id`` that running ahead needs; ``marker`` (if given)
    is created when it starts."""

    def __init__(self, key: str, seconds: float = 0.0, marker: str | None = None) -> None:
        super().__init__(seconds=seconds)
        self.key = key
        self.marker = marker

    @property
    def task_id(self) -> str:
        return self.key

    def run(self) -> str | int:
        if self.marker is not None:
            Path(self.marker).touch()
        return super().run()


def _until(condition, what: str) -> None:
    deadline = time.monotonic() + HANG_S
    while not condition():
        assert time.monotonic() < deadline, what
        time.sleep(0.01)


def test_tasks_run_ahead_on_the_worker_and_map_takes_their_results():
    tasks = [_Ahead(f"t{i}") for i in range(5)]
    with TaskPool(jobs=2, start_method="fork") as pool:
        pool.prefetch(tasks)
        _until(lambda: len(pool._ahead.results) == 5, "the tasks never ran ahead")
        results = pool.map(tasks)
        assert pool.taken_ahead == 5
        assert pool.left_ahead == 0
    assert all(isinstance(r, int) for r in results), results  # all on the worker, none here


def test_tasks_not_yet_started_ahead_are_run_by_map_as_usual():
    """With one worker and one task ahead at a time, most of a long list has not started when
    ``map`` asks for it: those run as usual (here and on the worker), none twice."""
    tasks = [_Ahead(f"t{i}", seconds=0.2) for i in range(6)]
    with TaskPool(jobs=2, start_method="fork") as pool:
        pool.prefetch(tasks)
        _until(lambda: pool._ahead.running or pool._ahead.results, "nothing ran ahead")
        results = pool.map(tasks)
        assert 1 <= pool.taken_ahead < 6
        assert pool.left_ahead == 0
    assert len(results) == 6 and "here" in results, results


def test_tasks_in_the_journal_do_not_run_ahead():
    tasks = [_Ahead("done-before"), _Ahead("new")]
    with TaskPool(jobs=2, start_method="fork") as pool:
        pool.prefetch(tasks, journal={"done-before": "from the journal"})
        ahead = pool._ahead
        with ahead.lock:
            known = [*ahead.queued, *ahead.results, *(t.task_id for t, _ in ahead.running.values())]
        assert known == ["new"]


def test_in_process_pools_do_not_run_ahead():
    with TaskPool(jobs=1) as pool:
        pool.prefetch([_Ahead("t")])
        assert pool._ahead is None and pool.left_ahead == 0


def test_a_worker_killed_while_it_runs_ahead_costs_nothing(tmp_path):
    marker = tmp_path / "started"
    slow = _Ahead("slow", seconds=3 * HANG_S, marker=str(marker))
    with TaskPool(jobs=2, start_method="fork") as pool:
        pool.prefetch([slow])
        _until(marker.exists, "the task never started ahead")
        (worker,) = pool._executor._processes.values()
        worker.kill()
        _until(lambda: pool._ahead.executor is None, "running ahead never saw the dead worker")
        again = _Ahead("slow")  # the same task, quick this time (what the study asks for)
        results = pool.map([again, _Ahead("other")])
    assert len(results) == 2 and not any(str(r).startswith("failed") for r in results), results
    assert pool.restarts == 1


def test_leaving_the_pool_does_not_wait_for_tasks_running_ahead(tmp_path):
    marker = tmp_path / "started"
    pool = TaskPool(jobs=2, start_method="fork")
    seen: dict = {}

    def run_and_leave() -> None:
        with pool:
            seen["executor"] = pool._executor
            pool.prefetch([_Ahead("slow", seconds=3 * HANG_S, marker=str(marker))])
            _until(marker.exists, "the task never started ahead")
        seen["left"] = True

    assert not _hangs(run_and_leave, seen), "leaving the pool waited for a task run ahead"
    assert seen.get("left")


def test_local_workers_do_not_import_dask():
    """The exceptions that mean a lost worker include Dask's KilledWorker only once Dask is in
    use: importing distributed just to name it took 0.4 s of every parallel run's start."""
    import subprocess

    code = (
        "import sys\n"
        "from gearsweep.runner.pool import TaskPool, _lost_errors\n"
        "with TaskPool(2, start_method='fork') as pool:\n"
        "    assert pool.map([], None) == []\n"
        "    pool.run([], lambda task, result: None)\n"
        "assert 'distributed' not in sys.modules, 'distributed imported'\n"
        "assert [e.__name__ for e in _lost_errors()] == ['BrokenProcessPool']\n"
        "try:\n"
        "    import distributed\n"
        "except ImportError:\n"
        "    sys.exit(0)\n"
        "assert distributed.KilledWorker in _lost_errors()\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
