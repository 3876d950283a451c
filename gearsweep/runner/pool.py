"""Where tasks run: in-process, in local worker processes, or on a Dask cluster.

Local workers start in one of two ways (``run.start_method``): ``fork`` makes each a copy of
the run process after it has loaded the kernels (no interpreter start, no imports, no kernel
load: the worker computes at once; Linux), ``spawn`` starts fresh interpreters through
joblib's loky executor (each pays 2.5-4 s of start-up, overlapped with the parent's own by
:func:`prestart_workers`). ``auto`` takes ``fork`` where the platform has it. Measured side by
side: benchmarks/README.md ("Two cores").

:class:`TaskPool` runs tasks (see :mod:`gearsweep.runner.tasks`) and hands each result to a
callback as it arrives; the callback may return follow-up tasks (the next segment of a
continuation line). What it guarantees, whatever the backend:

* results never depend on which worker computed them, or on how many there are;
* a worker that dies (killed, out of memory, crashed) costs only its tasks: the pool is
  restarted and every task that was in flight is run again; a task whose worker dies
  :data:`MAX_ATTEMPTS` times is recorded as failed through its ``failed()`` result. This holds
  however the worker dies: between two looks at the pool (the next hand-over is refused) or
  while it writes a result (the executor cannot tell; the pool watches its forked workers);
* on two or more jobs the parent runs the last task queued itself, so that the lines of a
  study (directions, cases) run side by side;
* tasks known in advance can run ahead (:meth:`TaskPool.prefetch`) on local workers that
  would otherwise wait while the parent computes a small round alone or does its own
  analysis; a later run takes their results (by ``task_id``) instead of computing them;
* SIGINT/SIGTERM (see :mod:`gearsweep.runner.interrupt`) are noticed within
  :data:`POLL_S` and raise :class:`~gearsweep.runner.interrupt.Interrupted` in the parent;
  leaving the pool on an exception kills the loky workers at once;
* loky workers ignore SIGINT (the parent decides) and die with their parent, even when it is
  killed by SIGKILL while they start (:mod:`gearsweep.workers`), so no run leaves orphans.
"""

from __future__ import annotations

import gc
import multiprocessing
import os
import sys
import threading
from collections import deque
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any

import gearsweep.runner.interrupt as interrupt
from gearsweep.runner.tasks import execute
from gearsweep.workers import init_worker

#: tries of one task before it is recorded as failed because its worker died
MAX_ATTEMPTS = 3
#: how often the parent looks for signals while waiting for results, s
POLL_S = 0.2
OnResult = Callable[[Any, Any], Iterable[Any] | None]


def fork_available() -> bool:
    """Whether local workers can be forked here (Linux; macOS's system libraries are not safe
    to use in a forked child, Windows has no fork)."""
    return sys.platform.startswith("linux") and "fork" in multiprocessing.get_all_start_methods()


def resolve_start_method(method: str) -> str:
    """``fork`` or ``spawn`` for the study's ``run.start_method`` (``auto``: ``fork`` where
    :func:`fork_available`). Raises RunError for ``fork`` where there is none."""
    if method == "auto":
        return "fork" if fork_available() else "spawn"
    if method == "fork" and not fork_available():
        raise RunError(
            f"run.start_method: 'fork' is not available on this platform ({sys.platform}); "
            "use 'spawn' or 'auto'"
        )
    return method


def _init_forked_worker(parent_pid: int) -> None:
    """:func:`~gearsweep.workers.init_worker`, and a forked worker forgets a signal its
    parent had noticed but not yet acted on (the parent stops the run; the worker's tasks must
    not stop themselves as interrupted)."""
    interrupt._requested = 0
    init_worker(parent_pid)


