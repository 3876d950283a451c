"""Build the mesh-stiffness tables of seed 002's three misalignment cases (the CSV files next
to this script) and print how their one free number was inferred.

Seed 002 gives, per case, only the peak-to-peak mesh stiffness (Table 1: 0.428, 0.318, 0.378
MN/mm); its Fig. 3 samples, the mean k0 and the Fourier coefficients are not given
(MODELS.md §3.5). The tables here are therefore built, not measured:

* shape: a rectangular wave over one mesh period, double-tooth contact for the fraction
  D = ε_α − 1 = 0.70 of the period (transverse contact ratio 1.70, seed Table 2), single
  contact for the rest; 41 samples (N_p = 41, so S = 20 harmonics fit them exactly: seed Eq. 4);
  normalized to mean 1 (K̄ = k/k0, seed Eq. 8);
* relative peak-to-peak Δ = p-p / k0: inferred from the seed's own bifurcation numbers. While
  the period-1 orbit stays in contact its variational equation is the Hill equation
  y'' + 2ζy' + K̄(τ)y = 0 (independent of load and error), so the seed's 1T → 2T and 2T → 1T
  frequencies bound its principal parametric tongue. Case 1: 1.837 and 2.160 (forward sweep);
  cases 2 and 3: "about 1.9" and "about 2.1". Each edge is fitted separately with the Fourier
  series the model integrates (Floquet multiplier −1, scipy DOP853 at rtol 1e-10), and Δ is
  the mean of the two fits. Those four seed numbers are then used, not reproduced
  (docs/reproduction.md marks them so).

k0 = p-p / Δ follows per case, and with it T̄g = F_n / (b k0) (configs/sbg_misalignment.yaml).

    .venv/bin/python configs/data/seed002/make_tables.py            # print and rewrite the CSVs
    .venv/bin/python configs/data/seed002/make_tables.py --check    # only compare the CSVs
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from gearsweep.models.base import table_harmonics
from gearsweep.models.sbg_torsional import rectangular_wave_table

HERE = Path(__file__).resolve().parent
ZETA = 0.01  # seed 002 Table 2
HARMONICS = 20  # S = (N_p − 1) / 2
#: case: (description, stiffness p-p [MN/mm] (seed Table 1), tongue edges the seed states)
CASES = {
    1: ("axial misalignment 0.01 mm", 0.428, (1.837, 2.160)),
    2: ("radial misalignment 0.015 mm", 0.318, (1.9, 2.1)),
    3: ("axial 0.01 mm and radial 0.015 mm", 0.378, (1.9, 2.1)),
}


def _stability(omega: float, relative_pp: float) -> float:
    """tr M + 1 + det M of the Hill equation's monodromy matrix M: zero where a Floquet
    multiplier crosses −1 (the edges of the period-2 tongue), negative inside it."""
    mean, h = table_harmonics(rectangular_wave_table(relative_pp), HARMONICS)
    amp, phase = np.array(h).T
    r = np.arange(1, len(amp) + 1)
    period = 2 * np.pi / omega

    def rhs(t, y):
        k = mean + np.sum(amp * np.cos(r * omega * t + phase))
        Y = y.reshape(2, 2)
        return np.array([[0.0, 1.0], [-k, -2 * ZETA]]).dot(Y).ravel()

    sol = solve_ivp(
        rhs,
        (0.0, period),
        np.eye(2).ravel(),
        method="DOP853",
        rtol=1e-10,
        atol=1e-12,
        max_step=period / (4 * HARMONICS),
    )
    M = sol.y[:, -1].reshape(2, 2)
    return float(np.trace(M) + 1.0 + np.linalg.det(M))


def tongue_edges(relative_pp: float) -> tuple[float, float]:
    """The two edges of the principal parametric tongue around ω = 2."""
    left = brentq(lambda w: _stability(w, relative_pp), 1.5, 1.999, xtol=1e-7)
    right = brentq(lambda w: _stability(w, relative_pp), 2.001, 2.5, xtol=1e-7)
    return left, right


def infer_relative_pp(edges: tuple[float, float]) -> tuple[float, float, float]:
    """(Δ from the left edge, Δ from the right edge, their mean)."""
    d_left = brentq(lambda d: tongue_edges(d)[0] - edges[0], 0.2, 0.9, xtol=1e-6)
    d_right = brentq(lambda d: tongue_edges(d)[1] - edges[1], 0.2, 0.9, xtol=1e-6)
    return d_left, d_right, 0.5 * (d_left + d_right)


def csv_text(case: int, description: str, pp: float, edges, fits) -> str:
    d_left, d_right, delta = fits
    delta = round(delta, 4)  # the Δ the table is built with
    k0 = pp / delta
    lines = [
        f"# seed 002, case {case}: {description}; built by make_tables.py, not measured",
        f"# rectangular wave, double contact over D = 0.70 of the mesh period, mean 1, "
        f"relative p-p {delta:.4f}",
        f"# p-p {pp} MN/mm (seed Table 1); relative p-p inferred from the tongue edges "
        f"{edges[0]} / {edges[1]}: {d_left:.4f} / {d_right:.4f}, mean {delta:.4f}",
        f"# so k0 = {k0:.4f} MN/mm = {k0 * 1e9:.4g} N/m",
        "phase,stiffness",
    ]
    lines += [f"{ph:.6f},{v:.6f}" for ph, v in rectangular_wave_table(delta)]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="compare, do not write")
    args = parser.parse_args(argv)
    stale = []
    for case, (description, pp, edges) in CASES.items():
        fits = infer_relative_pp(edges)
        at = tongue_edges(round(fits[2], 4))
        print(
            f"case {case}: Δ from the edges {edges}: {fits[0]:.4f} / {fits[1]:.4f}, "
            f"mean {fits[2]:.4f}; its tongue ({at[0]:.4f}, {at[1]:.4f}); "
            f"k0 = {pp / round(fits[2], 4):.4f} MN/mm"
        )
        path = HERE / f"case{case}_stiffness.csv"
        text = csv_text(case, description, pp, edges, fits)
        if args.check:
            if not path.exists() or path.read_text() != text:
                stale.append(path.name)
        else:
            path.write_text(text)
    if stale:
        print("out of date:", ", ".join(stale))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
