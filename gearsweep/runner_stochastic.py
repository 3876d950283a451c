"""The stochastic part of a study (seed 000 §3): chaotic index, LLE statistics, critical
backlash values and critical variance, by Monte Carlo and by quadrature.

Every kernel call is an independent point from the model's initial state (a gear pair of the
batch starts from rest), computed by :func:`gearsweep.runner.run_values` in the workers. The
draws come from one ``SeedSequence(seed)``: cell (i, j) of the (mean, variance) grid uses
child ``i * n_variances + j``, and curve mean k uses child ``n_cells + k``, so the numbers do
not depend on the number of workers.

Steps: (1) the LLE map LLE(b) on a grid over the range the densities cover, bisected where
the class (LLE sign, motion, period) changes until those intervals are below
``quadrature.tolerance``: its boundaries are the critical values; (2) Monte Carlo over the
grid of means and variances; (3) quadrature statistics from the map; (4) the critical
variance per mean, by root finding on σ (Monte Carlo: bisection with common random numbers
on the extreme draws; quadrature: brentq on R(σ) = r_tolerance).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gearsweep.analysis import stochastic as sto
from gearsweep.config import grid_values
from gearsweep.models import get_model

#: points per worker task
CHUNK = 24
#: the default map covers the means ± this many standard deviations
MAP_SIGMAS = 8.0
#: most bisection rounds of the map refinement
MAX_REFINE_ROUNDS = 60


def _evaluate(ex, study: dict, parameter: str, values: np.ndarray) -> dict[str, np.ndarray]:
    """LLE, motion, period and status of independent points, in the order of ``values``."""
    from gearsweep.runner import run_values

    values = np.asarray(values, float)
    futures = [
        ex.submit(run_values, study, parameter, values[c : c + CHUNK].tolist())
        for c in range(0, len(values), CHUNK)
    ]
    parts = [f.result() for f in futures]
    out = {
        k: np.concatenate([p[k] for p in parts]) if parts else np.empty(0)
        for k in ("lle", "motion", "period", "status")
    }
    return out


def _distribution(spec: dict, lower: float | None, mean: float, variance: float):
    return sto.Distribution(spec["distribution"], mean, variance, lower)


def _map_range(
    spec: dict, means: np.ndarray, sigma_max: float, lower: float | None, upper: float | None
) -> tuple[float, float]:
    if spec["quadrature"]["range"] is not None:
        lo, hi = spec["quadrature"]["range"]
        return float(lo), float(hi)
    lo = float(means.min()) - MAP_SIGMAS * sigma_max
    hi = float(means.max()) + MAP_SIGMAS * sigma_max
    if lower is not None:
        lo = max(lo, lower)
    if upper is not None:
        hi = min(hi, upper)
    return lo, hi


def _sign_candidates(
    m: sto.LLEMap, threshold: float, tolerance: float, lo: float, hi: float
) -> np.ndarray:
    """Midpoints of adjacent map points on either side of LLE = threshold, wider than
    ``tolerance`` and inside [lo, hi]: the bisection that the chaotic index needs."""
    chaotic = np.nan_to_num(m.lle, nan=-np.inf) > threshold
    v = m.values
    sel = (chaotic[1:] != chaotic[:-1]) & (np.diff(v) > tolerance)
    sel &= (v[1:] >= lo) & (v[:-1] <= hi)
    mid = 0.5 * (v[:-1][sel] + v[1:][sel])
    return mid[(mid > v[:-1][sel]) & (mid < v[1:][sel])]


def build_map(
    ex,
    study: dict,
    spec: dict,
    lo: float,
    hi: float,
    cover: tuple[float, float],
    calls: dict,
    progress=None,
    classes: bool = True,
) -> sto.LLEMap:
    """LLE map on [lo, hi] in phases, each a bisection repeated until no interval is left:

    ``grid``       a uniform grid of ``quadrature.grid_points``;
    ``windows``    every class change (LLE sign, motion, period) inside ``cover`` (where the
                   densities of the grid have mass) down to ``quadrature.refine_tolerance``:
                   narrow chaotic windows sit between such changes and a uniform grid misses
                   them;
    ``sign``       the LLE-sign boundaries inside ``cover`` down to ``quadrature.tolerance``
                   (what the chaotic index needs);
    ``class``      every class boundary of the whole map down to ``quadrature.tolerance``: the
                   critical values (skipped with ``classes=False``).

    ``calls`` receives the kernel calls of each phase."""
    parameter = spec["parameter"]
    thr = float(spec["threshold"])
    tol = float(spec["quadrature"]["tolerance"])
    rtol = float(spec["quadrature"]["refine_tolerance"])
    x = np.linspace(lo, hi, int(spec["quadrature"]["grid_points"]))
    r = _evaluate(ex, study, parameter, x)
    m = sto.LLEMap(x, r["lle"], r["motion"], r["period"])
    calls["grid"] = len(x)
    if progress:
        progress(len(x))

    def inside(c: np.ndarray) -> np.ndarray:
        return c[(c >= cover[0]) & (c <= cover[1])]

    phases = [
        ("windows", lambda mm: inside(sto.refine_candidates(mm, thr, max(rtol, tol)))),
        ("sign", lambda mm: _sign_candidates(mm, thr, tol, *cover)),
    ]
    if classes:
        phases.append(("class", lambda mm: sto.refine_candidates(mm, thr, tol)))
    for phase, candidates in phases:
        calls[phase] = 0
        for _ in range(MAX_REFINE_ROUNDS):
            cand = candidates(m)
            if cand.size == 0:
                break
            r = _evaluate(ex, study, parameter, cand)
            m = m.merged(cand, r["lle"], r["motion"], r["period"])
            calls[phase] += len(cand)
            if progress:
                progress(len(cand))
    return m


def run_stochastic(ex, study: dict, progress=None, critical_values: bool = True) -> dict[str, Any]:
    """All results of the ``stochastic`` section, as arrays for the store.

    ``critical_values=False`` skips the bisection of the motion-class boundaries (the
    benchmark uses it to count only the calls that each method needs for R and σc)."""
    from gearsweep.runner import critical_sigma_task

    spec = study["stochastic"]
    model = get_model(study["model"]["name"])
    par = model.parameter(spec["parameter"])
    lower, upper = par.minimum, par.maximum
    thr = float(spec["threshold"])
    conf = float(spec["critical_variance"]["confidence"])
    r_tol = float(spec["critical_variance"]["r_tolerance"])
    methods = ("monte_carlo", "quadrature") if spec["method"] == "both" else (spec["method"],)
    means = grid_values(spec["mean"])
    variances = grid_values(spec["variance"])
    curve_means = (
        grid_values(spec["critical_variance"]["means"])
        if spec["critical_variance"]["means"] is not None
        else means
    )
    n = int(spec["samples"])
    sigma_grid_max = float(np.sqrt(variances.max()))
    all_means = np.concatenate([means, curve_means])
    lo, hi = _map_range(spec, all_means, max(sigma_grid_max, 1e-12), lower, upper)

    out: dict[str, Any] = {
        "mean": means,
        "variance": variances,
        "methods": methods,
        "map_range": (lo, hi),
    }
    calls: dict[str, int] = {}
    cover = (
        float(means.min()) - MAP_SIGMAS * sigma_grid_max,
        float(means.max()) + MAP_SIGMAS * sigma_grid_max,
    )
    lle_map = build_map(ex, study, spec, lo, hi, cover, calls, progress, critical_values)
    out["map"] = lle_map
    out["critical_values"] = sto.critical_values(lle_map, thr)
    out["chaotic_intervals"] = sto.chaotic_intervals(lle_map, thr)

    children = np.random.SeedSequence(int(spec["seed"])).spawn(
        len(means) * len(variances) + len(curve_means)
    )
    shape = (len(means), len(variances))
    if "monte_carlo" in methods:
        values = np.empty(shape + (n,))
        for i, mu in enumerate(means):
            for j, var in enumerate(variances):
                rng = np.random.default_rng(children[i * len(variances) + j])
                values[i, j] = _distribution(spec, lower, mu, var).sample(rng, n)
        # a variance of 0 gives n equal draws: compute the point once
        flat = values.reshape(-1, n)
        unique_rows = [np.all(row == row[0]) for row in flat]
        todo = np.concatenate(
            [row[:1] if u else row for row, u in zip(flat, unique_rows, strict=True)]
        )
        r = _evaluate(ex, study, spec["parameter"], todo)
        calls["monte_carlo_draws"] = len(todo)
        if progress:
            progress(len(todo))
        lle = np.empty_like(flat)
        pos = 0
        for k, u in enumerate(unique_rows):
            take = 1 if u else n
            lle[k] = r["lle"][pos : pos + take] if take == n else r["lle"][pos]
            pos += take
        lle = lle.reshape(values.shape)
        # draws outside the parameter's range (a normal density reaching negative backlash)
        # describe no gear pair: they count as failed draws, not as stable or chaotic ones
        outside = np.zeros(values.shape, bool)
        if lower is not None:
            outside |= values < lower
        if upper is not None:
            outside |= values > upper
        lle[outside] = np.nan
        out["draws_outside_range"] = int(outside.sum())
        mc = {key: np.full(shape, np.nan) for key in ("chaotic_index", "lle_mean", "lle_std")}
        mc["chaotic_index_ci"] = np.full(shape + (2,), np.nan)
        for i in range(shape[0]):
            for j in range(shape[1]):
                s = sto.monte_carlo_statistics(lle[i, j], thr, conf)
                for key in ("chaotic_index", "lle_mean", "lle_std"):
                    mc[key][i, j] = s[key]
                mc["chaotic_index_ci"][i, j] = s["chaotic_index_ci"]
        mc["samples_values"], mc["samples_lle"] = values, lle
        out["monte_carlo"] = mc

    if "quadrature" in methods:
        q = {
            key: np.full(shape, np.nan)
            for key in ("chaotic_index", "lle_mean", "lle_std", "uncovered_mass")
        }
        for i, mu in enumerate(means):
            for j, var in enumerate(variances):
                s = sto.quadrature_statistics(lle_map, _distribution(spec, lower, mu, var), thr)
                for key in q:
                    q[key][i, j] = s[key]
        out["quadrature"] = q

    # critical variance: on the grid of means and on the curve
    # quadrature σc: root of R(σ) = r_tolerance, for σ up to where the mass outside the map
    # stays below 1 % of r_tolerance (so uncovered tails cannot decide the answer)
    from scipy.special import ndtri

    z_cover = float(ndtri(1.0 - 0.005 * r_tol))

    def quad_sigma(mu: float) -> float:
        sigma_max = min(mu - lo, hi - mu) / z_cover
        if not sigma_max > 0:
            return float("nan")
        return sto.critical_sigma_quadrature(
            lle_map, spec["distribution"], float(mu), thr, r_tol, lower, sigma_max=sigma_max
        )

    targets = {"grid": means, "curve": curve_means}
    for name, mus in targets.items():
        if "quadrature" in methods:
            out[f"sigma_quadrature_{name}"] = np.array([quad_sigma(mu) for mu in mus])
        if "monte_carlo" in methods:
            futures = []
            for k, mu in enumerate(mus):
                seed_index = (len(means) * len(variances) + k) if name == "curve" else None
                if seed_index is None:
                    # grid mean: the draws of its largest-variance cell
                    jmax = int(np.argmax(variances))
                    seed_index = int(np.where(means == mu)[0][0]) * len(variances) + jmax
                u = np.random.default_rng(children[seed_index]).random(n)
                sigma_max = _mc_sigma_max(spec, lower, float(mu), u, lle_map)
                futures.append(
                    ex.submit(
                        critical_sigma_task,
                        study,
                        spec["parameter"],
                        spec["distribution"],
                        float(mu),
                        [float(u.min()), float(u.max())],
                        sigma_max,
                        lower,
                        thr,
                    )
                )
            results = [f.result() for f in futures]
            out[f"sigma_monte_carlo_{name}"] = np.array([r[0] for r in results])
            calls[f"monte_carlo_sigma_{name}"] = sum(r[1] for r in results)
    out["curve_means"] = curve_means
    out["calls"] = calls
    out["kernel_calls"] = int(sum(calls.values()))
    return out


def _mc_sigma_max(
    spec: dict, lower: float | None, mu: float, u: np.ndarray, lle_map: sto.LLEMap
) -> float:
    """Upper end of the σ bracket for the Monte Carlo critical σ of one mean.

    The extreme draws b(σ) = F⁻¹(u_min or u_max; μ, σ²) move away from μ as σ grows. The
    bracket ends where one of them first reaches a map point the kernel found chaotic, so
    the bisection in :func:`critical_sigma_common_draws` starts from a chaotic end (the same
    point, computed the same way) and cannot skip a chaotic window beyond a later stable
    stretch. NaN when the map has no chaotic point on either side of μ.
    """
    thr = float(spec["threshold"])
    x = lle_map.values[np.nan_to_num(lle_map.lle, nan=-np.inf) > thr]
    above, below = x[x > mu], x[x < mu]
    unit = sto.Distribution(spec["distribution"], 0.0, 1.0, None)
    z_lo, z_hi = (float(z) for z in unit.ppf(np.array([u.min(), u.max()])))
    candidates = []
    if above.size and z_hi > 0:
        candidates.append((above.min() - mu) / z_hi)
    if below.size and z_lo < 0:
        candidates.append((mu - below.max()) / -z_lo)
    if not candidates:
        return float("nan")
    sigma_max = min(candidates)
    # the lower extreme draw must stay inside the parameter's range (no negative backlash)
    if lower is not None and z_lo < 0 and mu - sigma_max * -z_lo < lower:
        return float("nan")
    return sigma_max
