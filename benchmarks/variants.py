"""Where the numba kernel loses time against C: timed variants of the kernel (diagnostic).

    .venv/bin/python benchmarks/variants.py [--reps 7] [--b 0.9]

Each variant is a copy of the generated kernel (gearsweep.solvers.codegen.kernel_source for
sbg_mesh) with one change, written to benchmarks/_build/variants/ and compiled there (about
25 s each the first time, cached afterwards). Nothing in gearsweep is modified. All variants
are timed interleaved, best of --reps, on the LLE point of bench.py (256 steps/period,
500 + 2000 periods, one tangent vector), and each must reproduce the kernel's LLE exactly.

  kernel          the generated kernel, unchanged
  k=1             the number of tangent vectors as a compile-time constant (k = 1 in _periods
                  instead of k = V.shape[1]): the loops over k unroll
  noalias         unchanged source, compiled with numba's internal `noalias` flag (LLVM may
                  assume that distinct array arguments do not overlap)
  noalias, k=1    both
  ... no RMS      the same with want_rms=False (observables() + obs_index + rms[] per step)
  scalar numba    benchmarks/numba_scalar.py: the same scheme with local scalars and tuples
  C               benchmarks/_build/c_reference (built by bench.py)
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
OUT = HERE / "_build" / "variants"
C_EXE = HERE / "_build" / "c_reference"

K_CONST = (
    "    k = V.shape[1]\n    n_out = obs_index.shape[0]\n    max_poincare",
    "    k = 1\n    n_out = obs_index.shape[0]\n    max_poincare",
)

# numba's lowering takes `noalias` from the compile flags, which njit does not expose; force it
# while (and only while) the noalias variants compile.
_NOALIAS = [False]


def _install_noalias_hook() -> None:
    from numba.core import funcdesc

    cls = funcdesc.PythonFunctionDescriptor
    orig = cls.from_specialized_function.__func__

    def patched(klass, *args, **kwargs):
        if _NOALIAS[0]:
            kwargs["noalias"] = True
        return orig(klass, *args, **kwargs)

    cls.from_specialized_function = classmethod(patched)


def _load(name: str, source: str):
    OUT.mkdir(parents=True, exist_ok=True)
    path = OUT / f"{name}.py"
    if not path.exists() or path.read_text() != source:
        path.write_text(source)  # rewriting changes the mtime and invalidates the cache
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=7)
    ap.add_argument("--b", type=float, default=0.9, help="backlash of the point")
    args = ap.parse_args(argv)

    sys.path.insert(0, str(HERE))
    import numba_scalar

    from gearsweep.models import get_model
    from gearsweep.solvers.codegen import kernel_source
    from gearsweep.solvers.point import RUNAWAY_LIMIT, initial_tangents

    _install_noalias_hook()
    model = get_model("sbg_mesh")
    src = kernel_source(model.module)
    assert K_CONST[0] in src, "kernel template changed: update K_CONST in variants.py"
    src_k1 = src.replace(K_CONST[0], K_CONST[1])
    modules = {
        "kernel": (_load("var_kernel", src), False),
        "k=1": (_load("var_k1", src_k1), False),
        "noalias": (_load("var_noalias", src), True),
        "noalias, k=1": (_load("var_noalias_k1", src_k1), True),
    }

    params = model.defaults()
    params["d3"] = 0.634
    params["backlash"] = args.b
    p = model.pack(params)
    y0 = model.default_initial_state(params)
    period = model.period(params)
    V0 = initial_tangents(2, 1)
    obs = np.arange(2, dtype=np.int64)
    hist = np.empty((0, 2))

    def kernel_call(mod, rms=True):
        return lambda: mod.integrate_point(
            y0,
            V0,
            p,
            period,
            True,
            256,
            500,
            2000,
            True,
            64,
            True,
            obs,
            200,
            rms,
            0,
            hist,
            RUNAWAY_LIMIT,
        )

    calls = {}
    for name, (mod, _) in modules.items():
        calls[name] = kernel_call(mod)
    calls["kernel, no RMS"] = kernel_call(modules["kernel"][0], rms=False)
    calls["noalias, k=1, no RMS"] = kernel_call(modules["noalias, k=1"][0], rms=False)
    v0 = V0[:, 0].copy()
    calls["scalar numba"] = lambda: numba_scalar.integrate_point(y0, v0, p, 256, 500, 2000)

    lle = {}
    for name, fn in calls.items():
        noalias = modules.get(name, (None, False))[1]
        _NOALIAS[0] = noalias
        t0 = time.perf_counter()
        out = fn()  # compiles or loads the cache
        _NOALIAS[0] = False
        lle[name] = out[2][0] if name == "scalar numba" else out[3][0]
        print(f"  warm-up {name:<22} {time.perf_counter() - t0:6.1f} s", flush=True)

    best = {name: math.inf for name in calls}
    best["C"] = math.inf
    have_c = C_EXE.exists()
    for _ in range(args.reps):
        for name, fn in calls.items():
            t0 = time.perf_counter()
            fn()
            best[name] = min(best[name], time.perf_counter() - t0)
        if have_c:
            res = subprocess.run(
                [
                    str(C_EXE),
                    repr(args.b),
                    "256",
                    "500",
                    "2000",
                    "1",
                    repr(float(v0[0])),
                    repr(float(v0[1])),
                ],
                capture_output=True,
                text=True,
            ).stdout
            ms = float(res.split("ms_per_point=")[1].split()[0])
            best["C"] = min(best["C"], ms * 1e-3)
    if not have_c:
        del best["C"]

    ref = best["C"] if have_c else best["kernel"]
    print(f"\nb = {args.b}, 640,000 steps, best of {args.reps} (interleaved)")
    print(
        f"  {'variant':<24} {'ms/point':>9} {'ns/step':>8} {'vs C' if have_c else 'vs kernel':>9}"
        f"  LLE identical to kernel"
    )
    for name, t in best.items():
        same = (
            "" if name == "C" else ("yes" if lle[name] == lle["kernel"] else f"NO ({lle[name]!r})")
        )
        print(f"  {name:<24} {t * 1e3:9.2f} {t * 1e9 / 640000:8.1f} {t / ref:8.2f}x  {same}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
