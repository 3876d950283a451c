"""Small synthetic result stores, written through the real writer (no model run, no h5py).

The groups are built as :mod:`gearsweep.runner.plan` builds them (``line_groups``,
``point_groups``, ``store_header``) and filled with synthetic :class:`PointRecord`,
:class:`HistoryRecord` and :class:`StochasticRecord` objects, so that a test can place chaos,
failures and rows not computed yet (a partial store) wherever it wants:

* :func:`synthetic_line` — a sweep line, chaotic over a range of sorted ranks, failed and
  pending at chosen ranks;
* :func:`ellipse_history` — a kept point whose history is an ellipse of a chosen frequency,
  with a chosen stored forcing period;
* :func:`stochastic_record` — a stochastic study over a (mean, variance) grid, Monte Carlo,
  quadrature or both, chaos between :data:`CHAOS` in the parameter;
* :func:`write_store` — the store itself (finished, or left partial).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gearsweep.analysis.classify import CHAOTIC, DIVERGED, FAILED, PERIODIC
from gearsweep.records import (
    CriticalCurveRecord,
    HistoryRecord,
    LLEMapRecord,
    MonteCarloRecord,
    PointRecord,
    QuadratureRecord,
    StochasticRecord,
)
from gearsweep.solvers.status import RUNAWAY
from gearsweep.store import GroupInit, StoreWriter, partial_path
from gearsweep.store.layout import KEPT_POINT, SCHEMA_VERSION, SWEEP_LINE

TAU = 2.0 * math.pi
OBSERVABLES = ("mesh_displacement", "mesh_velocity")
OBSERVABLE_SYMBOLS = ("λ", "λ'")
OBSERVABLE_UNITS = ("b_c", "b_c ω_n")
STATE = ("lambda", "lambda_dot")
STATE_UNITS = ("-", "-")
TIME_UNIT = "τ"
LLE_UNIT = f"1/{TIME_UNIT}"
#: status code and message of a synthetic failure
FAIL_STATUS, FAIL_MESSAGE = 1, "state became non-finite: try more steps_per_period"
DIVERGED_MESSAGE = "state exceeded the runaway limit (unbounded response)"
#: chaos of the stochastic studies between these parameter values
CHAOS = (0.968150, 1.045836)


# ------------------------------------------------------------------------------ records


def point_record(
    motion: int = PERIODIC,
    period: int = 1,
    lyapunov=(-0.02,),
    poincare=None,
    status: int = 0,
    forcing_period: float = TAU,
    n_obs: int = 2,
    dim: int = 2,
) -> PointRecord:
    """One computed row; a non-zero ``status`` gives a failed one (NaN results), status 2
    (RUNAWAY) a diverged one (motion class DIVERGED)."""
    lya = np.asarray(lyapunov, dtype=float)
    pts = np.zeros((1, n_obs)) if poincare is None else np.asarray(poincare, dtype=float)
    if status:
        return PointRecord(
            status=status,
            status_message=DIVERGED_MESSAGE if status == RUNAWAY else FAIL_MESSAGE,
            lyapunov=np.full(lya.size, np.nan),
            poincare=np.empty((0, n_obs)),
            rms=np.full(n_obs, np.nan),
            final_state=np.full(dim, np.nan),
            n_events=0,
            motion=DIVERGED if status == RUNAWAY else FAILED,
            period=0,
            forcing_period=math.nan,
            steps_per_period=0,
        )
    return PointRecord(
        status=0,
        status_message="",
        lyapunov=lya,
        poincare=pts,
        rms=np.sqrt(np.mean(pts**2, axis=0)) if pts.size else np.full(n_obs, np.nan),
        final_state=np.zeros(dim),
        n_events=10,
        motion=motion,
        period=period,
        forcing_period=forcing_period,
        steps_per_period=64,
    )


@dataclass
class Line:
    """A sweep line to write: values in sweep order, one record per row (None: pending), and
    the attributes :func:`gearsweep.runner.plan.line_groups` gives a line."""

    name: str
    values: np.ndarray
    records: list[PointRecord | None]
    parameter: str = "backlash"
    symbol: str = "b"
    unit: str = "-"
    observables: tuple[str, ...] = OBSERVABLES
    observable_symbols: tuple[str, ...] = OBSERVABLE_SYMBOLS
    observable_units: tuple[str, ...] = OBSERVABLE_UNITS
    samples: int = 24
    k: int = 1

    @property
    def done(self) -> np.ndarray:
        return np.array([r is not None for r in self.records])


def synthetic_line(
    name: str,
    values,
    chaos: tuple[int, int] = (15, 25),
    failed: tuple[int, ...] = (),
    pending: tuple[int, ...] = (),
    diverged: tuple[int, ...] = (),
    n_obs: int = 2,
    k: int = 2,
    seed: int = 0,
    **attrs,
) -> Line:
    """A line whose rows of sorted rank ``chaos[0] <= r < chaos[1]`` are chaotic (scattered
    samples, LLE ~ 0.05), period-1 below and period-2 above (LLE ~ -0.02); rows of rank in
    ``failed`` failed, rows of rank in ``diverged`` diverged (an unbounded response, status
    RUNAWAY), rows of rank in ``pending`` not computed. ``attrs`` are further
    :class:`Line` fields (the first ``n_obs`` observables of the model by default)."""
    rng = np.random.default_rng(seed)
    values = np.asarray(values, dtype=float)
    rank = np.argsort(np.argsort(values, kind="stable"), kind="stable")
    samples = attrs.pop("samples", 24)
    attrs.setdefault("observables", OBSERVABLES[:n_obs])
    attrs.setdefault("observable_symbols", OBSERVABLE_SYMBOLS[:n_obs])
    attrs.setdefault("observable_units", OBSERVABLE_UNITS[:n_obs])
    records: list[PointRecord | None] = []
    for v, r in zip(values, rank, strict=True):
        if r in pending:
            records.append(None)
        elif r in failed:
            records.append(point_record(lyapunov=np.zeros(k), status=FAIL_STATUS, n_obs=n_obs))
        elif r in diverged:
            records.append(point_record(lyapunov=np.zeros(k), status=RUNAWAY, n_obs=n_obs))
        elif chaos[0] <= r < chaos[1]:
            pts = rng.normal(v, 0.3, size=(samples, n_obs))
            records.append(point_record(CHAOTIC, 0, 0.05 + 0.01 * rng.random(k), pts, n_obs=n_obs))
        else:
            per = 1 if r < chaos[0] else 2
            pts = (v + 0.2 * np.arange(per))[:, None] * (1 + np.arange(n_obs))[None, :]
            lya = -0.02 - 0.01 * rng.random(k)
            records.append(point_record(PERIODIC, per, lya, pts, n_obs=n_obs))
    return Line(name, values, records, samples=samples, k=k, **attrs)


def ellipse_history(
    index: int,
    params: dict,
    amplitude: float = 1.0,
    omega: float = 1.0,
    forcing_period: float | None = None,
    periods: int = 120,
    status: int = 0,
    lle: float = -0.03,
) -> HistoryRecord:
    """A kept point: x = a cos(ω t), x' = -a ω sin(ω t), sampled at a spacing that does not
    divide the period 2π/ω, from t = 3 periods on; the stored forcing period is
    ``forcing_period`` (default 2π/ω). A failed point (``status``) has no history."""
    period = TAU / omega
    if status:
        record = point_record(lyapunov=[0.0], status=status)
        return HistoryRecord(index, params, record, np.empty(0), np.empty((0, 2)))
    dt = period / 23.3
    t = 3 * period + dt * np.arange(1, int(periods * period / dt))
    state = np.column_stack([amplitude * np.cos(omega * t), -amplitude * omega * np.sin(omega * t)])
    stored = period if forcing_period is None else forcing_period
    record = point_record(PERIODIC, 1, [lle], state[-1:], forcing_period=stored)
    return HistoryRecord(index, params, record, t, state)


# ------------------------------------------------------------------------------ stochastic


def map_lle(b) -> np.ndarray:
    """The synthetic LLE map: 0.02 inside :data:`CHAOS`, negative outside."""
    b = np.asarray(b, dtype=float)
    inside = (b > CHAOS[0]) & (b < CHAOS[1])
    return np.where(inside, 0.02, -0.03 + 0.01 * np.abs(b - 1.0))


def _p_chaos(mu: float, var: float) -> float:
    """P(CHAOS[0] < B < CHAOS[1]) for B ~ N(mu, var), percent."""
    if var <= 0:
        return 100.0 if CHAOS[0] < mu < CHAOS[1] else 0.0
    s = math.sqrt(2 * var)
    return 50.0 * (math.erf((CHAOS[1] - mu) / s) - math.erf((CHAOS[0] - mu) / s))


def _first_positive(var: np.ndarray, r: np.ndarray) -> float:
    hit = np.flatnonzero(np.asarray(r) > 0)
    return float(var[hit[0]]) if hit.size else np.nan


def _interval(x: np.ndarray, lo: float, hi: float) -> np.ndarray:
    return np.stack([x - lo, x + hi], axis=-1)


def _monte_carlo(mean, var, n, rng) -> MonteCarloRecord:
    m, v = mean.size, var.size
    values = mean[:, None, None] + np.sqrt(var)[None, :, None] * rng.standard_normal((m, v, n))
    lle = map_lle(values) + 1e-3 * rng.standard_normal((m, v, n))
    motion = np.where(lle > 2e-3, CHAOTIC, PERIODIC).astype(np.int8)
    r = 100.0 * np.mean(motion == CHAOTIC, axis=2)
    e, s = lle.mean(axis=2), lle.std(axis=2)
    return MonteCarloRecord(
        chaotic_index=r,
        chaotic_index_ci=np.clip(_interval(r, 2.0, 3.0), 0, 100),
        lle_mean=e,
        lle_mean_ci=_interval(e, 1e-3, 1e-3),
        lle_std=s,
        lle_std_ci=_interval(s, 1e-4, 1e-4),
        n_valid=np.full((m, v), n),
        critical_variance=(cv := np.array([_first_positive(var, row) for row in r])),
        critical_variance_ci=np.stack([0.9 * cv, 1.1 * cv], axis=-1),
        critical_variance_band=np.stack([0.7 * cv, 1.3 * cv], axis=-1),
        sample_values=values,
        sample_lle=lle,
        sample_motion=motion,
        sample_status=np.zeros((m, v, n), dtype=np.int32),
    )


def _quadrature(mean, var) -> QuadratureRecord:
    m, v = mean.size, var.size
    r = np.array([[_p_chaos(mu, s2) for s2 in var] for mu in mean])
    e, z = np.full((m, v), -0.025), np.zeros((m, v))
    none = np.zeros(0, dtype=np.int32)  # no verification draws
    return QuadratureRecord(
        chaotic_index=r,
        chaotic_index_ci=np.clip(_interval(r, 1.0, 1.0), 0, 100),
        lle_mean=e,
        lle_mean_ci=_interval(e, 1e-3, 1e-3),
        lle_std=z,
        lle_std_ci=_interval(z, 0.0, 1e-4),
        critical_variance=(cv := np.array([_first_positive(var, row) for row in r])),
        critical_variance_ci=np.stack([0.99 * cv, 1.01 * cv], axis=-1),
        map_chaotic_index=r,
        map_lle_mean=e,
        map_lle_std=z,
        uncovered_mass=z,
        invalid_mass=z,
        ess=np.full((m, v), 48.0),
        verification_rounds=np.ones(m, dtype=np.int32),
        disagreements=np.zeros(m, dtype=np.int64),
        verification_values=none.astype(float),
        verification_lle=none.astype(float),
        verification_motion=none,
        verification_period=none,
        verification_status=none,
        verification_mean_index=none,
        verification_round=none,
        verification_disagree=none,
    )


def _curve(method: str, with_curve: bool) -> CriticalCurveRecord:
    cm = np.linspace(0.7, 1.3, 61) if with_curve else np.zeros(0)
    dist = np.minimum(np.abs(cm - CHAOS[0]), np.abs(cm - CHAOS[1]))
    inside = (cm > CHAOS[0]) & (cm < CHAOS[1])
    sc_q = np.where(inside, np.nan, (dist / 2.5) ** 2)
    mc = sc_q * 0.8 if method != "quadrature" else None
    q = sc_q if method != "monte_carlo" else None
    around = lambda y, lo, hi: None if y is None else np.stack([lo * y, hi * y], -1)  # noqa: E731
    return CriticalCurveRecord(
        cm, mc, q, around(mc, 0.6, 1.4), around(mc, 0.85, 1.15), around(q, 0.99, 1.01)
    )


def stochastic_record(
    method: str = "both",
    means=(0.80, 0.90, 0.93, 1.00, 1.10, 1.20),
    variances=(0.0, 2e-4, 5e-4, 1e-3, 2e-3, 5e-3),
    n: int = 200,
    with_map: bool = True,
    with_curve: bool = True,
    seed: int = 0,
) -> StochasticRecord:
    """A normal backlash study with chaos between :data:`CHAOS`: Monte Carlo draws from the
    map's LLE plus noise, quadrature R the exact normal probability of the chaotic interval,
    the LLE map on 161 points of [0.6, 1.4] and a σc²(μ) curve on 61 means."""
    rng = np.random.default_rng(seed)
    mean, var = np.asarray(means, dtype=float), np.asarray(variances, dtype=float)
    b = np.linspace(0.6, 1.4, 161) if with_map else np.zeros(0)
    lle = map_lle(b)
    chaotic = lle > 0
    lle_map = LLEMapRecord(
        values=b,
        lle=lle,
        motion=np.where(chaotic, CHAOTIC, PERIODIC).astype(np.int8),
        period=np.where(chaotic, 0, 1).astype(np.int32),
        status=np.zeros(b.size, dtype=np.int32),
    )
    return StochasticRecord(
        parameter="backlash",
        parameter_symbol="b",
        parameter_unit="-",
        lle_unit=LLE_UNIT,
        distribution="normal",
        method=method,
        criterion="batch_probability",
        confidence=0.95,
        r_tolerance=1e-6,
        samples=n,
        seed=seed,
        map_range=np.array([0.6, 1.4]),
        kernel_calls=0,
        calls_by_phase={},
        mean=mean,
        variance=var,
        lle_map=lle_map,
        critical_values=np.array(CHAOS) if with_map else np.zeros(0),
        curve=_curve(method, with_curve),
        monte_carlo=_monte_carlo(mean, var, n, rng) if method != "quadrature" else None,
        quadrature=_quadrature(mean, var) if method != "monte_carlo" else None,
        batch_confidence=0.5,
        batch_size=n,
        replicates=20,
    )


# ------------------------------------------------------------------------------ groups, store


def header(study: str, model: str = "sbg_mesh", schema_version: int = SCHEMA_VERSION) -> dict:
    """Root attributes as :func:`gearsweep.runner.plan.store_header` writes them."""
    return {
        "gearsweep_version": "0.1.0",
        "schema_version": schema_version,
        "study": study,
        "model": model,
        "model_title": "synthetic store for the figure tests",
        "config_yaml": f"study: {study}\nmodel:\n  name: {model}\n",
        "created": "2024-01-01T00:00:00+00:00",
        "elapsed_s": 0.0,
        "command": "gearsweep run test.yaml",
        "versions": {"python": "3"},
        "derived_params": {},
        "model_params": {},
        "physical_params": {},
        "jobs": 1,
        "jobs_used": 1,
        "backend": "loky",
        "start_method": "",
    }


def line_group(line: Line) -> GroupInit:
    """``/sweep/<line>`` as :func:`gearsweep.runner.plan.line_groups` builds it."""
    n_obs = len(line.observables)
    units = {
        "parameter_unit": line.unit,
        "observable_units": ", ".join(line.observable_units),
        "state_units": ", ".join(STATE_UNITS),
        "time_unit": TIME_UNIT,
        "lle_unit": LLE_UNIT,
    }
    attrs = {
        "parameter": line.parameter,
        "parameter_symbol": line.symbol,
        "parameter_unit": line.unit,
        "direction": line.name,
        "observable_symbols": list(line.observable_symbols),
        "observable_units": list(line.observable_units),
        "state_units": list(STATE_UNITS),
        "time_unit": TIME_UNIT,
        "lle_unit": LLE_UNIT,
    }
    sizes = {"values": line.values.size, "sample": line.samples, "observable": n_obs}
    sizes.update(exponent=line.k, state=len(STATE))
    static = {
        "values": line.values,
        "sample": np.arange(line.samples),
        "observable": [o.encode() for o in line.observables],
        "exponent": np.arange(1, line.k + 1),
        "state": [s.encode() for s in STATE],
    }
    return GroupInit(SWEEP_LINE, f"sweep/{line.name}", sizes, units, attrs, static)


def point_group(history: HistoryRecord, n_history: int, component=STATE) -> GroupInit:
    """``/points/<i>`` as :func:`gearsweep.runner.plan.point_groups` builds it; the entry's
    overrides are its ``params``."""
    state_units = ["-"] * len(component)
    units = {"time_unit": TIME_UNIT, "lle_unit": LLE_UNIT, "state_units": ", ".join(state_units)}
    attrs = {
        "params": history.params,
        "overrides": history.params,
        "time_unit": TIME_UNIT,
        "lle_unit": LLE_UNIT,
        "state_units": state_units,
    }
    sizes = {"history": n_history, "component": len(component)}
    sizes["exponent"] = history.point.lyapunov.size
    static = {"component": [s.encode() for s in component]}
    return GroupInit(KEPT_POINT, f"points/{history.index}", sizes, units, attrs, static)


@dataclass
class Points:
    """Kept points to write; indices in ``pending`` get their group but no results."""

    histories: list[HistoryRecord]
    pending: set[int] = field(default_factory=set)
    component: tuple[str, ...] = STATE


def write_store(
    path: Path,
    study: str | None = None,
    lines: tuple[Line, ...] | list[Line] = (),
    points: Points | None = None,
    stochastic: StochasticRecord | None = None,
    finish: bool = True,
    **head,
) -> Path:
    """Write a store with ``lines``, ``points`` and ``stochastic``; return its path (the
    ``.partial`` one when ``finish`` is False: an unfinished run)."""
    path = Path(path)
    groups = [line_group(line) for line in lines]
    if points is not None:
        n_history = max((h.n_samples for h in points.histories), default=0)
        groups += [point_group(h, n_history, points.component) for h in points.histories]
    writer = StoreWriter.create(path, header(study or path.stem, **head), groups)
    for line in lines:
        for i, record in enumerate(line.records):
            if record is not None:
                writer.write_point(line.name, i, record)
    for h in points.histories if points is not None else ():
        if h.index not in points.pending:
            writer.write_history(h)
    if not finish:
        writer.close()
        return partial_path(path)
    return writer.finish({}, stochastic=stochastic)
