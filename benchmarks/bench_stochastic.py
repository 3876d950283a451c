"""Stochastic study by Monte Carlo and by verified quadrature, side by side.

    .venv/bin/python benchmarks/bench_stochastic.py [CONFIG ...] [-j 2]

For each study file (default: configs/sbg_backlash.yaml and configs/sbg_backlash_d3_1.yaml)
its `stochastic` section runs twice in one process on the same worker pool: Monte Carlo (the
seed's method, N draws per cell) and quadrature alone, as a study runs it (LLE map,
refinement, verification draws, then the critical values). Printed: wall time and kernel
calls of each; the target is quadrature at least 10x fewer calls than Monte Carlo for R and
σc, verification included (the critical-value bisection, `class`, which Monte Carlo does not
do, is counted apart); and for every (mean, variance) cell whether the quadrature's R, E[LLE]
and STD[LLE] lie inside the Monte Carlo 99 % interval. E and STD are compared to the resolution
of a finite-time LLE, 1 / (analysed time), below which two estimates of one exponent cannot
be told apart; cells outside are listed with both values.

Then the σc²(μ) curve of each study file (its `critical_variance.means`) by the batch criterion,
on one LLE map: kernel calls beyond the map and wall time of the quadrature roots and of the
Monte Carlo replicate batches (with the kernel checks of their deciding draws), and, for
scale, the seed's Monte Carlo bisection of one batch per mean (`any_chaotic`), which would
cost `replicates` times its calls to give replicates the same way.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from gearsweep.analysis import stochastic as sto  # noqa: E402
from gearsweep.analysis.classify import is_chaotic  # noqa: E402
from gearsweep.config import load_study  # noqa: E402
from gearsweep.models import get_model  # noqa: E402
from gearsweep.runner.pool import TaskPool  # noqa: E402
from gearsweep.runner.run import warm_up  # noqa: E402
from gearsweep.runner.stochastic import StochasticDriver  # noqa: E402
from gearsweep.solvers import status as st  # noqa: E402

DEFAULT_CONFIGS = ["configs/sbg_backlash.yaml", "configs/sbg_backlash_d3_1.yaml"]
STATISTICS = ("chaotic_index", "lle_mean", "lle_std")


def variant(study, method: str):
    """The study's stochastic section alone, with one method and no σc²(μ) curve."""
    spec = study.stochastic
    cv = dataclasses.replace(spec.critical_variance, means=None)
    spec = dataclasses.replace(spec, method=method, critical_variance=cv)
    return dataclasses.replace(study, sweep=None, points=None, stochastic=spec)


def timed(pool: TaskPool, study, critical_values: bool):
    t0 = time.perf_counter()
    record = StochasticDriver(pool, study).run(critical_values=critical_values)
    return record, time.perf_counter() - t0


def agreement(mc, q, resolution: float) -> tuple[int, int, list[str]]:
    """(cells x statistics inside, total, lines for the ones outside)."""
    inside, total, out = 0, 0, []
    m, v = mc.chaotic_index.shape
    for i in range(m):
        for j in range(v):
            valid = mc.sample_status[i, j] == st.OK
            s = sto.monte_carlo_statistics(
                mc.sample_lle[i, j], is_chaotic(mc.sample_motion[i, j]), valid, 0.99
            )
            for key in STATISTICS:
                lo, hi = s[key + "_ci"]
                tol = 1e-9 if key == "chaotic_index" else resolution
                value = getattr(q, key)[i, j]
                total += 1
                if lo - tol <= value <= hi + tol:
                    inside += 1
                else:
                    out.append(
                        f"    cell ({i}, {j}) {key}: quadrature {value:.6g}, Monte Carlo "
                        f"{s[key]:.6g}, 99 % [{lo:.6g}, {hi:.6g}]"
                    )
    return inside, total, out


