"""Plan -> joblib batches -> results -> store (DESIGN.md, "Data flow").

Workers compute and return arrays; only the parent writes the store. Independent sweep points
are batched into chunks; a continuation line (forward/backward) runs as a chain of segments,
each submitted when the previous one returns, because every point starts from the final state
of the previous one (seed 002); different lines run in parallel. No point depends on which
worker computed it, so the numbers do not depend on the number of jobs or the backend.
"""

from __future__ import annotations

import math
import os
import sys
import time
import traceback
from concurrent.futures import FIRST_COMPLETED, Future, wait
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from gearsweep.analysis.classify import classify
from gearsweep.config import dump_study, sweep_values
from gearsweep.models import Model, get_model
from gearsweep.solvers import status as st
from gearsweep.solvers.point import integrate

#: largest number of samples kept per time history of ``points``
HISTORY_SAMPLES = 50_000


class RunError(Exception):
    """A run that cannot start (bad output path, missing backend); exit code 2."""


@dataclass
class RunReport:
    """What a finished (or interrupted) run tells the command line."""

    store: Path
    elapsed_s: float
    n_points: int
    n_failed: int
    interrupted: bool = False
    lines: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)
    stochastic: dict | None = None


# ---------------------------------------------------------------------------------------
# One point


def point_params(study: dict, parameter: str | None, value: Any) -> tuple[dict, dict]:
    """(model params, solver settings) of one point: the study's, with ``parameter`` set."""
    params = dict(study["model"]["params"])
    solver = dict(study["solver"])
    if parameter is not None:
        if parameter.startswith("solver."):
            solver[parameter.split(".", 1)[1]] = int(value)
        else:
            params[parameter] = float(value)
    return params, solver


def compute_point(
    model: Model,
    study: dict,
    params: dict,
    solver: dict,
    y0: np.ndarray | None,
    history: bool = False,
) -> dict:
    """Integrate and classify one point; never raises for a numerical failure.

    Returns a dict of arrays and scalars: status, message, lyapunov (k,), poincare
    (n_samples, n_obs), rms (n_obs,), final_state (dim,), n_events, motion, period,
    compute_s, and with ``history`` also t (T,) and state (T, dim).
    """
    analysis = study["analysis"]
    k = int(analysis["lyapunov"]["exponents"])
    obs_index = [model.observables.index(o) for o in analysis["poincare"]["observables"]]
    t0 = time.perf_counter()
    try:
        if y0 is None:
            init = solver.get("initial_state")
            y0 = (
                np.asarray(init, float) if init is not None else model.default_initial_state(params)
            )
        n_steps = int(solver["steps_per_period"])
        stride = 0
        if history:
            stride = max(1, math.ceil(int(solver["periods"]) * n_steps / HISTORY_SAMPLES))
        T = model.period(params)
        res = integrate(
            model,
            model.pack(params),
            T,
            model.periodic_excitation(params),
            y0,
            steps_per_period=n_steps,
            transient_periods=int(solver["transient_periods"]),
            periods=int(solver["periods"]),
            exponents=k,
            observables=obs_index,
            max_poincare=int(analysis["poincare"]["max_points"]),
            rms=bool(analysis["rms"]),
            locate=bool(solver["locate_switching"]),
            max_switches=int(solver["max_switches_per_step"]),
            history_stride=stride,
        )
        cl = analysis["classify"]
        lle = float(res.lyapunov[0]) if k > 0 else float("nan")
        motion, period = classify(
            res.status,
            lle,
            res.poincare,
            cl["period_tolerance"],
            cl["max_period"],
            cl["lle_zero_tolerance"],
        )
        out = {
            "status": res.status,
            "message": "" if res.status == st.OK else res.message,
            "lyapunov": res.lyapunov,
            "poincare": res.poincare,
            "rms": res.rms,
            "final_state": res.final_state,
            "n_events": res.n_events,
            "motion": motion,
            "period": period,
        }
        if history:
            h = T / n_steps
            n = res.history.shape[0]
            out["t"] = int(solver["transient_periods"]) * T + (np.arange(n) + 1) * stride * h
            out["state"] = res.history
    except Exception as exc:  # a bug or a bad value: record it, keep the study going
        last = traceback.format_exception_only(type(exc), exc)[-1].strip()
        out = {
            "status": st.EXCEPTION,
            "message": last,
            "lyapunov": np.full(k, np.nan),
            "poincare": np.empty((0, len(obs_index))),
            "rms": np.full(len(obs_index), np.nan),
            "final_state": np.full(model.dim, np.nan),
            "n_events": 0,
            "motion": 0,
            "period": 0,
        }
    out["compute_s"] = time.perf_counter() - t0
    return out


