"""Compare the largest Lyapunov exponent of two stores point by point: the exact checks of
configs/checks/ (e.g. the 8-DOF model with rigid bearings against the `sbg_mesh` study it
reduces to). Both stores must hold one sweep line over the same values.

    .venv/bin/python configs/checks/compare_lle.py A.h5 B.h5 [--tolerance 1e-3] [--plot F.png]

Prints one line per point where |ΔLLE| exceeds the tolerance, then the maximum |ΔLLE|, where
it is, and the motion classes there; exits 1 if any point exceeds the tolerance (or failed).
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from gearsweep.store import open_store


def _line(path: str):
    with open_store(path) as store:
        names = store.line_names()
        if len(names) != 1:
            raise SystemExit(f"{path}: expected one sweep line, found {names}")
        line = store.line(names[0])
        return line, store.header().study


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--tolerance", type=float, default=1e-3)
    ap.add_argument("--plot", help="write a figure of both LLE curves and their difference")
    args = ap.parse_args(argv)
    a, name_a = _line(args.a)
    b, name_b = _line(args.b)
    if a.values.shape != b.values.shape or not np.allclose(a.values, b.values, rtol=1e-12):
        raise SystemExit("the two stores sweep different values")
    lle_a, lle_b = a.lyapunov[:, 0], b.lyapunov[:, 0]
    diff = np.abs(lle_a - lle_b)
    bad = ~(diff <= args.tolerance)  # NaN (a failed point) counts as a failure
    for i in np.flatnonzero(bad):
        print(
            f"{a.parameter} = {a.values[i]:.6g}: LLE {lle_a[i]:+.6f} ({a.motion[i]}) vs "
            f"{lle_b[i]:+.6f} ({b.motion[i]}), |Δ| = {diff[i]:.2e}"
        )
    k = int(np.nanargmax(diff)) if np.isfinite(diff).any() else 0
    print(
        f"{name_a} vs {name_b}: {len(diff)} points, max |ΔLLE| = {np.nanmax(diff):.3e} at "
        f"{a.parameter} = {a.values[k]:.6g} (motion {a.motion[k]} / {b.motion[k]}); "
        f"{int(bad.sum())} above {args.tolerance:g}"
    )
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
        top.plot(a.values, lle_a, "o-", ms=3, label=name_a)
        top.plot(b.values, lle_b, "x--", ms=4, label=name_b)
        top.axhline(0.0, color="0.6", lw=0.8)
        top.set_ylabel("largest Lyapunov exponent")
        top.legend(fontsize=8)
        bottom.semilogy(a.values, np.maximum(diff, 1e-16), "o-", ms=3)
        bottom.axhline(args.tolerance, color="C3", lw=0.8, ls="--", label="tolerance")
        bottom.set_ylabel("|ΔLLE|")
        bottom.set_xlabel(a.parameter_symbol or a.parameter)
        bottom.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(args.plot, dpi=120)
        print(f"figure: {args.plot}")
    return 1 if bad.any() else 0


if __name__ == "__main__":
    sys.exit(main())
