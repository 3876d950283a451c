"""``run_study``: one study from its resolved form to a finished store.

Order of events: check the backend and the output folder (nothing written on failure), take
the output's lock (a second run into the same output is refused before it touches anything),
create the partial store or reopen it for ``--resume``, compile the kernel once in this
process (workers then load it from the cache), run the sweep lines and kept points, then the
stochastic part, and finish the store. SIGINT and SIGTERM stop the run at the next safe point
with the partial store consistent and resumable (exit 130 or 143); a store that cannot be
written (full disk) stops it with :class:`~gearsweep.store.StoreWriteError`.
"""

from __future__ import annotations

import shutil
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import gearsweep.runner.interrupt as interrupt
from gearsweep.config import Study, dump_study
from gearsweep.config.resources import HELD_ONLY, estimate_bytes
from gearsweep.models import get_model
from gearsweep.records import StochasticRecord
from gearsweep.runner.events import find_events
from gearsweep.runner.plan import (
    default_jobs,
    effective_jobs,
    estimated_seconds,
    kernel_calls_estimate,
    line_groups,
    point_groups,
    store_header,
    sweep_lines,
)
from gearsweep.runner.pool import RunError, TaskPool, prestart_workers, resolve_start_method
from gearsweep.runner.sweep import SweepDriver
from gearsweep.solvers.codegen import compile_lock
from gearsweep.solvers.point import (
    ensemble_available,
    kernel_tangents,
    short_run,
    short_run_lanes,
)
from gearsweep.solvers.status import is_failure
from gearsweep.store import (
    OutputBusy,
    OutputLock,
    StoreError,
    StoreWriteError,
    StoreWriter,
    finishing_path,
    journal_path,
    open_store,
    partial_path,
    tmp_path,
)


@dataclass
class RunReport:
    """What a finished (or interrupted) run tells the command line."""

    store: Path
    elapsed_s: float
    n_points: int
    n_failed: int
    interrupted: bool = False
    exit_code: int = 0
    resumed: bool = False
    already_complete: bool = False
    note: str = ""


def _check_backend(backend: str) -> None:
    if backend == "dask":
        try:
            import dask.distributed  # noqa: F401
        except ImportError:
            raise RunError(
                "--backend dask needs dask and distributed: pip install 'gearsweep[dask]'"
            ) from None


def _prepare_folder(out: Path) -> None:
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise RunError(f"--out {out}: {out.parent} is not a folder") from None
    except OSError as exc:
        raise RunError(f"--out {out}: cannot create {out.parent} ({exc.strerror})") from None
    if out.is_dir():
        raise RunError(f"--out {out}: is a folder; give the store's file name")


def _lock(out: Path) -> OutputLock:
    lock = OutputLock(out)
    try:
        lock.acquire()
    except OutputBusy as exc:
        raise RunError(str(exc)) from None
    except OSError as exc:
        raise RunError(f"--out {out}: cannot write in {out.parent} ({exc.strerror})") from None
    return lock


def _check_disk(study: Study, out: Path) -> None:
    # every term but those held in memory only (work buffers, replicate batches) is written
    need = sum(n for term, n in estimate_bytes(study).items() if term not in HELD_ONLY)
    free = shutil.disk_usage(out.parent).free
    if need > free:
        raise RunError(
            f"--out {out}: the store needs about {need / 2**30:.2f} GiB and {out.parent} has "
            f"{free / 2**30:.2f} GiB free"
        )


def _progress_of(partial: Path) -> str:
    try:
        with open_store(partial) as r:
            lines = r.lines()
            maps = r.maps()
        done = sum(int(line.done.sum()) for line in lines)
        total = sum(line.n for line in lines)
        done += sum(int(m.done.sum()) for m in maps)
        total += sum(int(m.done.size) for m in maps)
        return f" ({done} of {total} sweep points done)" if total else ""
    except StoreError:
        return ""


