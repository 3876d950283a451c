"""Plan: from a resolved study to sweep lines, the store's groups, and the worker count.

Nothing here computes; everything is a pure function of the study and the model, so that a
resumed run plans exactly what the interrupted one planned.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass

import numpy as np

from gearsweep import __version__
from gearsweep.analysis.signals import spectrum_orders
from gearsweep.config import Study, dump_study
from gearsweep.config.sweep import Case
from gearsweep.models import Model
from gearsweep.runner.tasks import history_length
from gearsweep.store import GroupInit, library_versions, utc_now
from gearsweep.store.layout import KEPT_POINT, MAP, SCHEMA_VERSION, SWEEP_LINE

#: rough cost of one RK4 step with one tangent vector (ns), for choosing the worker count only
STEP_COST_NS = 40.0
#: rough cost of starting one fresh worker process (import numba, load the cached kernel), s
WORKER_START_S = 1.0
#: the same for a worker forked from the run process (its kernels already loaded), s
FORK_START_S = 0.05


@dataclass(frozen=True)
class LinePlan:
    """One group of sweep rows: a sweep line, or a map's lines of one direction.

    Attributes
    ----------
    group : store path, ``sweep/<direction>``, ``sweep/<case>/<direction>``, ``map/…``
    direction : independent, forward or backward
    case : the case (``sweep.cases``) or None; ``case_index`` its position
    values : (n_col,) swept values in sweep order (ascending forward, descending backward)
    rows : (n_row,) the map's row values, or None for a sweep line

    Rows of the store are flat: ``r = i · n_col + j`` for map row i and column j.
    """

    group: str
    direction: str
    case: Case | None
    case_index: int
    values: np.ndarray
    rows: np.ndarray | None = None

    @property
    def n_rows(self) -> int:
        return 1 if self.rows is None else len(self.rows)

    @property
    def n(self) -> int:
        """Points of the group (rows × columns)."""
        return self.n_rows * len(self.values)

    @property
    def continuation(self) -> bool:
        return self.direction != "independent"

    def chains(self) -> list[np.ndarray]:
        """Flat row indices in run order: one continuation line per map row (each along the
        swept values), or all points at once for independent points."""
        n_col = len(self.values)
        if not self.continuation:
            return [np.arange(self.n)]
        return [i * n_col + np.arange(n_col) for i in range(self.n_rows)]

    def assignments(self, study: Study, flat: int) -> tuple[tuple[str, float | None], ...]:
        """The parameter values of flat row ``flat``: the case's overrides, the map row's
        value, the swept value (later ones win; they never overlap)."""
        out: list[tuple[str, float | None]] = []
        if self.case is not None:
            out.extend(self.case.overrides.items())
        i, j = divmod(int(flat), len(self.values))
        if self.rows is not None:
            out.append((study.sweep.map.parameter, float(self.rows[i])))
        out.append((study.sweep.parameter, float(self.values[j])))
        return tuple(out)


def sweep_lines(study: Study) -> list[LinePlan]:
    """The row groups of the study's sweep: per case (or once without cases), per direction
    (``both`` gives a forward, ascending, and a backward, descending line); a map when
    ``sweep.map`` is set. A study without sweep has none."""
    sweep = study.sweep
    if sweep is None:
        return []
    values = sweep.values.values()
    rows = None if sweep.map is None else sweep.map.values.values()
    top = "sweep" if rows is None else "map"
    up = np.sort(values)
    by_direction = {"independent": values, "forward": up, "backward": up[::-1].copy()}
    out = []
    for k, case in enumerate(sweep.case_list):
        prefix = f"{top}/" if case is None else f"{top}/{case.name}/"
        for direction in sweep.lines:
            out.append(
                LinePlan(prefix + direction, direction, case, k, by_direction[direction], rows)
            )
    return out


def parameter_labels(model: Model, parameter: str) -> tuple[str, str]:
    """(symbol, unit) of a swept or random parameter."""
    if parameter.startswith("solver."):
        return parameter.split(".", 1)[1].replace("_", " "), "-"
    par = model.parameter(parameter)
    return par.symbol or parameter, par.unit


def _units(study: Study, model: Model, parameter_unit: str = "-") -> dict[str, str]:
    obs = study.analysis.poincare.observables
    return {
        "parameter_unit": parameter_unit,
        "observable_units": ", ".join(
            model.observable_units[model.observables.index(o)] for o in obs
        ),
        "state_units": ", ".join(model.state_unit_list()),
        "time_unit": model.time_unit,
        "lle_unit": f"1/{model.time_unit}",
    }


def _spectral_attrs(study: Study, model: Model) -> dict:
    spec = study.analysis.spectrum
    index = [model.observables.index(o) for o in spec.observables]
    return {
        "spectral_symbols": [model.observable_labels[i] for i in index],
        "spectral_units": [model.observable_units[i] for i in index],
        "spectrum_window": spec.window,
        "spectrum_periods": spec.periods,
    }


def _spectral_static(study: Study, spectra: bool) -> tuple[dict, dict]:
    """(sizes, static contents) of the spectral coordinates; no spectrum observables when
    the group gets no spectra."""
    spec = study.analysis.spectrum
    orders = spectrum_orders(spec.periods, spec.max_harmonic)
    names = list(spec.observables) if spectra else []
    sizes = {"spectral": len(names), "frequency": len(orders), "peak": spec.peaks}
    static = {
        "spectral": [o.encode() for o in names],
        "frequency": orders,
        "peak": np.arange(1, spec.peaks + 1),
    }
    return sizes, static


def line_groups(study: Study, model: Model, lines: list[LinePlan]) -> list[GroupInit]:
    """The store groups of the study's sweep lines and maps (``/sweep/…``, ``/map/…``)."""
    if not lines:
        return []
    obs = list(study.analysis.poincare.observables)
    k = study.analysis.lyapunov.exponents
    samples = min(study.analysis.poincare.max_points, study.solver.periods)
    symbol, unit = parameter_labels(model, study.sweep.parameter)
    units = _units(study, model, unit)
    spectra = study.analysis.spectrum.sweep
    spec_sizes, spec_static = _spectral_static(study, spectra)
    spectral = _spectral_attrs(study, model)
    units["spectral_units"] = ", ".join(spectral["spectral_units"]) if spectra else "-"
    groups = []
    for line in lines:
        attrs = {
            "parameter": study.sweep.parameter,
            "parameter_symbol": symbol,
            "parameter_unit": unit,
            "direction": line.direction,
            "case": "" if line.case is None else line.case.name,
            "case_index": line.case_index,
            "case_overrides": {} if line.case is None else line.case.record(),
            "observable_symbols": [
                model.observable_labels[model.observables.index(o)] for o in obs
            ],
            "observable_units": [model.observable_units[model.observables.index(o)] for o in obs],
            **(spectral if spectra else {}),
            "zero_one_test": study.analysis.zero_one,
            "state_units": model.state_unit_list(),
            "time_unit": units["time_unit"],
            "lle_unit": units["lle_unit"],
        }
        sizes = {
            "values": len(line.values),
            "sample": samples,
            "observable": len(obs),
            "exponent": k,
            "state": model.dim,
            "switch": model.n_switch,
            "extreme": 2,
            **spec_sizes,
        }
        static = {
            "values": line.values,
            "sample": np.arange(samples),
            "observable": [o.encode() for o in obs],
            "exponent": np.arange(1, k + 1),
            "state": [s.encode() for s in model.state_names],
            "switch": [s.encode() for s in model.switch_name_list()],
            **spec_static,
        }
        spec, group_units = SWEEP_LINE, units
        if line.rows is not None:
            spec = MAP
            rsym, runit = parameter_labels(model, study.sweep.map.parameter)
            attrs.update(
                row_parameter=study.sweep.map.parameter,
                row_parameter_symbol=rsym,
                row_parameter_unit=runit,
            )
            sizes["row_values"] = len(line.rows)
            static["row_values"] = line.rows
            group_units = {**units, "row_parameter_unit": runit}
        groups.append(GroupInit(spec, line.group, sizes, group_units, attrs, static))
    return groups