# ---------------------------------------------------------------------------------------
# Tasks (run in workers: top-level functions, picklable arguments)


def run_chunk(study: dict, direction: str, indices: list[int], values: list[float]) -> list:
    """Independent points: each from the study's initial state."""
    model = get_model(study["model"]["name"])
    parameter = study["sweep"]["parameter"]
    out = []
    for i, v in zip(indices, values, strict=True):
        params, solver = point_params(study, parameter, v)
        out.append((direction, i, compute_point(model, study, params, solver, None)))
    return out


def run_line(
    study: dict,
    direction: str,
    indices: list[int],
    values: list[float],
    y_start: list[float] | None,
) -> list:
    """A continuation line: each point starts from the previous point's final state.

    After a failed point the line restarts from the study's initial state.
    """
    model = get_model(study["model"]["name"])
    parameter = study["sweep"]["parameter"]
    y0 = None if y_start is None else np.asarray(y_start, float)
    out = []
    for i, v in zip(indices, values, strict=True):
        params, solver = point_params(study, parameter, v)
        res = compute_point(model, study, params, solver, y0)
        out.append((direction, i, res))
        y0 = res["final_state"] if res["status"] == st.OK else None
    return out


def run_history(study: dict, i: int, overrides: dict) -> tuple[int, dict, dict]:
    """One entry of ``points``: a single parameter set with its time history kept."""
    model = get_model(study["model"]["name"])
    params, solver = point_params(study, None, None)
    params.update({k: float(v) for k, v in overrides.items()})
    return i, params, compute_point(model, study, params, solver, None, history=True)


def run_values(study: dict, parameter: str, values: list[float]) -> dict[str, np.ndarray]:
    """Independent points at ``values`` of ``parameter`` (stochastic studies): LLE, motion,
    period and status arrays in the order of ``values``."""
    model = get_model(study["model"]["name"])
    out = {
        k: np.empty(len(values), dt)
        for k, dt in (
            ("lle", float),
            ("motion", np.int8),
            ("period", np.int32),
            ("status", np.int32),
        )
    }
    for i, v in enumerate(values):
        params, solver = point_params(study, parameter, v)
        res = compute_point(model, study, params, solver, None)
        out["lle"][i] = res["lyapunov"][0] if res["status"] == st.OK else np.nan
        out["motion"][i], out["period"][i] = res["motion"], res["period"]
        out["status"][i] = res["status"]
    return out


def critical_sigma_task(
    study: dict,
    parameter: str,
    kind: str,
    mean: float,
    u_extremes: list[float],
    sigma_max: float,
    lower: float | None,
    threshold: float,
) -> tuple[float, int]:
    """Monte Carlo critical σ of one mean (common random numbers, extreme draws) and the
    number of kernel calls it took; see
    :func:`gearsweep.analysis.stochastic.critical_sigma_common_draws`."""
    from gearsweep.analysis.stochastic import critical_sigma_common_draws

    calls = [0]

    def is_chaotic(values: np.ndarray) -> np.ndarray:
        calls[0] += len(values)
        r = run_values(study, parameter, [float(v) for v in values])
        return np.nan_to_num(r["lle"], nan=-np.inf) > threshold

    if not sigma_max > 0:  # also NaN: no chaotic map point to bracket with
        return float("nan"), 0
    sigma = critical_sigma_common_draws(
        is_chaotic, np.asarray(u_extremes), kind, mean, sigma_max, lower
    )
    return sigma, calls[0]