def _remove_partial(out: Path) -> None:
    for path in (partial_path(out), journal_path(out), tmp_path(out), finishing_path(out)):
        path.unlink(missing_ok=True)


def _complete_report(study: Study, out: Path) -> RunReport | None:
    """--resume on a finished store of the same study: nothing to do."""
    with open_store(out) as r:
        header = r.header()
    if header.config_yaml != dump_study(study):
        return None
    failed = count_failed(out)
    return RunReport(
        out,
        0.0,
        0,
        failed,
        already_complete=True,
        exit_code=1 if failed else 0,
        note=f"{out} is already complete; nothing to resume",
    )


def _open_writer(study: Study, out: Path, resume: bool, overwrite: bool, header: dict, groups):
    """(writer, resumed, note): reopen the partial store, or create a new one."""
    partial = partial_path(out)
    for stale in (tmp_path(out), finishing_path(out)):
        stale.unlink(missing_ok=True)
    if partial.exists():
        if resume:
            try:
                return StoreWriter.reopen(out, header["config_yaml"]), True, ""
            except StoreError as exc:
                raise RunError(str(exc)) from None
        if not overwrite:
            raise RunError(
                f"an interrupted run of this output is at {partial}{_progress_of(partial)}; "
                "continue it with --resume, or start again with --overwrite"
            )
        _remove_partial(out)
    elif out.exists() and not overwrite and not resume:
        raise RunError(f"{out} exists; pass --overwrite to replace it")
    note = "no interrupted run to resume; starting from the beginning" if resume else ""
    try:
        return StoreWriter.create(out, header, groups), False, note
    except StoreWriteError as exc:
        raise RunError(f"{exc}; nothing was written") from None


def wants_events(study: Study, lines) -> bool:
    """The study asks for bifurcation events and has a 1-parameter line of a model parameter
    (a solver count cannot be bisected)."""
    return (
        study.analysis.events.enabled
        and study.sweep is not None
        and not study.sweep.parameter.startswith("solver.")
        and any(line.rows is None for line in lines)
    )


def count_failed(store: Path) -> int:
    """Failed sweep points, kept points and Monte Carlo draws of a store (a diverged response,
    status RUNAWAY, is a result of a sweep or map point, not a failure)."""
    with open_store(store) as r:
        n = sum(int(line.failed.sum()) for line in r.lines())
        n += sum(int((m.done & is_failure(m.status)).sum()) for m in r.maps())
        n += sum(1 for p in r.points() if p.done and is_failure(p.status))
        sto = r.stochastic()
    if sto is not None and sto.monte_carlo is not None:
        n += sto.monte_carlo.n_failed
    return n


def warm_up(study: Study) -> float:
    """Compile (or load from the cache) the model's kernel in this process, before any
    worker starts, so that workers load the cache instead of each compiling. Seconds taken.

    Raises RunError (exit 2, nothing written) when the model's functions do not compile or
    fail on the study's own parameters: a plug-in model with a bug gets a message naming its
    file, not a traceback and not a store full of failed points.
    """
    from numba.core.errors import NumbaError

    t0 = time.perf_counter()
    model = get_model(study.model.name)
    params = study.model.params.as_dict()
    source = _model_file(model)
    k = study.analysis.lyapunov.exponents
    # spawned workers load the same kernels meanwhile: they wait for this compile
    n_tangent = kernel_tangents(study.analysis.lyapunov.method, k)
    with compile_lock(model, n_tangent, wants_ensemble(study)):
        try:
            short_run(
                model, params, _start_state(study, model, params), k, study.analysis.lyapunov.method
            )
        except NumbaError as exc:
            first = str(exc).strip().splitlines()
            detail = " ".join(line.strip() for line in first[:6] if line.strip())
            raise RunError(
                f"model {source}: its numba functions failed to compile ({type(exc).__name__}: "
                f"{detail[:600]}); see docs/models.md for the signatures the engine calls"
            ) from None
        except Exception as exc:
            raise RunError(
                f"model {source}: computing one period at the study's parameters raised "
                f"{type(exc).__name__}: {exc}"
            ) from None
        if wants_ensemble(study):
            try:
                short_run_lanes(model, params, _start_state(study, model, params), k)
            except Exception as exc:  # the one-point kernel works: the study runs without lanes
                first = str(exc).strip().splitlines()
                print(
                    f"warning: model {source}: the ensemble kernel does not compile "
                    f"({type(exc).__name__}: {first[0][:200] if first else ''}); its points run "
                    "one at a time (docs/models.md, the lane views)",
                    file=sys.stderr,
                )
    return time.perf_counter() - t0


