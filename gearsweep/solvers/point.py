"""One parameter point: Python front of the compiled kernel (arrays in, a result out)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba.core.errors import NumbaError

from gearsweep.models import Model
from gearsweep.solvers import status as st
from gearsweep.solvers.codegen import kernel_module

RUNAWAY_LIMIT = 1e8


@dataclass
class PointResult:
    """Outcome of :func:`integrate`.

    Attributes
    ----------
    status : 0 ok, else a code of :mod:`gearsweep.solvers.status`
    final_state : (dim,) state at the end of the last completed period
    tangent : (dim, k) final tangent vectors (orthonormal when renormalized)
    lyapunov : (k,) leading Lyapunov exponents per unit dimensionless time (NaN on failure)
    poincare : (n_samples, n_obs) stroboscopic samples of the selected observables
    rms : (n_obs,) RMS of the selected observables over the analysed periods
    n_events : switching events located
    history : (n_hist, dim) recorded states (n_hist, dim + n_obs with the observables), or None
    periods_done : forcing periods completed
    n_events_analysed : events located in the analysed periods (an event rate is this over
        ``periods * period``)
    sliding : (surface index, time) where the motion started to slide on a jump surface
        (status SLIDING), else None
    switch_range : (n_switch, 2) least and greatest value of each switching function over
        the analysed periods (NaN: none analysed, or not tracked: ``switch_range=False``); a
        sign change of either along a parameter is a grazing of that surface
    """

    status: int
    final_state: np.ndarray
    tangent: np.ndarray
    lyapunov: np.ndarray
    poincare: np.ndarray
    rms: np.ndarray
    n_events: int
    history: np.ndarray | None
    periods_done: int
    n_events_analysed: int = 0
    sliding: tuple[int, float] | None = None
    surface_names: tuple[str, ...] = ()
    switch_range: np.ndarray = field(default_factory=lambda: np.empty((0, 2)))

    @property
    def message(self) -> str:
        if self.status == st.SLIDING and self.sliding is not None:
            i, tau = self.sliding
            name = self.surface_names[i] if i < len(self.surface_names) else f"g{i}"
            return st.sliding_message(name, tau)
        return st.MESSAGES.get(self.status, f"status {self.status}")


def kernel_tangents(method: str, exponents: int) -> int:
    """Tangent vectors of the kernel :func:`integrate` calls for a Lyapunov ``method``: none
    for the two-trajectory estimate (its second trajectory instead), one per exponent for the
    variational one (a kernel per count: see :func:`~gearsweep.solvers.codegen.kernel_module`)."""
    return 0 if method == "two_trajectory" else int(exponents)


def initial_tangents(dim: int, k: int) -> np.ndarray:
    """(dim, k) fixed orthonormal start vectors, not aligned with any state axis."""
    a = np.eye(dim) + 0.5 * np.ones((dim, dim)) + 0.25 * np.tri(dim, dim, -1)
    q, _ = np.linalg.qr(a)
    return np.ascontiguousarray(q[:, :k])


def integrate(
    model: Model,
    p: np.ndarray,
    period: float,
    periodic: bool,
    y0: np.ndarray,
    *,
    steps_per_period: int = 256,
    transient_periods: int = 500,
    periods: int = 2000,
    exponents: int = 1,
    observables: list[int] | None = None,
    max_poincare: int = 200,
    rms: bool = True,
    switch_range: bool = True,
    locate: bool = True,
    max_switches: int = 64,
    tangents: np.ndarray | None = None,
    renormalize: bool = True,
    history_stride: int = 0,
    method: str = "variational",
    separation: float = 1e-8,
    history_samples: int | None = None,
    history_observables: bool = False,
) -> PointResult:
    """Integrate one point of ``model`` with packed parameters ``p`` from state ``y0`` at τ = 0.

    ``tangents`` (dim, k) overrides the start vectors (k = ``exponents`` otherwise); with
    ``renormalize=False`` and ``tangents = I`` the returned ``tangent`` after ``periods``
    periods (no transient) is the monodromy matrix of the period map.

    ``method="two_trajectory"`` estimates the largest exponent from a second trajectory at
    distance ``separation``, renormalized every period (no variational equation; at most one
    exponent); ``"variational"`` (default) uses the tangent vectors.

    ``history_stride`` > 0 records every that many steps of the analysed periods, at most
    ``history_samples`` rows (default: all the periods give); ``history_observables`` adds
    every model observable after the state components (``history`` (n, dim + n_obs)).

    ``switch_range=False`` leaves the switching range untracked (``switch_range`` NaN): a
    stochastic study's draws do not read it, and it cost 17 % of an sbg_mesh ensemble step
    (22.2 against 18.5 ns a lane-step); every other number is the same to the last bit.
    """
    dim = model.dim
    pair = method == "two_trajectory"
    if method not in ("variational", "two_trajectory"):
        raise ValueError(f"unknown Lyapunov method {method!r}")
    if pair and exponents > 1:
        raise ValueError("the two-trajectory method gives the largest exponent only")
    want_pair = pair and exponents > 0
    if want_pair:
        V0 = np.zeros((dim, 0))
    else:
        V0 = initial_tangents(dim, exponents) if tangents is None else tangents
    V0 = np.ascontiguousarray(V0, dtype=np.float64).reshape(dim, -1)
    kern = kernel_module(model, V0.shape[1])
    u0 = np.ascontiguousarray(initial_tangents(dim, 1)[:, 0])
    obs_index = np.asarray(
        list(range(len(model.observables))) if observables is None else observables, np.int64
    )
    n_hist = (periods * steps_per_period) // history_stride if history_stride > 0 else 0
    if history_samples is not None:
        n_hist = min(n_hist, int(history_samples))
    width = dim + (len(model.observables) if history_observables else 0)
    hist = np.empty((n_hist, width))
    out = kern.integrate_point(
        np.ascontiguousarray(y0, dtype=np.float64),
        V0,
        np.ascontiguousarray(p, dtype=np.float64),
        float(period),
        bool(periodic),
        int(steps_per_period),
        int(transient_periods),
        int(periods),
        bool(locate),
        int(max_switches),
        bool(renormalize),
        obs_index,
        int(max_poincare),
        bool(rms),
        bool(switch_range),
        int(history_stride),
        hist,
        float(RUNAWAY_LIMIT),
        bool(want_pair),
        u0,
        float(separation),
    )
    status, y, V, lyap, poincare, n_poincare, rms_v, n_events, n_hist_done, per = out[:10]
    counts, pair_lle, info, switch_range = out[10:]
    if want_pair:
        lyap = np.array([pair_lle])
    sliding = None
    if int(status) == st.SLIDING:
        sliding = (int(info[0]), float(info[1]))
    return PointResult(
        status=int(status),
        final_state=y,
        tangent=V,
        lyapunov=lyap,
        poincare=poincare[:n_poincare],
        rms=rms_v,
        n_events=int(n_events),
        history=hist[:n_hist_done] if history_stride > 0 else None,
        periods_done=int(per),
        n_events_analysed=int(counts[0]),
        sliding=sliding,
        surface_names=tuple(model.switch_name_list()),
        switch_range=np.array(switch_range),
    )


#: kernels whose ensemble function failed to compile in this process (module key, k)
_NO_ENSEMBLE: set[tuple[str, int]] = set()


def ensemble_available(model: Model, exponents: int) -> bool:
    """False once the model's ensemble kernel failed to compile in this process (its points
    then run one at a time)."""
    return (model.module, int(exponents)) not in _NO_ENSEMBLE


def integrate_ensemble(
    model: Model,
    params: list[np.ndarray],
    periods_T: list[float],
    periodic: bool,
    y0: list[np.ndarray],
    *,
    steps_per_period: int = 256,
    transient_periods: int = 500,
    periods: int = 2000,
    exponents: int = 1,
    observables: list[int] | None = None,
    max_poincare: int = 200,
    rms: bool = True,
    switch_range: bool = True,
    max_switches: int = 64,
) -> list[PointResult]:
    """Integrate several points in lockstep with the ensemble kernel, ``model.lanes()`` at a
    time (the last block filled with idle lanes): :func:`integrate` of each point with the
    switching located and the variational exponents, to the last bit (see the ensemble kernel
    in :mod:`gearsweep.solvers.rk4_switching`).

    Parameters
    ----------
    params : packed parameters per point (the model's ``pack``), all of one length
    periods_T : forcing period per point
    periodic : the excitation of every point is periodic (points must agree)
    y0 : (dim,) initial state per point
    The other arguments are those of :func:`integrate`, shared by the points.
    """
    n = len(params)
    if not (len(periods_T) == len(y0) == n):
        raise ValueError("params, periods_T and y0 need one entry per point")
    if n == 0:
        return []
    if not ensemble_available(model, exponents):
        raise RuntimeError(f"the ensemble kernel of {model.name} did not compile")
    dim = model.dim
    lanes = model.lanes()
    V0 = np.ascontiguousarray(initial_tangents(dim, exponents))
    kern = kernel_module(model, exponents)
    obs_index = np.asarray(
        list(range(len(model.observables))) if observables is None else observables, np.int64
    )
    P = np.array([np.asarray(q, np.float64) for q in params])
    T = np.asarray(periods_T, np.float64)
    Y = np.array([np.asarray(y, np.float64).reshape(dim) for y in y0])
    names = tuple(model.switch_name_list())
    results: list[PointResult] = []
    for start in range(0, n, lanes):
        stop = min(start + lanes, n)
        used = stop - start
        fill = np.r_[np.arange(start, stop), np.full(lanes - used, start)]
        active = np.arange(lanes) < used
        try:
            out = kern.integrate_ensemble(
                np.ascontiguousarray(Y[fill]),
                V0,
                np.ascontiguousarray(P[fill]),
                np.ascontiguousarray(T[fill]),
                bool(periodic),
                int(steps_per_period),
                int(transient_periods),
                int(periods),
                int(max_switches),
                obs_index,
                int(max_poincare),
                bool(rms),
                bool(switch_range),
                float(RUNAWAY_LIMIT),
                active,
            )
        except NumbaError:  # the model's functions do not take a lane's strided views
            _NO_ENSEMBLE.add((model.module, int(exponents)))
            raise
        status, y, V, lyap, poincare, n_poincare, rms_v, n_events, per, counts, info, srange = out
        for m in range(used):
            sliding = None
            if int(status[m]) == st.SLIDING:
                sliding = (int(info[m, 0]), float(info[m, 1]))
            results.append(
                PointResult(
                    status=int(status[m]),
                    final_state=y[m].copy(),
                    tangent=V[m].copy(),
                    lyapunov=lyap[m].copy(),
                    poincare=poincare[m, : n_poincare[m]].copy(),
                    rms=rms_v[m].copy(),
                    n_events=int(n_events[m]),
                    history=None,
                    periods_done=int(per[m]),
                    n_events_analysed=int(counts[m, 0]),
                    sliding=sliding,
                    surface_names=names,
                    switch_range=np.array(srange[m]),
                )
            )
    return results


def short_run(
    model: Model,
    params: dict,
    y0: np.ndarray,
    exponents: int = 1,
    method: str = "variational",
    steps: int = 8,
    transient: int = 0,
) -> PointResult:
    """``transient`` + 1 periods at ``steps`` steps per period of the model at ``params`` (a
    dict): loads, or compiles, the one-point kernel (warm-up) and times a step."""
    return integrate(
        model,
        model.pack(params),
        float(model.period(params)),
        model.periodic_excitation(params),
        y0,
        steps_per_period=steps,
        transient_periods=transient,
        periods=1,
        exponents=exponents,
        rms=False,
        max_poincare=1,
        method=method,
    )


def short_run_lanes(model: Model, params: dict, y0: np.ndarray, exponents: int = 1) -> None:
    """One period at 8 steps of two lanes of the ensemble kernel: loads, or compiles, it."""
    integrate_ensemble(
        model,
        [model.pack(params)] * 2,
        [float(model.period(params))] * 2,
        model.periodic_excitation(params),
        [np.asarray(y0, float)] * 2,
        steps_per_period=8,
        transient_periods=0,
        periods=1,
        exponents=exponents,
        rms=False,
        max_poincare=1,
    )


def monodromy(
    model: Model,
    p: np.ndarray,
    period: float,
    periodic: bool,
    y0: np.ndarray,
    steps_per_period: int = 256,
) -> tuple[np.ndarray, np.ndarray, int]:
    """Period map y0 -> y(T) and its Jacobian (monodromy matrix, dim x dim) over one period."""
    res = integrate(
        model,
        p,
        period,
        periodic,
        y0,
        steps_per_period=steps_per_period,
        transient_periods=0,
        periods=1,
        tangents=np.eye(model.dim),
        renormalize=False,
        rms=False,
        max_poincare=1,
    )
    return res.final_state, res.tangent, res.status
