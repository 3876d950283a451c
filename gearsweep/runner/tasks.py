"""Worker-side tasks: one parameter point, and the task types a run is made of.

Tasks are frozen dataclasses that carry the resolved study and the values to compute (never
functions: kernels pickle by reference and are loaded in each worker). ``run()`` is called in
a worker process (or in-process) through :func:`execute` and returns a typed result; it never
raises for a numerical failure, which becomes a status in the point's record. ``failed()``
gives the result to record when the task could not be run at all (its worker died each try).
Tasks whose results go to the stochastic journal have a ``task_id`` derived from their
content, so that a resumed run finds them again.
"""

from __future__ import annotations

import hashlib
import math
import time
import traceback
from dataclasses import dataclass, fields

import numpy as np

import gearsweep.runner.interrupt as interrupt
from gearsweep.analysis.classify import classify, is_chaotic
from gearsweep.analysis.signals import ZERO_ONE_SAMPLES, spectral_summary, zero_one_k
from gearsweep.config import Params, Solver, Study
from gearsweep.models import Model, get_model
from gearsweep.records import HistoryRecord, PointRecord
from gearsweep.solvers import status as st
from gearsweep.solvers.point import ensemble_available, integrate, integrate_ensemble

#: most samples kept per time history of a ``points:`` entry
HISTORY_SAMPLES = 50_000


def history_stride(solver: Solver) -> int:
    """Integration steps between two kept samples of a time history: the smallest divisor of
    ``steps_per_period`` that keeps the history within :data:`HISTORY_SAMPLES` (a whole
    number of samples per period: the Poincaré instants are samples, and a spectrum over
    whole periods puts the forcing harmonics on bins)."""
    n = solver.steps_per_period
    least = max(1, math.ceil(solver.periods * n / HISTORY_SAMPLES))
    return next((d for d in range(least, n + 1) if n % d == 0), least)


def history_length(solver: Solver) -> int:
    """Samples a kept time history holds."""
    return (solver.periods * solver.steps_per_period) // history_stride(solver)


def _failed_record(model: Model, study: Study, status: int, message: str) -> PointRecord:
    k = study.analysis.lyapunov.exponents
    n_obs = len(study.analysis.poincare.observables)
    return PointRecord(
        status=status,
        status_message=message,
        lyapunov=np.full(k, np.nan),
        poincare=np.empty((0, n_obs)),
        rms=np.full(n_obs, np.nan),
        final_state=np.full(model.dim, np.nan),
        n_events=0,
        motion=0,
        period=0,
        forcing_period=float("nan"),
        steps_per_period=0,
    )


@dataclass
class _PointJob:
    """One point made ready for a kernel: its inputs and the options of the integration."""

    params: dict
    solver: Solver
    y0: np.ndarray
    period: float
    periodic: bool
    p: np.ndarray
    stride: int
    n_hist: int | None
    keep: int
    wanted: int
    history: bool
    spectra: bool
    #: the kernel's numbers only (LLE, motion, period, status): no RMS, no switching range,
    #: no 0–1 test
    lean: bool = False

    def options(self, study: Study, obs_index: list[int]) -> dict:
        """Keyword arguments of :func:`~gearsweep.solvers.point.integrate` but the history."""
        analysis = study.analysis
        sv = self.solver
        return dict(
            steps_per_period=sv.steps_per_period,
            transient_periods=sv.transient_periods,
            periods=sv.periods,
            exponents=analysis.lyapunov.exponents,
            observables=obs_index,
            max_poincare=self.wanted,
            rms=analysis.rms and not self.lean,
            switch_range=not self.lean,
            max_switches=sv.max_switches_per_step,
        )

    def lockstep_key(self, study: Study) -> tuple | None:
        """Points with the same key may share an ensemble block; None: this one may not
        (a time history, the two-trajectory method, unlocated switching, ``ensemble: off``)."""
        sv = self.solver
        if (
            self.history
            or self.spectra
            or sv.ensemble == "off"
            or not sv.locate_switching
            or study.analysis.lyapunov.method != "variational"
        ):
            return None
        return (
            sv.steps_per_period,
            sv.transient_periods,
            sv.periods,
            sv.max_switches_per_step,
            self.periodic,
            self.wanted,
            len(self.p),
        )


