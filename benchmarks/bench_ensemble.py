"""Section "ensemble": the lockstep ensemble kernel against the scalar kernel and plain C.

The reference-point setting of bench.py (reduced seed-000 equation, sbg_mesh defaults with
d3 = 0.634, 256 steps per period, 500 + 2000 periods = 640,000 steps, one tangent vector), on
independent points of a backlash sweep, one core:

* **scalar kernel**: ``integrate`` one point after the other;
* **ensemble kernel**: ``integrate_ensemble``, M points in lockstep, for M = 8, 16, 32, 64
  (one kernel per width: the first call of each compiles it, ~1 min, not timed);
* **C**: ``benchmarks/c_reference.c`` (built by bench.py), on a subset of the points.

Two sweeps: b from 0.2 to 1.95 (the check's) and b from 1.85 to 1.95 (every lane crosses a
kink several times per period). Every lane is compared with the scalar kernel: the numbers are
equal (bit for bit), or the benchmark exits 1. Then the multi-DOF models at their default
lane width. Run: ``.venv/bin/python benchmarks/bench_ensemble.py`` (``make bench`` runs it).
"""

from __future__ import annotations

import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench import C_EXE, D3, PERIODS, STEPS, TRANSIENT, build_c, run_c  # noqa: E402

from gearsweep.models import get_model  # noqa: E402
from gearsweep.solvers.point import initial_tangents, integrate, integrate_ensemble  # noqa: E402

WIDTHS = (8, 16, 32, 64)
SWEEPS = {"b 0.2-1.95": (0.2, 1.95), "b 1.85-1.95 (kinks)": (1.85, 1.95)}
MULTI = ("spur_3dof", "sbg_8dof")


def _points(model, lo: float, hi: float, n: int, extra: dict | None = None):
    out = []
    for b in np.linspace(lo, hi, n):
        prm = {**model.defaults(), **(extra or {}), "backlash": float(b)}
        out.append(prm)
    return out


def _scalar(model, prms, **kw):
    t0 = time.perf_counter()
    res = [
        integrate(
            model,
            model.pack(p),
            model.period(p),
            model.periodic_excitation(p),
            model.default_initial_state(p),
            **kw,
        )
        for p in prms
    ]
    return time.perf_counter() - t0, res


def _ensemble(model, prms, **kw):
    t0 = time.perf_counter()
    res = integrate_ensemble(
        model,
        [model.pack(p) for p in prms],
        [model.period(p) for p in prms],
        model.periodic_excitation(prms[0]),
        [model.default_initial_state(p) for p in prms],
        **kw,
    )
    return time.perf_counter() - t0, res


def _same(a, b) -> bool:
    return all(
        np.array_equal(x.lyapunov, y.lyapunov, equal_nan=True)
        and np.array_equal(x.final_state, y.final_state, equal_nan=True)
        and x.n_events == y.n_events
        for x, y in zip(a, b, strict=True)
    )


def main() -> int:
    kw = dict(steps_per_period=STEPS, transient_periods=TRANSIENT, periods=PERIODS, exponents=1)
    warm = dict(kw, transient_periods=1, periods=1)
    base = get_model("sbg_mesh")
    ok = True
    have_c, why = build_c()
    v0 = initial_tangents(2, 1)[:, 0]
    print(f"\n[ensemble] sbg_mesh, {STEPS} steps/period, {TRANSIENT} + {PERIODS} periods, one core")
    print(
        f"  {'sweep':22s} {'M':>3s} {'points':>6s} {'scalar ms/pt':>12s} {'ensemble ms/pt':>14s}"
        f" {'ratio':>6s} {'C ms/pt':>8s} {'equal':>6s}"
    )
    for label, (lo, hi) in SWEEPS.items():
        c_ms = float("nan")
        if have_c:
            c_ms = np.mean(
                [
                    run_c(C_EXE, b, STEPS, TRANSIENT, PERIODS, 1, v0)["ms_per_point"]
                    for b in np.linspace(lo, hi, 4)
                ]
            )
        for m in WIDTHS:
            model = dataclasses.replace(base, ensemble_lanes=m)
            prms = _points(model, lo, hi, m, {"d3": D3})
            _ensemble(model, prms[:2], **warm)  # compile or load
            _scalar(model, prms[:1], **warm)
            t_e, res_e = _ensemble(model, prms, **kw)
            t_s, res_s = _scalar(model, prms, **kw)
            same = _same(res_e, res_s)
            ok &= same
            print(
                f"  {label:22s} {m:3d} {m:6d} {1e3 * t_s / m:12.2f} {1e3 * t_e / m:14.2f}"
                f" {t_s / t_e:6.2f} {c_ms:8.2f} {'yes' if same else 'NO':>6s}"
            )
    print(
        "\n  multi-DOF models at their own lane width (defaults ±10 % of the first parameter),"
        " 128 steps/period, 50 + 100 periods"
    )
    short = dict(steps_per_period=128, transient_periods=50, periods=100, exponents=1)
    for name in MULTI:
        model = get_model(name)
        if model.lanes() < 2:  # not in lockstep under `auto`: measured at 8 lanes
            model = dataclasses.replace(model, ensemble_lanes=8)
        key = model.scalar_parameter_names()[0]
        d = model.defaults()
        prms = [{**d, key: d[key] * f} for f in np.linspace(0.9, 1.1, model.lanes())]
        _ensemble(model, prms[:2], **dict(short, transient_periods=1, periods=1))
        _scalar(model, prms[:1], **dict(short, transient_periods=1, periods=1))
        t_e, res_e = _ensemble(model, prms, **short)
        t_s, res_s = _scalar(model, prms, **short)
        same = _same(res_e, res_s)
        ok &= same
        n = len(prms)
        print(
            f"  {name:22s} dim {model.dim:2d} M {model.lanes():2d}: scalar {1e3 * t_s / n:8.2f}"
            f" ms/pt, ensemble {1e3 * t_e / n:8.2f} ms/pt, ratio {t_s / t_e:5.2f},"
            f" equal {'yes' if same else 'NO'}"
        )
    if not have_c:
        print(f"  (C column: {why})")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