# ---------------------------------------------------------------------------------------
# Plan


def sweep_lines(study: dict) -> dict[str, np.ndarray]:
    """{direction: values in sweep order}; a study without sweep has none."""
    sweep = study.get("sweep")
    if not sweep:
        return {}
    values = sweep_values(sweep)
    direction = sweep["direction"]
    if direction == "independent":
        return {"independent": values}
    up = np.sort(values)
    lines = {}
    if direction in ("forward", "both"):
        lines["forward"] = up
    if direction in ("backward", "both"):
        lines["backward"] = up[::-1].copy()
    return lines


def default_jobs() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


#: rough cost of one RK4 step with one tangent vector (ns), for deciding on workers only
STEP_COST_NS = 40.0
#: rough cost of starting one worker process (import numba, load the cached kernel), s
WORKER_START_S = 1.0


def estimated_seconds(study: dict, n_points: int) -> float:
    """Rough single-core compute time of a study (used only to choose the worker count)."""
    sv = study["solver"]
    steps = (sv["transient_periods"] + sv["periods"]) * sv["steps_per_period"]
    k = int(study["analysis"]["lyapunov"]["exponents"])
    return n_points * steps * STEP_COST_NS * (1 + 0.25 * k) * 1e-9


def effective_jobs(jobs: int, study: dict, n_points: int, n_tasks: int) -> int:
    """Workers actually started: at most ``jobs``, no more than there are tasks, and none
    (in-process) when the whole study costs less than starting them. The numbers do not
    depend on this choice."""
    if jobs <= 1 or n_tasks <= 1:
        return 1
    if estimated_seconds(study, n_points) < 2.0 * WORKER_START_S * jobs:
        return 1
    return min(jobs, n_tasks)


#: points per task of a continuation line (the next segment starts from this one's end)
LINE_SEGMENT = 16
#: most points per task of an independent sweep
MAX_CHUNK = 64


@dataclass
class _Line:
    """Scheduling state of one continuation line."""

    direction: str
    values: np.ndarray
    next_index: int


def _first_tasks(
    study: dict,
    lines: dict[str, np.ndarray],
    done: dict[str, np.ndarray],
    jobs: int,
    batch_size: int | None,
    writer,
) -> list[tuple]:
    """Tasks that can start at once: every independent chunk, the first segment of each
    continuation line (from the last point done when resuming), every kept point."""
    tasks: list[tuple] = []
    for direction, values in lines.items():
        todo = [i for i in range(len(values)) if not done[direction][i]]
        if not todo:
            continue
        if direction == "independent":
            size = batch_size or min(MAX_CHUNK, max(1, math.ceil(len(todo) / (8 * jobs))))
            for c in range(0, len(todo), size):
                idx = todo[c : c + size]
                tasks.append((run_chunk, (study, direction, idx, [float(values[i]) for i in idx])))
        else:
            first = todo[0]
            y_start = None
            if first > 0:
                y_prev = writer.final_state(direction, first - 1)
                y_start = y_prev if np.all(np.isfinite(y_prev)) else None
            line = _Line(direction, values, first)
            tasks.append(_next_segment(study, line, y_start, batch_size))
    for i, overrides in enumerate(study.get("points") or []):
        tasks.append((run_history, (study, i, overrides)))
    return tasks


def _next_segment(study: dict, line: _Line, y_start, batch_size: int | None) -> tuple:
    size = batch_size or LINE_SEGMENT
    idx = list(range(line.next_index, min(line.next_index + size, len(line.values))))
    line.next_index = idx[-1] + 1
    y = None if y_start is None else np.asarray(y_start, float).tolist()
    return (run_line, (study, line.direction, idx, [float(line.values[i]) for i in idx], y), line)