def _prepare(
    model: Model,
    study: Study,
    params: dict,
    solver: Solver,
    y0: np.ndarray | None,
    history: bool,
    spectra: bool,
    lean: bool = False,
) -> _PointJob:
    analysis = study.analysis
    if y0 is None:
        init = solver.initial_state
        y0 = np.asarray(init, float) if init is not None else model.default_initial_state(params)
    spec = analysis.spectrum
    n_steps = solver.steps_per_period
    if history:
        stride, n_hist = history_stride(solver), None
    elif spectra:
        stride, n_hist = 1, spec.periods * n_steps
    else:
        stride, n_hist = 0, None
    keep = analysis.poincare.max_points
    zero_one = analysis.zero_one and not lean
    wanted = max(keep, min(solver.periods, ZERO_ONE_SAMPLES)) if zero_one else keep
    return _PointJob(
        params,
        solver,
        np.asarray(y0, float),
        float(model.period(params)),
        bool(model.periodic_excitation(params)),
        model.pack(params),
        stride,
        n_hist,
        keep,
        wanted,
        history,
        spectra,
        lean,
    )


def _finish(model: Model, study: Study, job: _PointJob, res) -> tuple:
    """(record, t, state) of a point from its kernel result (a PointResult)."""
    analysis = study.analysis
    spec = analysis.spectrum
    solver = job.solver
    keep = job.keep
    poincare = res.poincare[-keep:] if res.poincare.shape[0] > keep else res.poincare
    cl = analysis.classify
    lle = float(res.lyapunov[0]) if res.lyapunov.size else float("nan")
    motion, found = classify(
        res.status, lle, poincare, cl.period_tolerance, cl.max_period, cl.lle_zero_tolerance
    )
    record = PointRecord(
        status=res.status,
        status_message="" if res.status == st.OK else res.message,
        lyapunov=res.lyapunov,
        poincare=poincare,
        rms=res.rms,
        final_state=res.final_state,
        n_events=res.n_events,
        motion=motion,
        period=found,
        forcing_period=job.period,
        steps_per_period=solver.steps_per_period,
        switch_range=res.switch_range,
    )
    if res.status == st.OK:
        if analysis.zero_one and not job.lean:
            record.zero_one = zero_one_k(res.poincare)
        if (job.history or job.spectra) and res.history is not None:
            spec_index = [model.dim + model.observables.index(o) for o in spec.observables]
            summary = spectral_summary(
                res.history[:, spec_index],
                solver.steps_per_period // job.stride,
                spec.periods,
                spec.window,
                spec.max_harmonic,
                spec.peaks,
            )
            record.spectrum = summary.spectrum
            record.peak_to_peak = summary.peak_to_peak
            record.dominant_order = summary.dominant_order
            record.dominant_amplitude = summary.dominant_amplitude
    t = state = None
    if job.history:
        h = job.period / solver.steps_per_period
        n = res.history.shape[0]
        t = solver.transient_periods * job.period + (np.arange(n) + 1) * job.stride * h
        state = res.history
    return record, t, state


def _exception_record(model: Model, study: Study, exc: Exception, history: bool) -> tuple:
    last = traceback.format_exception_only(type(exc), exc)[-1].strip()
    record = _failed_record(model, study, st.EXCEPTION, last)
    width = model.dim + len(model.observables)
    t, state = (np.empty(0), np.empty((0, width))) if history else (None, None)
    return record, t, state