def _fork_executor(workers: int) -> ProcessPoolExecutor:
    """Workers forked from this process, now: they inherit its loaded kernels and modules.

    The executor forks all of them at its first task, before its own manager thread starts.
    They never touch the store this process has open: they leave through ``os._exit`` (no exit
    handler of the parent runs in them), and their garbage collector never sees the objects
    inherited from the parent (collected here first, then frozen while the workers fork), so
    that no inherited HDF5 handle can be closed, and its file written, from a worker."""
    gc.collect()
    gc.freeze()
    try:
        executor = ProcessPoolExecutor(
            max_workers=workers,
            mp_context=multiprocessing.get_context("fork"),
            initializer=_init_forked_worker,
            initargs=(os.getpid(),),
        )
        executor.submit(os.getpid).result()  # the workers fork here
    finally:
        gc.unfreeze()
    return executor


def _forked_workers(executor: ProcessPoolExecutor) -> list:
    """The worker processes of ``executor`` (none once it is shut down)."""
    return list((executor._processes or {}).values())


def _kill_forked(executor: ProcessPoolExecutor) -> None:
    """Kill the forked workers of ``executor`` and shut it down, without waiting for anything
    they were doing.

    A worker killed while it writes a result leaves part of a message in the result pipe; the
    executor's manager thread, reading it, would wait for the rest forever, because this
    process holds the pipe's write end too (the pipe never reports its end), and
    ``shutdown`` waits for that thread (so would the interpreter's exit). Closing this
    process's write end once the workers are dead ends the read: the thread sees a broken
    pool, fails the futures (their results are discarded) and stops."""
    processes = _forked_workers(executor)
    for process in processes:
        process.kill()
    for process in processes:
        process.join()
    executor._result_queue._writer.close()
    executor.shutdown(wait=True, cancel_futures=True)


def _loky_executor(workers: int):
    from joblib.externals.loky import get_reusable_executor

    return get_reusable_executor(
        max_workers=workers, timeout=60, initializer=init_worker, initargs=(os.getpid(),)
    )


def preload_kernels(
    model_name: str, exponents: int, ensemble: bool, method: str = "variational"
) -> int:
    """Load (from numba's cache) the kernels a study's points call, in this process: what a
    worker does first, so that its first task computes at once. ``method`` is the study's
    Lyapunov method (the two-trajectory estimate has a kernel of its own, without tangent
    vectors). Returns the process id."""
    from gearsweep.models import get_model
    from gearsweep.solvers import codegen, point

    model = get_model(model_name)
    params = model.defaults()
    y0 = model.default_initial_state(params)
    try:
        with codegen.compile_lock(
            model, point.kernel_tangents(method, exponents), ensemble
        ):  # a host's workers compile once
            point.short_run(model, params, y0, exponents, method)
            if ensemble:
                point.short_run_lanes(model, params, y0, exponents)
    except Exception:  # noqa: BLE001 - only a head start: the tasks report real failures
        pass
    return os.getpid()


def prestart_workers(
    jobs: int, model_name: str, exponents: int, ensemble: bool, method: str = "variational"
) -> None:
    """Start the ``jobs - 1`` loky workers of a run now and have each load the kernels, while
    the parent goes on with its own start (the kernel warm-up, the plan, the store): the
    executor is joblib's reusable one, which :class:`TaskPool` then finds running. Measured
    on the 401-point sbg_mesh sweep: see benchmarks/README.md."""
    if jobs <= 1:
        return
    executor = _loky_executor(jobs - 1)
    for _ in range(jobs - 1):
        executor.submit(preload_kernels, model_name, exponents, ensemble, method)