def warm_up(study: dict) -> float:
    """Compile (or load from cache) the model's kernel in the parent before workers start,
    so that workers load the cache instead of compiling it each. Returns seconds taken."""
    t0 = time.perf_counter()
    model = get_model(study["model"]["name"])
    tiny = dict(study)
    tiny["solver"] = dict(study["solver"], steps_per_period=8, transient_periods=0, periods=1)
    compute_point(model, tiny, dict(study["model"]["params"]), tiny["solver"], None)
    return time.perf_counter() - t0


class _InProcess:
    """Executor stand-in for ``jobs = 1``: runs each task when it is submitted."""

    def submit(self, fn, *args):
        fut: Future = Future()
        try:
            fut.set_result(fn(*args))
        except BaseException as exc:  # noqa: BLE001 - handed to the caller like a pool would
            fut.set_exception(exc)
        return fut

    def shutdown(self, wait: bool = True, cancel_futures: bool = False) -> None:
        pass


@contextmanager
def _executor(jobs: int, backend: str, scheduler: str | None):
    """A concurrent.futures-style executor: joblib's loky pool, a Dask client, or in-process."""
    if backend == "dask":
        try:
            from dask.distributed import Client
        except ImportError:
            raise RunError(
                "the dask backend needs dask and distributed: pip install 'gearsweep[dask]'"
            ) from None
        client = (
            Client(scheduler)
            if scheduler
            else Client(processes=True, n_workers=jobs, threads_per_worker=1)
        )
        try:
            yield client.get_executor()
        finally:
            client.close()
        return
    if jobs == 1:
        yield _InProcess()
        return
    from joblib.externals.loky import get_reusable_executor

    ex = get_reusable_executor(max_workers=jobs, timeout=60)
    try:
        yield ex
    except BaseException:
        ex.shutdown(wait=False, kill_workers=True)
        raise


def _results(
    study: dict,
    first: list[tuple],
    jobs: int,
    backend: str,
    scheduler: str | None,
    batch_size: int | None,
):
    """Yield task results as they complete; continuation lines are submitted segment by
    segment, each from the final state of the previous one."""
    with _executor(jobs, backend, scheduler) as ex:
        running = {}
        for task in first:
            fn, args = task[0], task[1]
            running[ex.submit(fn, *args)] = task[2] if len(task) > 2 else None
        while running:
            finished, _ = wait(list(running), return_when=FIRST_COMPLETED)
            for fut in finished:
                line = running.pop(fut)
                result = fut.result()
                if line is not None and line.next_index < len(line.values):
                    last = result[-1][2]
                    y = last["final_state"] if last["status"] == st.OK else None
                    task = _next_segment(study, line, y, batch_size)
                    running[ex.submit(task[0], *task[1])] = line
                yield result