def compute_point(
    model: Model,
    study: Study,
    params: dict,
    solver: Solver,
    y0: np.ndarray | None,
    history: bool = False,
    spectra: bool = False,
    lean: bool = False,
) -> tuple[PointRecord, np.ndarray | None, np.ndarray | None]:
    """Integrate and classify one point, with the analyses the study asks for (spectra, the
    0–1 test); never raises for a numerical failure.

    Parameters
    ----------
    params : the model parameters (plain dict, defaults filled)
    solver : the solver settings of this point
    y0 : (dim,) start state, or None for ``solver.initial_state`` / the model's default
    history : also return the time history (t (T,), state (T, dim + n_observables): the
        state components, then every observable of the model); its spectra are computed
    spectra : compute the ``analysis.spectrum`` spectra of this point (a sweep point with
        ``spectrum.sweep``) from the first analysed periods, every step
    lean : the kernel's LLE, motion, period and status only (no RMS, no switching range, no
        0–1 test: what a stochastic study's draws need); those numbers are the same either way

    Returns
    -------
    (record, t, state); t and state are None without ``history``
    """
    analysis = study.analysis
    obs_index = [model.observables.index(o) for o in analysis.poincare.observables]
    t0 = time.perf_counter()
    try:
        job = _prepare(model, study, params, solver, y0, history, spectra, lean)
        res = integrate(
            model,
            job.p,
            job.period,
            job.periodic,
            job.y0,
            locate=solver.locate_switching,
            history_stride=job.stride,
            method=analysis.lyapunov.method,
            separation=analysis.lyapunov.separation,
            history_samples=job.n_hist,
            history_observables=history or spectra,
            **job.options(study, obs_index),
        )
        record, t, state = _finish(model, study, job, res)
    except Exception as exc:  # a bug or a bad value: record it, keep the study going
        record, t, state = _exception_record(model, study, exc, history)
    record.compute_s = time.perf_counter() - t0
    return record, t, state