def point_groups(study: Study, model: Model) -> list[GroupInit]:
    """The store groups ``/points/<i>`` of the study's ``points:`` entries."""
    units = _units(study, model)
    groups = []
    for i, overrides in enumerate(study.points or ()):
        params = study.model.params.as_dict()
        params.update(overrides.as_dict())
        n_hist = history_length(study.solver_for(params))
        attrs = {
            "params": params,
            "overrides": overrides.as_dict(),
            "time_unit": units["time_unit"],
            "lle_unit": units["lle_unit"],
            "state_units": model.state_unit_list(),
        }
        attrs.update(_spectral_attrs(study, model))
        attrs["excitation_orders"] = [list(e) for e in model.excitation_order_list(params)]
        attrs["observable_symbols"] = list(model.observable_labels)
        attrs["observable_units"] = list(model.observable_units)
        spec_sizes, spec_static = _spectral_static(study, True)
        sizes = {"history": n_hist, "component": model.dim, **spec_sizes}
        sizes["exponent"] = study.analysis.lyapunov.exponents
        sizes["observable"] = len(model.observables)
        static = {
            "component": [s.encode() for s in model.state_names],
            "observable": [o.encode() for o in model.observables],
            **spec_static,
        }
        point_units = {
            **units,
            "all_observable_units": ", ".join(model.observable_units),
            "spectral_units": ", ".join(attrs["spectral_units"]),
        }
        groups.append(GroupInit(KEPT_POINT, f"points/{i}", sizes, point_units, attrs, static))
    return groups


