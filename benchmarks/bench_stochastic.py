"""Stochastic study by Monte Carlo and by quadrature, side by side (issue 3 benchmark).

    .venv/bin/python benchmarks/bench_stochastic.py [CONFIG ...] [-j 2]

For each study file (default: configs/sbg_backlash.yaml and configs/sbg_backlash_d3_1.yaml)
its `stochastic` section is run three times in one process on the same worker pool:
Monte Carlo (the seed's method, N draws per cell), quadrature (LLE map + bisection), and a
fine quadrature reference (4x the map points, 100x tighter bisections). Printed: wall time,
kernel calls, and the chaotic index error of each method against the reference, max and mean
over the (mean, variance) grid. The target of issue 3: quadrature needs at least 20x fewer
kernel calls than Monte Carlo for an equal or smaller error. The Monte Carlo cell also gets
the Clopper-Pearson interval check: the share of cells whose interval holds the reference.
"""

from __future__ import annotations

import argparse
import copy
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from gearsweep.config import load_study  # noqa: E402
from gearsweep.runner import _executor, warm_up  # noqa: E402
from gearsweep.runner_stochastic import run_stochastic  # noqa: E402

DEFAULT_CONFIGS = ["configs/sbg_backlash.yaml", "configs/sbg_backlash_d3_1.yaml"]


def _variant(study: dict, method: str, fine: bool = False) -> dict:
    s = copy.deepcopy(study)
    s["sweep"] = None
    s["points"] = None
    spec = s["stochastic"]
    spec["method"] = method
    # the σc²(μ) curve is not part of the comparison: critical variance on the grid means only
    spec["critical_variance"]["means"] = None
    if fine:
        q = spec["quadrature"]
        q["grid_points"] = 4 * int(q["grid_points"]) - 3
        q["tolerance"] = float(q["tolerance"]) / 100.0
        q["refine_tolerance"] = float(q["refine_tolerance"]) / 100.0
    return s


def _timed(ex, study: dict, critical_values: bool = False) -> tuple[dict, float]:
    t0 = time.perf_counter()
    out = run_stochastic(ex, study, critical_values=critical_values)
    return out, time.perf_counter() - t0


def bench(config: str, jobs: int) -> None:
    study = load_study(ROOT / config)
    if not study.get("stochastic"):
        print(f"{config}: no stochastic section, skipped")
        return
    spec = study["stochastic"]
    warm_up(study)
    with _executor(jobs, "loky", None) as ex:
        ref, t_ref = _timed(ex, _variant(study, "quadrature", fine=True))
        quad, t_quad = _timed(ex, _variant(study, "quadrature"))
        mc, t_mc = _timed(ex, _variant(study, "monte_carlo"))
    r_ref = ref["quadrature"]["chaotic_index"]
    r_q = quad["quadrature"]["chaotic_index"]
    r_mc = mc["monte_carlo"]["chaotic_index"]
    ci = mc["monte_carlo"]["chaotic_index_ci"]
    inside = np.mean((ci[..., 0] <= r_ref + 1e-9) & (r_ref <= ci[..., 1] + 1e-9))
    m, v = r_ref.shape
    print(f"\n{config}: {m} means x {v} variances, N = {spec['samples']}, jobs = {jobs}")
    print(
        f"  reference: fine quadrature, {ref['kernel_calls']} kernel calls, {t_ref:.1f} s; "
        f"R range {r_ref.min():.4f} .. {r_ref.max():.4f} %"
    )
    print(
        f"  {'method':<14}{'wall s':>9}{'kernel calls':>14}{'max |R - ref| %':>18}"
        f"{'mean |R - ref| %':>18}"
    )
    rows = [
        ("monte_carlo", t_mc, mc["kernel_calls"], r_mc),
        ("quadrature", t_quad, quad["kernel_calls"], r_q),
    ]
    for name, t, calls, r in rows:
        err = np.abs(r - r_ref)
        print(f"  {name:<14}{t:>9.1f}{calls:>14d}{err.max():>18.4f}{err.mean():>18.4f}")
    ratio = mc["kernel_calls"] / max(1, quad["kernel_calls"])
    e_mc, e_q = np.abs(r_mc - r_ref).max(), np.abs(r_q - r_ref).max()
    ok = ratio >= 20 and e_q <= e_mc + 1e-12
    print(
        f"  Monte Carlo / quadrature kernel calls: {ratio:.1f}x; quadrature error "
        f"{'<=' if e_q <= e_mc + 1e-12 else '>'} Monte Carlo error -> target "
        f"(>= 20x fewer calls, equal or smaller error): {'PASS' if ok else 'FAIL'}"
    )
    print(
        f"  Monte Carlo Clopper-Pearson intervals holding the reference: {100 * inside:.0f} % "
        f"of cells (nominal {100 * spec['critical_variance']['confidence']:.0f} %)"
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("configs", nargs="*", default=DEFAULT_CONFIGS)
    ap.add_argument("-j", "--jobs", type=int, default=2)
    args = ap.parse_args(argv)
    for config in args.configs:
        bench(config, args.jobs)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