def compute_points(
    model: Model,
    study: Study,
    settings: list[tuple[dict, Solver]],
    spectra: bool = False,
    lean: bool = False,
) -> list[PointRecord]:
    """Records of independent points (each from its solver's initial state): the ensemble
    kernel for the points that may share a block (``solver.ensemble: auto``), lanes at a time,
    :func:`compute_point` for the rest. The records are those of :func:`compute_point` on each
    point, to the last bit; ``compute_s`` of a point in a block is the block's time shared.

    ``settings`` : (params, solver) per point, in order; ``lean`` as in :func:`compute_point`.
    Checks for an interrupt between blocks."""
    records: list[PointRecord | None] = [None] * len(settings)
    lanes_ok = model.lanes() > 1 and ensemble_available(model, study.analysis.lyapunov.exponents)
    groups: dict[tuple, list[tuple[int, _PointJob]]] = {}
    alone: list[int] = []
    for i, (params, solver) in enumerate(settings):
        try:
            job = _prepare(model, study, params, solver, None, False, spectra, lean)
        except Exception:  # compute_point records the failure with its message
            alone.append(i)
            continue
        key = job.lockstep_key(study) if lanes_ok else None
        if key is None:
            alone.append(i)
        else:
            groups.setdefault(key, []).append((i, job))
    lanes = model.lanes()
    obs_index = [model.observables.index(o) for o in study.analysis.poincare.observables]
    for members in groups.values():
        # a block less than half full costs more than its points one at a time (the idle
        # lanes are computed too; benchmarks/README.md)
        blocks = [members[c : c + lanes] for c in range(0, len(members), lanes)]
        for block in blocks:
            if len(block) < max(2, lanes // 2):
                alone.extend(i for i, _ in block)
                continue
            interrupt.check()
            t0 = time.perf_counter()
            jobs = [job for _, job in block]
            try:
                results = integrate_ensemble(
                    model,
                    [job.p for job in jobs],
                    [job.period for job in jobs],
                    jobs[0].periodic,
                    [job.y0 for job in jobs],
                    **jobs[0].options(study, obs_index),
                )
            except Exception:  # each point again alone, which records its own failure
                alone.extend(i for i, _ in block)
                continue
            share = (time.perf_counter() - t0) / len(block)
            for (i, job), res in zip(block, results, strict=True):
                try:
                    record = _finish(model, study, job, res)[0]
                except Exception as exc:
                    record = _exception_record(model, study, exc, False)[0]
                record.compute_s = share
                records[i] = record
    for i in sorted(alone):
        interrupt.check()
        params, solver = settings[i]
        records[i] = compute_point(model, study, params, solver, None, spectra=spectra, lean=lean)[
            0
        ]
    return records  # type: ignore[return-value]


def execute(task):
    """Run one task (the function that worker processes call)."""
    return task.run()


# ------------------------------------------------------------------------------ sweep tasks


@dataclass
class SegmentResult:
    """Records of points of one row group (a sweep line or a map), flat row indices."""

    group: str
    indices: tuple[int, ...]
    records: list[PointRecord]

    def last_state(self) -> np.ndarray | None:
        """Final state of the last point, None if it failed (a continuation then restarts
        from the study's initial state)."""
        last = self.records[-1]
        return last.final_state if last.ok else None


@dataclass(frozen=True)
class SweepSegment:
    """Points of one row group. Independent points each start from the study's initial
    state; a continuation segment starts from ``y_start`` (None: the initial state) and each
    further point from the previous one's final state (seed 002).

    ``assignments`` gives per point the parameter values set on the study's (a case's
    overrides, a map row's value, the swept value), see
    :meth:`gearsweep.runner.plan.LinePlan.assignments`.
    """

    study: Study
    group: str
    indices: tuple[int, ...]
    assignments: tuple[tuple[tuple[str, float | None], ...], ...]
    continuation: bool = False
    y_start: tuple[float, ...] | None = None

    def run(self) -> SegmentResult:
        model = get_model(self.study.model.name)
        spectra = self.study.analysis.spectrum.sweep
        y0 = None if self.y_start is None else np.asarray(self.y_start, float)
        if not self.continuation and y0 is None:
            settings = [self.study.settings_at(dict(a)) for a in self.assignments]
            records = compute_points(model, self.study, settings, spectra)
            return SegmentResult(self.group, self.indices, records)
        records = []
        for assignment in self.assignments:
            interrupt.check()
            params, solver = self.study.settings_at(dict(assignment))
            record, _, _ = compute_point(model, self.study, params, solver, y0, spectra=spectra)
            records.append(record)
            if self.continuation:
                y0 = record.final_state if record.ok else None
        return SegmentResult(self.group, self.indices, records)

    def failed(self, message: str) -> SegmentResult:
        model = get_model(self.study.model.name)
        rec = [_failed_record(model, self.study, st.WORKER_LOST, message) for _ in self.indices]
        return SegmentResult(self.group, self.indices, rec)


@dataclass(frozen=True)
class KeptHistory:
    """One ``points:`` entry: a single parameter set with its time history kept."""

    study: Study
    index: int
    overrides: Params

    def _params(self) -> dict:
        params = self.study.model.params.as_dict()
        params.update(self.overrides.as_dict())
        return params

    def run(self) -> HistoryRecord:
        interrupt.check()
        model = get_model(self.study.model.name)
        params = self._params()
        solver = self.study.solver_for(params)
        record, t, rows = compute_point(model, self.study, params, solver, None, True)
        d = model.dim
        return HistoryRecord(self.index, params, record, t, rows[:, :d], rows[:, d:])

    def failed(self, message: str) -> HistoryRecord:
        model = get_model(self.study.model.name)
        record = _failed_record(model, self.study, st.WORKER_LOST, message)
        return HistoryRecord(
            self.index,
            self._params(),
            record,
            np.empty(0),
            np.empty((0, model.dim)),
            np.empty((0, len(model.observables))),
        )


# ------------------------------------------------------------------------------ stochastic


@dataclass
class Evaluations:
    """LLE, motion, period and status of independent points, (k,) each, in task order."""

    lle: np.ndarray
    motion: np.ndarray
    period: np.ndarray
    status: np.ndarray

    @property
    def chaotic(self) -> np.ndarray:
        return is_chaotic(self.motion)

    def take(self, sel) -> Evaluations:
        """The points selected by ``sel`` (a slice, mask or index array)."""
        return Evaluations(self.lle[sel], self.motion[sel], self.period[sel], self.status[sel])

    @classmethod
    def concatenate(cls, parts: list[Evaluations]) -> Evaluations:
        if not parts:
            return cls(
                np.empty(0), np.empty(0, np.int8), np.empty(0, np.int32), np.empty(0, np.int32)
            )
        names = [f.name for f in fields(cls)]
        return cls(*(np.concatenate([getattr(p, k) for p in parts]) for k in names))


def _digest(*parts) -> str:
    h = hashlib.sha1()
    for part in parts:
        h.update(part.tobytes() if isinstance(part, np.ndarray) else repr(part).encode())
    return h.hexdigest()[:20]


@dataclass(frozen=True)
class EvaluateValues:
    """Independent points at ``values`` of ``parameter`` from the study's initial state (a
    gear pair of the batch starts from rest): the stochastic study's kernel calls."""

    study: Study
    parameter: str
    values: tuple[float, ...]

    @property
    def task_id(self) -> str:
        return "values-" + _digest(self.parameter, np.asarray(self.values, float))

    def run(self) -> Evaluations:
        return evaluate(self.study, self.parameter, self.values)

    def failed(self, message: str) -> Evaluations:
        n = len(self.values)
        return Evaluations(
            np.full(n, np.nan),
            np.zeros(n, np.int8),
            np.zeros(n, np.int32),
            np.full(n, st.WORKER_LOST, np.int32),
        )


def evaluate(study: Study, parameter: str, values) -> Evaluations:
    """LLE (NaN where failed), motion, period and status at each of ``values``."""
    model = get_model(study.model.name)
    n = len(values)
    out = Evaluations(
        np.empty(n), np.empty(n, np.int8), np.empty(n, np.int32), np.empty(n, np.int32)
    )
    settings = [study.point_settings(parameter, value) for value in values]
    for i, record in enumerate(compute_points(model, study, settings, lean=True)):
        out.lle[i] = record.lle
        out.motion[i], out.period[i], out.status[i] = record.motion, record.period, record.status
    return out


@dataclass
class SigmaResult:
    """Critical σ of one mean by Monte Carlo (NaN: not reached) and the kernel calls it took."""

    sigma: float
    calls: int


@dataclass(frozen=True)
class CriticalSigma:
    """Monte Carlo critical σ of one mean: bisection with common random numbers on the
    extreme draws (:func:`gearsweep.analysis.stochastic.critical_sigma_common_draws`)."""

    study: Study
    parameter: str
    kind: str
    mean: float
    u_extremes: tuple[float, float]
    sigma_max: float
    lower: float | None

    @property
    def task_id(self) -> str:
        return "sigma-" + _digest(
            self.parameter, self.kind, self.mean, self.u_extremes, self.sigma_max, self.lower
        )

    def run(self) -> SigmaResult:
        from gearsweep.analysis.stochastic import critical_sigma_common_draws

        calls = [0]

        def chaotic(values: np.ndarray) -> np.ndarray:
            calls[0] += len(values)
            return evaluate(self.study, self.parameter, [float(v) for v in values]).chaotic

        if not self.sigma_max > 0:  # also NaN: no chaotic map point to bracket with
            return SigmaResult(float("nan"), 0)
        sigma = critical_sigma_common_draws(
            chaotic, np.asarray(self.u_extremes), self.kind, self.mean, self.sigma_max, self.lower
        )
        return SigmaResult(float(sigma), calls[0])

    def failed(self, message: str) -> SigmaResult:
        return SigmaResult(float("nan"), 0)
