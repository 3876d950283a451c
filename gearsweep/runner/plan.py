"""Plan: from a resolved study to sweep lines, the store's groups, and the worker count.

Nothing here computes; everything is a pure function of the study and the model, so that a
resumed run plans exactly what the interrupted one planned.
"""

from __future__ import annotations

import json
import os

import numpy as np

from gearsweep import __version__
from gearsweep.config import Study, dump_study
from gearsweep.models import Model
from gearsweep.runner.tasks import history_length
from gearsweep.store import GroupInit, library_versions, utc_now
from gearsweep.store.layout import KEPT_POINT, SCHEMA_VERSION, SWEEP_LINE

#: rough cost of one RK4 step with one tangent vector (ns), for choosing the worker count only
STEP_COST_NS = 40.0
#: rough cost of starting one worker process (import numba, load the cached kernel), s
WORKER_START_S = 1.0


def sweep_lines(study: Study) -> dict[str, np.ndarray]:
    """{line name: values in sweep order}; ``direction: both`` gives a forward (ascending) and
    a backward (descending) line; a study without sweep has none."""
    if study.sweep is None:
        return {}
    values = study.sweep.values.values()
    direction = study.sweep.direction
    if direction == "independent":
        return {"independent": values}
    up = np.sort(values)
    lines = {}
    if direction in ("forward", "both"):
        lines["forward"] = up
    if direction in ("backward", "both"):
        lines["backward"] = up[::-1].copy()
    return lines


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


def line_groups(study: Study, model: Model, lines: dict[str, np.ndarray]) -> list[GroupInit]:
    """The store groups ``/sweep/<line>`` of the study's sweep lines."""
    if not lines:
        return []
    obs = list(study.analysis.poincare.observables)
    k = study.analysis.lyapunov.exponents
    samples = min(study.analysis.poincare.max_points, study.solver.periods)
    symbol, unit = parameter_labels(model, study.sweep.parameter)
    units = _units(study, model, unit)
    groups = []
    for name, values in lines.items():
        attrs = {
            "parameter": study.sweep.parameter,
            "parameter_symbol": symbol,
            "parameter_unit": unit,
            "direction": name,
            "observable_symbols": [
                model.observable_labels[model.observables.index(o)] for o in obs
            ],
            "observable_units": [model.observable_units[model.observables.index(o)] for o in obs],
            "state_units": model.state_unit_list(),
            "time_unit": units["time_unit"],
            "lle_unit": units["lle_unit"],
        }
        sizes = {
            "values": len(values),
            "sample": samples,
            "observable": len(obs),
            "exponent": k,
            "state": model.dim,
        }
        static = {
            "values": values,
            "sample": np.arange(samples),
            "observable": [o.encode() for o in obs],
            "exponent": np.arange(1, k + 1),
            "state": [s.encode() for s in model.state_names],
        }
        groups.append(GroupInit(SWEEP_LINE, f"sweep/{name}", sizes, units, attrs, static))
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
        sizes = {"history": n_hist, "component": model.dim}
        sizes["exponent"] = study.analysis.lyapunov.exponents
        static = {"component": [s.encode() for s in model.state_names]}
        groups.append(GroupInit(KEPT_POINT, f"points/{i}", sizes, units, attrs, static))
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
    }


# ------------------------------------------------------------------------------ workers


def default_jobs() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def kernel_calls_estimate(study: Study) -> int:
    """Points a study integrates (sweep, kept points, a rough count for the stochastic part)."""
    n = sum(len(v) for v in sweep_lines(study).values()) + len(study.points or ())
    sto = study.stochastic
    if sto is not None:
        cells = len(sto.mean) * len(sto.variance)
        if sto.method in ("monte_carlo", "both"):
            n += cells * sto.samples
        if sto.method in ("quadrature", "both"):
            n += sto.quadrature.grid_points + len(sto.mean) * sto.quadrature.verification.draws
    return n


def estimated_seconds(study: Study, n_points: int) -> float:
    """Rough single-core compute time of ``n_points`` points (only to choose the worker count)."""
    sv = study.solver_for(study.model.params.as_dict())
    steps = (sv.transient_periods + sv.periods) * sv.steps_per_period
    k = study.analysis.lyapunov.exponents
    return n_points * steps * STEP_COST_NS * (1 + 0.25 * k) * 1e-9


def effective_jobs(jobs: int, study: Study, n_points: int) -> int:
    """Workers actually started: none (in-process) when the work costs less than starting
    them, else ``jobs``. The numbers do not depend on this choice."""
    if jobs <= 1 or n_points <= 1:
        return 1
    if estimated_seconds(study, n_points) < 2.0 * WORKER_START_S * jobs:
        return 1
    return jobs