class _Ahead:
    """Tasks a study will ask for later, run now on workers that would otherwise wait (see
    :meth:`TaskPool.prefetch`).

    A feeder thread keeps at most ``limit`` of them with the executor at a time, so that a
    task the parent hands over later waits behind at most that many; each result is kept
    until :meth:`TaskPool.run` is given the same task (by ``task_id``), which then takes it
    (or the task's future, or the task itself if it never started). Results are never
    written anywhere from here: the caller journals what it takes, in its own thread.
    ``executor`` None pauses the feeder (a broken pool waits for the restart).

    :attr:`held` (set by a run while it has tasks left to hand to the workers) stops the
    feeder from handing over more: the executor's queue is first come, first served, and a
    task run ahead must not go in front of the run's own."""

    def __init__(self, executor: Any, limit: int) -> None:
        self.executor = executor
        self.limit = max(1, int(limit))
        self.lock = threading.Lock()
        self.queued: dict[str, tuple[Any, int]] = {}
        self.running: dict[Future, tuple[Any, int]] = {}
        self.results: dict[str, Any] = {}
        self.stopping = threading.Event()
        self.thread: threading.Thread | None = None
        self.held = False
        # a future that never runs: completed to wake the feeder when the hold is released
        self._wake: Future = Future()
        #: tasks whose result (or running future) a run took from here
        self.taken = 0

    def hold(self, held: bool) -> None:
        """Hold back (True) or release (False) the tasks not yet handed over."""
        if held == self.held:
            return
        with self.lock:
            self.held = held
            if not held:
                self._wake.set_result(None)
                self._wake = Future()

    def add(self, tasks: Iterable[Any]) -> None:
        with self.lock:
            for task in tasks:
                key = task.task_id
                if key not in self.results and key not in self.queued:
                    self.queued[key] = (task, 1)
            if self.queued and self.thread is None and not self.stopping.is_set():
                self.thread = threading.Thread(target=self._feed, name="gearsweep-ahead")
                self.thread.daemon = True
                self.thread.start()

    def _feed(self) -> None:
        lost_errors = _lost_errors()
        while not self.stopping.is_set():
            with self.lock:
                while (
                    self.executor is not None
                    and not self.held
                    and self.queued
                    and len(self.running) < self.limit
                ):
                    key = next(iter(self.queued))
                    task, attempt = self.queued.pop(key)
                    try:
                        future = self.executor.submit(execute, task)
                    except Exception:  # noqa: BLE001 - broken or shut down: wait for a restart
                        self.queued[key] = (task, attempt)
                        self.executor = None
                        break
                    self.running[future] = (task, attempt)
                futures = list(self.running)
                if not futures and not self.queued:
                    self.thread = None
                    return
                wake = self._wake
            done, _ = wait([*futures, wake], timeout=POLL_S, return_when=FIRST_COMPLETED)
            with self.lock:
                for future in done:
                    entry = self.running.pop(future, None)
                    if entry is None:  # taken over by a run meanwhile
                        continue
                    task, attempt = entry
                    try:
                        self.results[task.task_id] = future.result()
                    except lost_errors:  # the worker died: again on the restarted pool
                        self.executor = None
                        if attempt < MAX_ATTEMPTS:
                            self.queued[task.task_id] = (task, attempt + 1)
                    except Exception:  # noqa: BLE001 - a bug in the task or a cancelled
                        pass  # future: the run computes it (and records what it raises)

    def take(self, task: Any) -> tuple[str, Any]:
        """What is known of ``task`` (call with :attr:`lock` held): ``("done", result)``,
        ``("running", (future, attempt))``, or ``("none", None)`` (never started: no longer
        queued here either)."""
        key = getattr(task, "task_id", None)
        if key is None:
            return "none", None
        if key in self.results:
            self.taken += 1
            return "done", self.results.pop(key)
        for future, (queued_task, attempt) in self.running.items():
            if queued_task.task_id == key:
                del self.running[future]
                self.taken += 1
                return "running", (future, attempt)
        self.queued.pop(key, None)
        return "none", None

    def pause(self) -> None:
        """Before the pool restarts (call with :attr:`lock` held): what was running is queued
        again (its futures die with the old executor)."""
        self.executor = None
        for task, attempt in self.running.values():
            if attempt < MAX_ATTEMPTS:
                self.queued[task.task_id] = (task, attempt + 1)
        self.running.clear()

    def stop(self) -> bool:
        """Stop the feeder; whether tasks were still with the executor (their results are
        dropped)."""
        self.stopping.set()
        thread = self.thread
        if thread is not None:
            thread.join()
        with self.lock:
            busy = bool(self.running)
            self.running.clear()
            self.queued.clear()
            self.results.clear()
        return busy


class RunError(Exception):
    """A run that cannot start (bad output path, missing backend): exit code 2."""


