"""Side-by-side timings: numba kernel vs plain C vs scipy, and the cost of a first/second run.

Run from the repository root (``make bench``)::

    .venv/bin/python benchmarks/bench.py            # full version (~1-3 min on 2 cores)
    .venv/bin/python benchmarks/bench.py --quick    # fewer repetitions, shorter scipy run

What each section measures and how to read the ratios: benchmarks/README.md.
Exit status: 0, or 1 if the C reference cannot be built or does not reproduce the numba kernel
(then the two are not the same scheme and the ratio means nothing).
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
BENCH = ROOT / "benchmarks"
BUILD = BENCH / "_build"
C_SOURCE = BENCH / "c_reference.c"
C_EXE = BUILD / "c_reference"
C_EXE_STRICT = BUILD / "c_reference_strict"
STUDY = BENCH / "small_study.yaml"
GEARSWEEP = ROOT / ".venv" / "bin" / "gearsweep"

# The benchmark point (reduced seed-000 equation, sbg_mesh defaults with d3 = 0.634).
D3 = 0.634
STEPS = 256
TRANSIENT = 500
PERIODS = 2000
BACKLASH = (0.9, 1.9)  # 1.9: separations on every forcing period (several crossings each)

# Targets printed next to the measures.
TARGET_RATIO_C = 1.5  # numba kernel time per point / C time per point
TARGET_SECOND_RUN_S = 3.0

# Agreement of numba and C (same scheme, same operation order): LLE and final state.
TOL_LLE = 1e-10
TOL_STATE = 1e-9


# --------------------------------------------------------------------------------------------
# helpers


def _cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def _gcc_version() -> str:
    try:
        out = subprocess.run(["gcc", "--version"], capture_output=True, text=True, check=True)
        return out.stdout.splitlines()[0]
    except (OSError, subprocess.CalledProcessError):
        return "gcc not found"


def _status(ok: bool) -> str:
    return "PASS" if ok else "FAIL"


def _fmt_s(seconds: float) -> str:
    return f"{seconds * 1e3:.1f} ms" if seconds < 1.0 else f"{seconds:.2f} s"


def build_c() -> tuple[bool, str]:
    """Build the C reference twice: as asked (gcc -O3 -march=native; GNU C lets gcc fuse
    multiply-adds) and with -ffp-contract=off (the operation order of the numba kernel)."""
    BUILD.mkdir(parents=True, exist_ok=True)
    cmds = [
        ["gcc", "-O3", "-march=native", "-o", str(C_EXE), str(C_SOURCE), "-lm"],
        [
            "gcc",
            "-O3",
            "-march=native",
            "-ffp-contract=off",
            "-o",
            str(C_EXE_STRICT),
            str(C_SOURCE),
            "-lm",
        ],
    ]
    for cmd in cmds:
        try:
            res = subprocess.run(cmd, capture_output=True, text=True)
        except OSError as exc:
            return False, f"{cmd[0]}: {exc}"
        if res.returncode != 0:
            return False, res.stderr.strip()
    return True, (
        "gcc -O3 -march=native -o benchmarks/_build/c_reference benchmarks/c_reference.c -lm"
    )


def run_c(
    exe: Path, b: float, steps: int, transient: int, periods: int, reps: int, v0: np.ndarray
) -> dict:
    cmd = [
        str(exe),
        repr(float(b)),
        str(steps),
        str(transient),
        str(periods),
        str(reps),
        repr(float(v0[0])),
        repr(float(v0[1])),
    ]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode not in (0, 1) or "lle=" not in res.stdout:
        raise RuntimeError(f"{' '.join(cmd)} failed: {res.stderr.strip()}")
    out = {}
    for kv in res.stdout.split():
        key, val = kv.split("=", 1)
        out[key] = float(val)
    return out


class NumbaPoint:
    """One benchmark point through the public front :func:`gearsweep.solvers.point.integrate`."""

    def __init__(self, b: float):
        from gearsweep.models import get_model

        self.model = get_model("sbg_mesh")
        params = self.model.defaults()
        params["d3"] = D3
        params["backlash"] = float(b)
        self.p = self.model.pack(params)
        self.period = self.model.period(params)
        self.periodic = self.model.periodic_excitation(params)
        self.y0 = self.model.default_initial_state(params)

    def __call__(self, transient: int = TRANSIENT, periods: int = PERIODS):
        from gearsweep.solvers.point import integrate

        return integrate(
            self.model,
            self.p,
            self.period,
            self.periodic,
            self.y0,
            steps_per_period=STEPS,
            transient_periods=transient,
            periods=periods,
            exponents=1,
        )


def _timed(fn, *args, **kwargs):
    t0 = time.perf_counter()
    out = fn(*args, **kwargs)
    return time.perf_counter() - t0, out


# --------------------------------------------------------------------------------------------
# 1. numba kernel vs C on the full LLE point


def bench_kernel_vs_c(reps: int) -> tuple[list[dict], bool]:
    from gearsweep.solvers.point import initial_tangents

    v0 = initial_tangents(2, 1)[:, 0]
    steps_total = (TRANSIENT + PERIODS) * STEPS
    print(
        f"\n[1] LLE point: {STEPS} steps/period, {TRANSIENT} + {PERIODS} periods "
        f"({steps_total:,} steps), 1 tangent vector; best of {reps}, numba and C interleaved"
    )

    points = {b: NumbaPoint(b) for b in BACKLASH}
    warm = {}
    for b, pt in points.items():
        warm[b], _ = _timed(pt)  # warm-up: loads the kernel from numba's cache or compiles it
    t_numba = {b: math.inf for b in BACKLASH}
    t_c = {b: math.inf for b in BACKLASH}
    res_numba, res_c = {}, {}
    for _ in range(reps):
        for b, pt in points.items():
            dt, res_numba[b] = _timed(pt)
            t_numba[b] = min(t_numba[b], dt)
            res_c[b] = run_c(C_EXE, b, STEPS, TRANSIENT, PERIODS, 1, v0)
            t_c[b] = min(t_c[b], res_c[b]["ms_per_point"] * 1e-3)
    strict = {b: run_c(C_EXE_STRICT, b, STEPS, TRANSIENT, PERIODS, 1, v0) for b in BACKLASH}

    hdr = (
        f"  {'b':>4}  {'implementation':<34} {'ms/point':>9} {'ns/step':>8} "
        f"{'crossings':>9}  {'LLE':>22}"
    )
    print(hdr)
    print("  " + "-" * (len(hdr) - 2))
    rows = []
    for b in BACKLASH:
        rn = res_numba[b]
        print(
            f"  {b:4.1f}  {'numba kernel (point.integrate)':<34} {t_numba[b] * 1e3:9.2f} "
            f"{t_numba[b] * 1e9 / steps_total:8.1f} {rn.n_events:9d}  "
            f"{rn.lyapunov[0]:22.16g}"
        )
        rc = res_c[b]
        print(
            f"  {'':4}  {'C, gcc -O3 -march=native':<34} {t_c[b] * 1e3:9.2f} "
            f"{t_c[b] * 1e9 / steps_total:8.1f} {int(rc['crossings']):9d}  "
            f"{rc['lle']:22.16g}"
        )
        ratio = t_numba[b] / t_c[b]
        rows.append({"b": b, "numba_s": t_numba[b], "c_s": t_c[b], "ratio": ratio})
        print(
            f"  {'':4}  {'ratio numba / C':<34} {ratio:8.2f}x  "
            f"target <= {TARGET_RATIO_C}x: {_status(ratio <= TARGET_RATIO_C)}"
        )
    print(
        "  numba warm-up call (cache load or compile): "
        + ", ".join(f"b={b}: {_fmt_s(warm[b])}" for b in BACKLASH)
    )

    print("\n  agreement numba vs C (same scheme => same numbers):")
    ok_all = True
    for b in BACKLASH:
        rn = res_numba[b]
        for label, rc in (("C -ffp-contract=off", strict[b]), ("C -O3 -march=native", res_c[b])):
            d_lle = abs(rn.lyapunov[0] - rc["lle"])
            d_y = max(
                abs(rn.final_state[0] - rc["lambda"]), abs(rn.final_state[1] - rc["lambda_dot"])
            )
            d_rms = max(abs(rn.rms[0] - rc["rms_lambda"]), abs(rn.rms[1] - rc["rms_lambda_dot"]))
            d_ev = rn.n_events - int(rc["crossings"])
            ok = d_lle <= TOL_LLE and d_y <= TOL_STATE and d_ev == 0 and rn.status == 0
            ok_all &= ok
            exact = d_lle == 0 and d_y == 0 and d_rms == 0 and d_ev == 0
            print(
                f"    b={b:.1f} {label:<21} |dLLE| {d_lle:8.1e}  |d(lam, lam')| {d_y:8.1e}  "
                f"|dRMS| {d_rms:8.1e}  dcrossings {d_ev:+d}  "
                f"{'bitwise identical' if exact else ''}  {_status(ok)}"
            )
    finals = [
        f"b={b}: lam={res_numba[b].final_state[0]:.15g}, lam'={res_numba[b].final_state[1]:.15g}"
        for b in BACKLASH
    ]
    print("    final state (numba): " + "; ".join(finals))
    if not ok_all:
        print(
            f"    MISMATCH beyond |dLLE| <= {TOL_LLE:g}, |dy| <= {TOL_STATE:g}: the C reference "
            "is not the same scheme as the kernel (fix benchmarks/c_reference.c)"
        )
    return rows, ok_all


# --------------------------------------------------------------------------------------------
# 2. scipy solve_ivp


def _scipy_rhs(b: float):
    zeta, eps, fm, amp, omega = 0.05, 0.2, 0.5, 2.092, 1.0
    c = 2.0 * zeta * D3

    def f(t, u):
        lam, dlam, v0, v1 = u
        if lam > b:
            fl, df = lam - b, 1.0
        elif lam < -b:
            fl, df = lam + b, 1.0
        else:
            fl, df = 0.0, 0.0
        kappa = 1.0 + eps * math.cos(omega * t)
        return [
            dlam,
            fm + amp * math.cos(omega * t) - c * dlam - kappa * D3 * fl,
            v1,
            -kappa * D3 * df * v0 - c * v1,
        ]

    return f


def bench_scipy(transient: int, periods: int, numba_rows: list[dict]) -> list[dict]:
    from scipy.integrate import solve_ivp

    from gearsweep.solvers.point import initial_tangents

    total = transient + periods
    print(
        f"\n[2] scipy solve_ivp DOP853 (rtol 1e-10, atol 1e-12; state + tangent, renormalized "
        f"every period) on {transient} + {periods} periods, extrapolated to "
        f"{TRANSIENT + PERIODS} periods"
    )
    hdr = (
        f"  {'b':>4}  {'ms/period':>9} {'rhs/period':>10} {'s/point (extrap.)':>17} "
        f"{'vs numba':>9}  {'LLE scipy':>12} {'|LLE scipy - numba|':>20}"
    )
    print(hdr)
    print("  " + "-" * (len(hdr) - 2))
    print(
        f"  (numba on the same {transient} + {periods} periods for the LLE column; the "
        "extrapolated time is compared with the full numba point of [1])"
    )
    v0 = initial_tangents(2, 1)[:, 0]
    rows = []
    for b in BACKLASH:
        pt = NumbaPoint(b)
        f = _scipy_rhs(b)
        u = np.array([pt.y0[0], pt.y0[1], v0[0], v0[1]])
        lsum, nfev = 0.0, 0
        t0 = time.perf_counter()
        for k in range(total):
            sol = solve_ivp(
                f, (k * pt.period, (k + 1) * pt.period), u, method="DOP853", rtol=1e-10, atol=1e-12
            )
            u = sol.y[:, -1].copy()
            nfev += sol.nfev
            norm = math.hypot(u[2], u[3])
            u[2:] /= norm
            if k >= transient:
                lsum += math.log(norm)
        dt = time.perf_counter() - t0
        per_period = dt / total
        full = per_period * (TRANSIENT + PERIODS)
        t_numba = next(r["numba_s"] for r in numba_rows if r["b"] == b)
        lle_numba = pt(transient, periods).lyapunov[0]
        lle_scipy = lsum / (periods * pt.period)
        print(
            f"  {b:4.1f}  {per_period * 1e3:9.2f} {nfev / total:10.0f} {full:17.1f} "
            f"{full / t_numba:8.0f}x  {lle_scipy:12.8f} {abs(lle_scipy - lle_numba):20.1e}"
        )
        rows.append({"b": b, "full_s": full, "ratio": full / t_numba})
    return rows


# --------------------------------------------------------------------------------------------
# 3. first and second `gearsweep run`


def _cache_files(directory: Path) -> int:
    return sum(1 for q in directory.rglob("*") if q.suffix in (".nbi", ".nbc"))


def bench_study() -> dict | None:
    print(
        f"\n[3] `gearsweep run {STUDY.relative_to(ROOT)} -j 2` (21 points, 256 steps, "
        "100 + 200 periods), fresh GEARSWEEP_KERNEL_DIR: run 1 compiles, run 2 loads the cache"
    )
    if not GEARSWEEP.exists():
        print(f"  skipped: {GEARSWEEP.relative_to(ROOT)} does not exist")
        return None
    tmp = Path(tempfile.mkdtemp(prefix="gearsweep-bench-"))
    try:
        env = dict(os.environ)
        env["GEARSWEEP_KERNEL_DIR"] = str(tmp / "kernels")
        cmd = [
            str(GEARSWEEP),
            "run",
            str(STUDY),
            "--out",
            str(tmp / "small.h5"),
            "--overwrite",
            "-q",
            "-j",
            "2",
        ]
        times, files = [], []
        for i in (1, 2):
            t0 = time.perf_counter()
            res = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=ROOT)
            times.append(time.perf_counter() - t0)
            kdir = tmp / "kernels"
            files.append(_cache_files(kdir) if kdir.exists() else 0)
            if res.returncode != 0:
                tail = (res.stderr.strip() or res.stdout.strip()).splitlines()[-1:] or [""]
                print(f"  skipped: run {i} exited with {res.returncode}: {tail[0]}")
                return None
        new = files[1] - files[0]
        print(f"  {'run':<34} {'wall':>9} {'cache files (*.nbi, *.nbc)':>28}")
        print(f"  {'1 (fresh kernel dir: compiles)':<34} {times[0]:8.2f}s {files[0]:28d}")
        print(f"  {'2 (same kernel dir: cache)':<34} {times[1]:8.2f}s {files[1]:28d}")
        print(
            f"  second run < {TARGET_SECOND_RUN_S:g} s: "
            f"{_status(times[1] < TARGET_SECOND_RUN_S)};  new cache files in run 2: {new} "
            f"(target 0): {_status(new == 0)}"
        )
        return {"first_s": times[0], "second_s": times[1], "files": files, "new": new}
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


# --------------------------------------------------------------------------------------------


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--quick",
        action="store_true",
        help="fewer repetitions (3 instead of 5) and a shorter scipy run",
    )
    ap.add_argument(
        "--no-study", action="store_true", help="skip the first/second `gearsweep run` section"
    )
    args = ap.parse_args(argv)
    reps = 3 if args.quick else 5
    scipy_tr, scipy_pe = (5, 20) if args.quick else (20, 80)

    import numba
    import scipy

    t_start = time.perf_counter()
    print(
        f"gearsweep benchmarks{' (--quick)' if args.quick else ''}: {_cpu_name()}, "
        f"{os.cpu_count()} CPUs; Python {platform.python_version()}, numba {numba.__version__},"
        f" numpy {np.__version__}, scipy {scipy.__version__}; {_gcc_version()}"
    )
    try:
        load = os.getloadavg()[0]
        if load > 0.5 * (os.cpu_count() or 1):
            print(f"  note: load average {load:.1f} before start; timings may be inflated")
    except OSError:
        pass

    ok, msg = build_c()
    if not ok:
        print(f"C build failed: {msg}")
        return 1
    print(f"built: {msg} (and c_reference_strict with -ffp-contract=off)")

    kernel_rows, agree = bench_kernel_vs_c(reps)
    scipy_rows = bench_scipy(scipy_tr, scipy_pe, kernel_rows)
    study = None if args.no_study else bench_study()

    print("\nsummary (targets)")
    for r in kernel_rows:
        print(
            f"  kernel / C per point, b={r['b']:.1f}: {r['ratio']:.2f}x "
            f"({r['numba_s'] * 1e3:.1f} ms vs {r['c_s'] * 1e3:.1f} ms)   "
            f"target <= {TARGET_RATIO_C}x  {_status(r['ratio'] <= TARGET_RATIO_C)}"
        )
    for r in scipy_rows:
        print(
            f"  scipy DOP853 / kernel, b={r['b']:.1f}: {r['ratio']:.0f}x "
            f"(~{r['full_s']:.0f} s per point)"
        )
    if study is not None:
        print(
            f"  second `gearsweep run`: {study['second_s']:.2f} s "
            f"(first {study['first_s']:.1f} s)"
            f"   target < {TARGET_SECOND_RUN_S:g} s  "
            f"{_status(study['second_s'] < TARGET_SECOND_RUN_S)}"
        )
        print(
            f"  new cache files in the second run: {study['new']}   target 0  "
            f"{_status(study['new'] == 0)}"
        )
    elif not args.no_study:
        print("  gearsweep run: skipped")
    print(f"  numba/C agreement: {_status(agree)}")
    print(f"total bench time {time.perf_counter() - t_start:.0f} s")
    return 0 if agree else 1


if __name__ == "__main__":
    sys.exit(main())