def _start_state(study: Study, model, params: dict):
    init = study.solver.initial_state
    return model.default_initial_state(params) if init is None else init


def wants_ensemble(study: Study) -> bool:
    """Whether the study's independent points may run on the ensemble kernel: allowed by its
    settings, and enough of them for a block half full (the kernel is then compiled, or
    loaded, before the workers start)."""
    sv = study.solver
    lanes = get_model(study.model.name).lanes()
    return (
        sv.ensemble == "auto"
        and lanes > 1
        and sv.locate_switching
        and study.analysis.lyapunov.method == "variational"
        and kernel_calls_estimate(study, independent_only=True) >= max(2, lanes // 2)
    )


def measure_step_ns(study: Study) -> float | None:
    """The cost of one step of the study's scalar kernel on this machine at the study's own
    parameters, ns: the least of three timed runs of two periods (the kernel already loaded by
    :func:`warm_up`; None if it cannot be timed). For the cost model only (worker count,
    task size)."""
    model = get_model(study.model.name)
    params = study.model.params.as_dict()
    n = study.solver_for(params).steps_per_period
    best = float("inf")
    try:
        for _ in range(3):
            t0 = time.perf_counter()
            short_run(
                model,
                params,
                _start_state(study, model, params),
                study.analysis.lyapunov.exponents,
                study.analysis.lyapunov.method,
                steps=n,
                transient=1,
            )
            best = min(best, time.perf_counter() - t0)
    except Exception:  # noqa: BLE001 - only an estimate: the fixed cost model takes over
        return None
    return best / (2 * n) * 1e9


def _model_file(model) -> str:
    """The file a model's functions live in (for messages)."""
    import importlib

    try:
        return importlib.import_module(model.module).__file__ or model.module
    except ImportError:  # pragma: no cover - the model was loaded from it
        return model.module


def _bar(study: Study, total: int, initial: int, quiet: bool, desc: str = ""):
    if quiet or not sys.stderr.isatty():
        return None
    from tqdm import tqdm

    return tqdm(
        total=total or None, initial=initial, unit="pt", desc=desc or study.study, file=sys.stderr
    )


def run_study(
    study: Study,
    out: Path,
    *,
    jobs: int | None = None,
    backend: str | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    overwrite: bool = False,
    quiet: bool = False,
    command: str = "",
    auto_jobs: bool = True,
) -> RunReport:
    """Run a resolved study into the store ``out`` (see the module docstring).

    ``jobs`` is the most worker processes to use (default ``run.jobs``, else every core);
    with ``auto_jobs`` a study too small to pay for starting workers runs in-process.
    Raises RunError (bad output, busy output, missing backend: nothing written) and
    StoreWriteError (the store could not be written; the partial store stays resumable).
    """
    out = Path(out)
    jobs = jobs or study.run.jobs or default_jobs()
    backend = backend or study.run.backend
    scheduler = scheduler or study.run.scheduler
    _check_backend(backend)
    start = resolve_start_method(study.run.start_method)
    if (
        backend == "loky"
        and start == "spawn"
        and jobs > 1
        and (
            not auto_jobs
            or effective_jobs(jobs, study, kernel_calls_estimate(study), start=start) > 1
        )
    ):
        # fresh workers start while this process loads its kernels and plans (forked ones
        # start after it, as its copies, in TaskPool)
        prestart_workers(
            jobs,
            study.model.name,
            study.analysis.lyapunov.exponents,
            wants_ensemble(study),
            study.analysis.lyapunov.method,
        )
    warm_up(study)  # before anything is written: a model that does not compile is bad input
    _prepare_folder(out)
    lock = _lock(out)
    try:
        if resume and out.exists() and not partial_path(out).exists():
            report = _complete_report(study, out)
            if report is not None:
                return report
        _check_disk(study, out)
        return _run_locked(
            study,
            out,
            jobs,
            backend,
            scheduler,
            resume,
            overwrite,
            quiet,
            command,
            auto_jobs,
            start,
        )
    finally:
        lock.release()


def _run_locked(
    study, out, jobs, backend, scheduler, resume, overwrite, quiet, command, auto_jobs, start
) -> RunReport:
    model = get_model(study.model.name)
    lines = sweep_lines(study)
    n_calls = kernel_calls_estimate(study)
    step_ns = measure_step_ns(study)
    used = jobs
    if backend == "loky" and auto_jobs:
        used = effective_jobs(jobs, study, n_calls, step_ns, start=start)
    header = store_header(study, model, command, jobs, backend)
    groups = line_groups(study, model, lines) + point_groups(study, model)
    writer, resumed, note = _open_writer(study, out, resume, overwrite, header, groups)
    t0 = time.perf_counter()
    n_points = sum(line.n for line in lines) + len(study.points or ())
    bar = None
    try:
        with interrupt.catch_signals():
            try:
                k = study.analysis.lyapunov.exponents
                ok = wants_ensemble(study) and ensemble_available(model, k)
                lanes = model.lanes() if ok else 1
                point_s = estimated_seconds(study, 1, step_ns)
                sweep = SweepDriver(study, lines, writer, used, point_s=point_s, lanes=lanes)
                bar = _bar(study, n_points, sweep.points_done(), quiet)
                sweep.progress = bar.update if bar is not None else None
                stochastic: StochasticRecord | None = None
                events = None
                preload = (
                    study.model.name,
                    study.analysis.lyapunov.exponents,
                    wants_ensemble(study),
                    study.analysis.lyapunov.method,
                )
                with TaskPool(used, backend, scheduler, preload, start) as pool:
                    pool.run(sweep.first_tasks(), sweep.on_result)
                    if wants_events(study, lines):
                        if bar is not None:
                            bar.close()
                            bar = _bar(study, 0, 0, quiet, f"{study.study} events")
                        events = find_events(
                            study, lines, writer, pool, bar.update if bar is not None else None
                        )
                        n_points += sum(e.evaluations for e in events.events)
                    if study.stochastic is not None:
                        if bar is not None:
                            bar.close()
                            bar = _bar(study, 0, 0, quiet, f"{study.study} stochastic")
                        # imported here: scipy.stats and scipy.optimize take half a second
                        from gearsweep.runner.stochastic import StochasticDriver

                        driver = StochasticDriver(
                            pool, study, writer.journal, bar.update if bar is not None else None
                        )
                        stochastic = driver.run()
                        n_points += stochastic.kernel_calls
                interrupt.check()
            except interrupt.Interrupted as exc:
                writer.checkpoint_elapsed()
                writer.close()
                return RunReport(
                    partial_path(out),
                    time.perf_counter() - t0,
                    n_points,
                    0,
                    interrupted=True,
                    exit_code=exc.exit_code,
                    resumed=resumed,
                )
            workers = start if backend == "loky" and used > 1 else ""
            path = writer.finish(
                {"jobs": jobs, "jobs_used": used, "backend": backend, "start_method": workers},
                stochastic,
                events,
            )
    except BaseException:
        writer.close()
        raise
    finally:
        if bar is not None:
            bar.close()
    failed = count_failed(path)
    return RunReport(
        path,
        time.perf_counter() - t0,
        n_points,
        failed,
        exit_code=1 if failed else 0,
        resumed=resumed,
        note=note,
    )