def bench(config: str, jobs: int) -> None:
    study = load_study(ROOT / config)
    if study.stochastic is None:
        print(f"{config}: no stochastic section, skipped")
        return
    warm_up(study)
    with TaskPool(jobs) as pool:
        quad, t_quad = timed(pool, variant(study, "quadrature"), critical_values=True)
        mc, t_mc = timed(pool, variant(study, "monte_carlo"), critical_values=False)
    model = get_model(study.model.name)
    period = model.period(study.model.params.as_dict())
    resolution = 1.0 / (study.solver.periods * period)
    spec = study.stochastic
    m, v = len(spec.mean), len(spec.variance)
    print(f"\n{config}: {m} means x {v} variances, N = {spec.samples}, jobs = {jobs}")
    print(f"  {'method':<14}{'wall s':>9}{'kernel calls':>14}   calls by phase")
    for name, rec, t in (("monte_carlo", mc, t_mc), ("quadrature", quad, t_quad)):
        phases = ", ".join(f"{k} {n}" for k, n in rec.calls_by_phase.items() if n)
        print(f"  {name:<14}{t:>9.1f}{rec.kernel_calls:>14d}   {phases}")
    quad_calls = quad.kernel_calls - quad.calls_by_phase.get("class", 0)
    ratio = mc.kernel_calls / max(1, quad_calls)
    verdict = "PASS" if ratio >= 10 else "FAIL"
    print(
        f"  Monte Carlo / quadrature kernel calls for R and σc ({mc.kernel_calls} / "
        f"{quad_calls}, critical values apart): {ratio:.1f}x   target >= 10x   {verdict}"
    )
    inside, total, out = agreement(mc.monte_carlo, quad.quadrature, resolution)
    print(
        f"  quadrature R, E[LLE], STD[LLE] inside the Monte Carlo 99 % interval "
        f"(E, STD to {resolution:.1e}): {inside}/{total}"
    )
    print("\n".join(out) if out else "    (all)")
    q = quad.quadrature
    print(
        f"  verification: {q.verification_values.size} draws, disagreements per mean "
        f"{q.disagreements.tolist()}, rounds {q.verification_rounds.tolist()}"
    )


def sigma_curve(config: str, jobs: int) -> None:
    """Kernel calls and wall time of the σc²(μ) curve, both methods (see the docstring)."""
    study = load_study(ROOT / config)
    spec = study.stochastic
    if spec is None or spec.critical_variance.means is None:
        return
    study = dataclasses.replace(study, sweep=None, points=None)
    with TaskPool(jobs) as pool:
        drv = StochasticDriver(pool, study)
        lo, hi = drv.map_range()
        t0 = time.perf_counter()
        m = drv.build_map(lo, hi)
        t_map = time.perf_counter() - t0
        map_calls = sum(drv.calls.values())
        t0 = time.perf_counter()
        m, sigmas = drv.batch_sigmas(m, lo, hi)
        t_batch = time.perf_counter() - t0
        edges, checks = drv.calls.get("sigma_edges", 0), drv.calls.get("sigma_check", 0)
        timings = {}
        for method in ("quadrature", "monte_carlo"):
            drv.methods = (method,)
            t0 = time.perf_counter()
            drv._batch_estimates(m, lo, hi)
            timings[method] = time.perf_counter() - t0
        children = drv.children()
        n_cells = len(drv.means) * len(drv.variances)
        seeds = [children[n_cells + k] for k in range(len(drv.curve_means))]
        t0 = time.perf_counter()
        old = drv.monte_carlo_sigma(m, drv.curve_means, seeds, "seed_bisection")
        t_old = time.perf_counter() - t0
    c = len(drv.curve_means)
    k = spec.critical_variance.replicates
    q = sigmas["quadrature"]
    mc = sigmas["monte_carlo"]
    both = [i for i in range(c) if np.isfinite(q[1, i][0]) and np.isfinite(mc[1, i].band).all()]
    inside = sum(mc[1, i].band[0] <= q[1, i][0] <= mc[1, i].band[1] for i in both)
    print(f"\n{config}: σc²(μ) curve, {c} means, N = {drv.batch_size}, K = {k}, jobs = {jobs}")
    print(f"  LLE map: {m.values.size} points, {map_calls} kernel calls, {t_map:.1f} s")
    print(
        f"  shared: chaotic edges bisected over the map {edges} calls, deciding draws checked "
        f"{checks} calls, {t_batch:.1f} s in all (3 rounds at most)"
    )
    print(f"  {'method':<34}{'kernel calls':>14}{'wall s':>9}")
    print(f"  {'quadrature (roots on the map)':<34}{0:>14d}{timings['quadrature']:>9.2f}")
    print(f"  {'Monte Carlo, K batches on the map':<34}{checks:>14d}{timings['monte_carlo']:>9.2f}")
    print(
        f"  {'seed bisection, 1 batch (any_chaotic)':<34}{drv.calls['seed_bisection']:>14d}"
        f"{t_old:>9.1f}   x K = {k * drv.calls['seed_bisection']} calls for K batches"
    )
    print(f"  quadrature σc² inside the Monte Carlo 10-90 % band: {inside}/{len(both)} means")
    reached = np.isfinite(old)
    print(f"  seed bisection reached chaos at {int(reached.sum())}/{c} means")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("configs", nargs="*", default=DEFAULT_CONFIGS)
    ap.add_argument("-j", "--jobs", type=int, default=2)
    args = ap.parse_args(argv)
    for config in args.configs:
        bench(config, args.jobs)
    for config in args.configs:
        sigma_curve(config, args.jobs)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