def _lost_errors() -> tuple[type[BaseException], ...]:
    """Exceptions that mean the worker (not the task) failed: a broken local pool, and Dask's
    KilledWorker once Dask is in use. Only a Dask client, which has imported distributed,
    can raise that, so distributed is not imported here: on local workers that import was
    0.4 s of every parallel run's start, before its first task (benchmarks/README.md)."""
    errors: list[type[BaseException]] = [BrokenProcessPool]
    distributed = sys.modules.get("distributed")
    if distributed is not None:
        errors.append(distributed.KilledWorker)
    return tuple(errors)


class TaskPool:
    """A context manager that runs tasks; see the module docstring.

    Parameters
    ----------
    jobs : worker processes (1 and backend loky: in-process, no workers)
    backend : ``"loky"`` or ``"dask"``
    scheduler : Dask scheduler address; None starts a local cluster of ``jobs`` workers
    preload : (model name, exponents, ensemble, Lyapunov method): the arguments of
        :func:`preload_kernels`, which each Dask worker runs first
    start_method : ``fork`` or ``spawn`` (:func:`resolve_start_method`), local workers only
    """

    def __init__(
        self,
        jobs: int,
        backend: str = "loky",
        scheduler: str | None = None,
        preload: tuple[str, int, bool, str] | None = None,
        start_method: str = "spawn",
    ) -> None:
        self.preload = preload
        self.start_method = start_method
        self.jobs = int(jobs)
        self.backend = backend
        self.scheduler = scheduler
        self._executor: Any = None
        self._client: Any = None
        self._pending: dict[Future, tuple[Any, int]] = {}
        self._ahead: _Ahead | None = None
        self.restarts = 0

    @property
    def parallel(self) -> bool:
        return self.backend == "dask" or self.jobs > 1

    @property
    def parent_computes(self) -> bool:
        """With loky the parent is one of the ``jobs``: it runs tasks itself while its
        ``jobs - 1`` worker processes start and run theirs (its kernel is already loaded, so
        the first points start at once instead of after a worker's start-up). On Dask only
        the cluster computes and the client writes."""
        return self.backend == "loky"

    @property
    def workers(self) -> int:
        """Worker processes to start."""
        return max(1, self.jobs - 1) if self.parent_computes else self.jobs

    def __enter__(self) -> TaskPool:
        if self.parallel:
            self._start()
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self._stop(kill=exc_type is not None)

    def _start(self) -> None:
        if self.backend == "dask":
            try:
                from dask.distributed import Client
            except ImportError:
                raise RunError(
                    "the dask backend needs dask and distributed: pip install 'gearsweep[dask]'"
                ) from None
            if self.scheduler:
                self._client = Client(self.scheduler)
            else:
                self._client = Client(processes=True, n_workers=self.jobs, threads_per_worker=1)
            if self.preload is not None:
                # every worker loads the kernels once, before its first task; the parent
                # compiled them (warm_up), so workers on this host load numba's cache and
                # never compile side by side
                self._client.run(preload_kernels, *self.preload)
            self._executor = self._client.get_executor()
            return
        if self.start_method == "fork":
            try:
                self._executor = _fork_executor(self.workers)
            except (OSError, BrokenProcessPool) as exc:
                raise RunError(
                    f"could not fork {self.workers} worker process(es) ({exc}); "
                    "run.start_method: spawn starts fresh ones instead"
                ) from None
        else:
            self._executor = _loky_executor(self.workers)

    def _stop(self, kill: bool) -> None:
        if self._ahead is not None:
            # tasks still computing ahead are not wanted any more: their workers are stopped
            kill = self._ahead.stop() or kill
            self._ahead = None
        if self._client is not None:
            self._client.close()
            self._client = None
        elif self._executor is not None and kill:
            self._kill()
        elif isinstance(self._executor, ProcessPoolExecutor):
            # forked workers are this run's own (loky's reusable ones may serve the next run)
            self._executor.shutdown(wait=True)
        self._executor = None

    def _kill(self) -> None:
        """Stop the local workers at once. Loky's manager thread may trip over the futures it
        is failing while it kills (an internal race, harmless here: every result of those
        futures is discarded); its traceback would only alarm the user, so it is dropped."""
        self._pending.clear()
        if isinstance(self._executor, ProcessPoolExecutor):
            _kill_forked(self._executor)
            return
        previous = threading.excepthook

        def quiet(args) -> None:
            if args.thread is None or not args.thread.name.startswith("ExecutorManagerThread"):
                previous(args)

        threading.excepthook = quiet
        try:
            self._executor.shutdown(wait=True, kill_workers=True)
        finally:
            threading.excepthook = previous

    def _forked_worker_died(self) -> bool:
        """Whether a forked worker is dead. The executor notices a dead worker itself, unless
        the worker died while writing a result: then its manager thread waits for the rest
        of the message (see :func:`_kill_forked`) and the futures never fail."""
        if not isinstance(self._executor, ProcessPoolExecutor):
            return False
        return any(process.exitcode is not None for process in _forked_workers(self._executor))

    def _restart(self) -> None:
        self.restarts += 1
        if self.backend != "loky":
            return
        if self._ahead is None:
            self._kill()
            self._start()
            return
        with self._ahead.lock:  # the feeder waits while the workers are replaced
            self._ahead.pause()
            self._kill()
            self._start()
            self._ahead.executor = self._executor

    # -- running ahead ---------------------------------------------------------------------

    def prefetch(self, tasks: Iterable[Any], journal: Any = None) -> None:
        """Start ``tasks`` now on workers that would otherwise wait, while this process goes
        on with other work (smaller rounds it computes itself, its own analysis); a later
        :meth:`run` or :meth:`map` given one of them takes its result instead of computing
        it. Tasks need a ``task_id``; those in ``journal`` are left out. Only local workers
        run ahead (in-process and Dask pools ignore this); results are the same either way.

        At most one task per worker runs ahead at a time, so that a task handed over later
        waits behind at most one of them."""
        if not (self.parallel and self.backend == "loky" and self._executor is not None):
            return
        todo = [t for t in tasks if journal is None or t.task_id not in journal]
        if not todo:
            return
        if self._ahead is None:
            self._ahead = _Ahead(self._executor, self.workers)
        self._ahead.add(todo)

    @property
    def taken_ahead(self) -> int:
        """Tasks whose result (or running future) came from :meth:`prefetch`."""
        return 0 if self._ahead is None else self._ahead.taken

    @property
    def left_ahead(self) -> int:
        """Tasks given to :meth:`prefetch` that no run has asked for yet."""
        if self._ahead is None:
            return 0
        with self._ahead.lock:
            return len(self._ahead.queued) + len(self._ahead.running) + len(self._ahead.results)

    # -- running ---------------------------------------------------------------------------

    def run(self, tasks: Iterable[Any], on_result: OnResult) -> None:
        """Run ``tasks`` and every follow-up task that ``on_result(task, result)`` returns."""
        if self.parallel:
            self._run_parallel(list(tasks), on_result)
        else:
            self._run_inline(list(tasks), on_result)

    @staticmethod
    def _run_here(task: Any) -> Any:
        """Run a task in this process: its result, or its ``failed()`` result for a bug."""
        try:
            return task.run()
        except interrupt.Interrupted:
            raise
        except Exception as exc:  # noqa: BLE001 - a bug in a task: record, go on
            return task.failed(f"{type(exc).__name__}: {exc}")

    @classmethod
    def _run_inline(cls, tasks: list, on_result: OnResult) -> None:
        queue = deque(tasks)
        while queue:
            interrupt.check()
            task = queue.popleft()
            queue.extend(on_result(task, cls._run_here(task)) or ())

    def _run_parallel(self, tasks: list, on_result: OnResult) -> None:
        lost_errors = _lost_errors()
        pending = self._pending
        pending.clear()
        queue: deque = deque()
        # tasks handed to the workers at a time: enough to keep each busy between two polls,
        # few enough that the parent finds tasks left to run itself
        in_flight = self.workers + 1 if self.parent_computes else len(tasks) + 1
        # the last task queued is the parent's own: two continuation lines on two jobs run
        # side by side (one here, one on the worker), not one after the other on the worker
        keep = 1 if self.parent_computes else 0

        # tasks whose worker died, to run again: lost from a future, or refused by a pool that
        # broke since the last look
        lost: list[tuple[Any, int]] = []

        def submit(task: Any, attempt: int) -> None:
            try:
                pending[self._executor.submit(execute, task)] = (task, attempt)
            except lost_errors:  # never ran: the same attempt again
                lost.append((task, attempt - 1))

        def follow_ups(task: Any, result: Any) -> None:
            for follow in on_result(task, result) or ():
                if self.parent_computes:
                    queue.append(follow)
                else:
                    submit(follow, 1)

        ahead = self._ahead
        if ahead is not None:  # what ran ahead: its results, or its futures to wait for
            ready = []
            with ahead.lock:
                for task in tasks:
                    state, value = ahead.take(task)
                    if state == "done":
                        ready.append((task, value))
                    elif state == "running":
                        pending[value[0]] = (task, value[1])
                    else:
                        queue.append(task)
            for task, result in ready:
                follow_ups(task, result)
        else:
            queue.extend(tasks)

        try:
            while queue or pending or lost:
                interrupt.check()
                while len(queue) > keep and (not self.parent_computes or len(pending) < in_flight):
                    submit(queue.popleft(), 1)
                if ahead is not None:  # nothing runs ahead in front of tasks still to hand over
                    ahead.hold(len(queue) > keep)
                done = [f for f in pending if f.done()]
                if not done and not lost:
                    if self.parent_computes and queue:
                        task = queue.popleft()
                        follow_ups(task, self._run_here(task))
                        continue
                    done, _ = wait(list(pending), timeout=POLL_S, return_when=FIRST_COMPLETED)
                    if not done and self._forked_worker_died():
                        # died in the middle of writing a result: the executor cannot tell
                        self._recover([], pending, submit, on_result)
                        continue
                for fut in done:
                    task, attempt = pending.pop(fut)
                    try:
                        result = fut.result()
                    except lost_errors:
                        lost.append((task, attempt))
                        continue
                    except Exception as exc:  # noqa: BLE001 - a bug in a task: record, go on
                        result = task.failed(f"{type(exc).__name__}: {exc}")
                    follow_ups(task, result)
                if lost:
                    batch = lost[:]
                    lost.clear()
                    self._recover(batch, pending, submit, on_result)
        finally:
            if ahead is not None:
                ahead.hold(False)

    def _recover(self, lost: list, pending: dict, submit, on_result: OnResult) -> None:
        """A worker died: restart the pool and run again what it lost (and what was in
        flight beside it); a task lost too often is recorded as failed."""
        if self.backend == "loky":
            lost += list(pending.values())
            self._restart()
        for task, attempt in lost:
            if attempt < MAX_ATTEMPTS:
                submit(task, attempt + 1)
                continue
            message = f"worker process died {attempt} times while computing this task"
            for follow in on_result(task, task.failed(message)) or ():
                submit(follow, 1)

    def map(self, tasks: list, journal: Any = None, progress: Callable[[int], None] | None = None):
        """Results of independent ``tasks``, in their order. With a ``journal``, tasks found
        there (by ``task_id``) are not run again, and each new result is appended to it."""
        results: dict[int, Any] = {}
        todo = []
        for i, task in enumerate(tasks):
            if journal is not None and task.task_id in journal:
                results[i] = journal.get(task.task_id)
            else:
                todo.append(i)
        index = {id(tasks[i]): i for i in todo}

        def collect(task: Any, result: Any) -> None:
            i = index[id(task)]
            results[i] = result
            if journal is not None:
                journal.append(task.task_id, result)
            if progress is not None:
                progress(len(getattr(task, "values", ())) or 1)

        self.run([tasks[i] for i in todo], collect)
        return [results[i] for i in range(len(tasks))]