def run_study(
    study: dict,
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
    """Run a resolved study into the store ``out`` (see SPEC.md).

    ``jobs`` is the most worker processes to use; with ``auto_jobs`` a study too small to
    pay for starting workers runs in-process (:func:`effective_jobs`).
    """
    from gearsweep.store import StoreWriter, partial_path

    out = Path(out)
    if out.exists() and not overwrite:
        raise RunError(f"{out} exists; pass --overwrite to replace it")
    if resume and not partial_path(out).exists():
        raise RunError(f"--resume: no interrupted run at {partial_path(out)}")
    run_cfg = study["run"]
    jobs = jobs or run_cfg.get("jobs") or default_jobs()
    backend = backend or run_cfg.get("backend") or "loky"
    scheduler = scheduler or run_cfg.get("scheduler")
    model = get_model(study["model"]["name"])
    lines = sweep_lines(study)
    parameter = study["sweep"]["parameter"] if lines else None
    obs = study["analysis"]["poincare"]["observables"]
    sweep_meta = None
    if lines:
        if parameter.startswith("solver."):
            label, unit = parameter.split(".", 1)[1].replace("_", " "), "-"
        else:
            par = model.parameter(parameter)
            label = par.symbol or parameter
            unit = par.unit
        sweep_meta = {
            "parameter": parameter,
            "parameter_label": label,
            "parameter_unit": unit,
            "observables": obs,
            "observable_labels": [model.observable_labels[model.observables.index(o)] for o in obs],
            "observable_units": [model.observable_units[model.observables.index(o)] for o in obs],
            "state_names": model.state_names,
            "lines": lines,
        }
    sizes = {
        "max_points": int(study["analysis"]["poincare"]["max_points"]),
        "exponents": int(study["analysis"]["lyapunov"]["exponents"]),
        "dim": model.dim,
    }
    extra = {
        "derived_params": model.derived(study["model"]["params"]),
        "jobs": int(jobs),
        "backend": backend,
    }
    writer = StoreWriter(
        out,
        dump_study(study),
        study["study"],
        model.name,
        sweep_meta,
        sizes,
        command,
        extra,
        resume=resume,
    )
    t0 = time.perf_counter()
    n_points = sum(len(v) for v in lines.values()) + len(study.get("points") or [])
    done = {d: writer.done_mask(d) for d in lines}
    n_failed = 0
    interrupted = False
    bar = None
    stochastic_summary = None
    try:
        first = _first_tasks(study, lines, done, jobs, run_cfg.get("batch_size"), writer)
        jobs_stochastic = jobs
        if backend == "loky" and auto_jobs:
            todo = n_points - int(sum(m.sum() for m in done.values()))
            jobs = effective_jobs(jobs, study, todo, len(first))
        writer.f.attrs["jobs_used"] = int(jobs)
        warm_up(study)
        if not quiet and sys.stderr.isatty():
            from tqdm import tqdm

            bar = tqdm(
                total=n_points,
                initial=int(sum(m.sum() for m in done.values())),
                unit="pt",
                desc=study["study"],
                file=sys.stderr,
            )
        for result in _results(study, first, jobs, backend, scheduler, run_cfg.get("batch_size")):
            if isinstance(result, tuple):  # run_history
                i, params, res = result
                writer.write_history(
                    i,
                    params,
                    res.pop("t", np.empty(0)),
                    res.pop("state", np.empty((0, model.dim))),
                    res,
                )
                n_failed += res["status"] != st.OK
                count = 1
            else:
                for direction, i, res in result:
                    writer.write_point(direction, i, res)
                count = len(result)
            writer.flush()
            if bar is not None:
                bar.update(count)
        if study.get("stochastic"):
            if bar is not None:
                bar.close()
                from tqdm import tqdm

                bar = tqdm(unit="pt", desc=f"{study['study']} stochastic", file=sys.stderr)
            from gearsweep.runner_stochastic import run_stochastic

            with _executor(jobs_stochastic, backend, scheduler) as ex:
                result = run_stochastic(ex, study, bar.update if bar is not None else None)
            writer.write_stochastic(study["stochastic"], model, result)
            stochastic_summary = result
    except KeyboardInterrupt:
        interrupted = True
    finally:
        if bar is not None:
            bar.close()
    elapsed = time.perf_counter() - t0
    if interrupted:
        writer.close(elapsed)
        return RunReport(partial_path(out), elapsed, n_points, 0, interrupted=True)
    summary_lines = {}
    for direction in lines:
        d = writer.f["sweep"][direction]
        summary_lines[direction] = {
            k: d[k][()] for k in ("values", "motion", "period", "status", "lyapunov")
        }
        n_failed += int(np.sum(summary_lines[direction]["status"] != 0))
    path = writer.finish(elapsed)
    if stochastic_summary is not None:
        n_points += int(stochastic_summary["kernel_calls"])
    return RunReport(
        path, elapsed, n_points, n_failed, lines=summary_lines, stochastic=stochastic_summary
    )