def store_header(study: Study, model: Model, command: str, jobs: int, backend: str) -> dict:
    """Root attributes written when the store is created."""
    return {
        "gearsweep_version": __version__,
        "schema_version": SCHEMA_VERSION,
        "study": study.study,
        "model": model.name,
        "model_title": model.title,
        "config_yaml": dump_study(study),
        "created": utc_now(),
        "elapsed_s": 0.0,
        "command": command,
        "versions": library_versions(),
        "derived_params": json.loads(json.dumps(model.derived(study.model.params.as_dict()))),
        "model_params": study.model.params.as_dict(),
        "physical_params": study.model.physical.as_dict() if study.model.physical else {},
        "jobs": jobs,
        "jobs_used": jobs,
        "backend": backend,
        "start_method": "",
    }


# ------------------------------------------------------------------------------ workers


def default_jobs() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def kernel_calls_estimate(study: Study, independent_only: bool = False) -> int:
    """Points a study integrates (sweep, kept points, a rough count for the stochastic part);
    with ``independent_only`` those that may run on the ensemble kernel (independent sweep
    points and the stochastic part, not the continuation lines and the kept points)."""
    lines = sweep_lines(study)
    if independent_only:
        n = sum(line.n for line in lines if not line.continuation)
    else:
        n = sum(line.n for line in lines) + len(study.points or ())
    sto = study.stochastic
    if sto is not None:
        cells = len(sto.mean) * len(sto.variance)
        if sto.method in ("monte_carlo", "both"):
            n += cells * sto.samples
        if sto.method in ("quadrature", "both"):
            n += sto.quadrature.grid_points + len(sto.mean) * sto.quadrature.verification.draws
    return n


def point_steps(study: Study) -> int:
    """RK4 steps of one point at the study's own parameters (transient and analysed)."""
    sv = study.solver_for(study.model.params.as_dict())
    return (sv.transient_periods + sv.periods) * sv.steps_per_period


def estimated_seconds(study: Study, n_points: int, step_ns: float | None = None) -> float:
    """Rough single-core compute time of ``n_points`` points (only to choose the worker count
    and the task size): ``step_ns`` is the measured cost of one step of the study's kernel
    (:func:`gearsweep.runner.run.measure_step_ns`); without it a fixed 40 ns per step with one
    tangent vector is assumed."""
    if step_ns is None:
        k = study.analysis.lyapunov.exponents
        step_ns = STEP_COST_NS * (1 + 0.25 * k)
    return n_points * point_steps(study) * step_ns * 1e-9


def effective_jobs(
    jobs: int, study: Study, n_points: int, step_ns: float | None = None, start: str = "spawn"
) -> int:
    """Workers actually used: none (in-process) when the work costs less than starting
    them twice over (``start``: ``fork`` or ``spawn``, see :mod:`gearsweep.runner.pool`),
    else ``jobs``. The numbers do not depend on this choice."""
    if jobs <= 1 or n_points <= 1:
        return 1
    start_s = FORK_START_S if start == "fork" else WORKER_START_S
    if estimated_seconds(study, n_points, step_ns) < 2.0 * start_s * jobs:
        return 1
    return jobs


#: wanted duration of one task, s: long enough that handing it out costs nothing, short enough
#: that the workers finish together and an interrupted run loses little
TASK_S = 4.0


def chunk_size(n: int, jobs: int, point_s: float, lanes: int) -> int:
    """Points per task of an independent sweep of ``n`` points: about :data:`TASK_S` of work
    (``point_s`` s per point), at least eight tasks per worker while there are points enough,
    and whole blocks of the ensemble kernel (``lanes`` points; 1: no ensemble)."""
    by_time = max(1, int(TASK_S / max(point_s, 1e-9)))
    by_balance = max(1, math.ceil(n / (8 * jobs)))
    size = min(by_time, by_balance)
    if lanes > 1:
        size = math.ceil(size / lanes) * lanes
    return max(1, min(size, n))
