"""Result tables of a store (``gearsweep table``): rows of strings, read from an open store."""

from __future__ import annotations

import csv
import io

import h5py
import numpy as np

from gearsweep.analysis.classify import intervals, motion_label


def _num(x: float, fmt: str) -> str:
    return "n/a" if not np.isfinite(x) else format(x, fmt)


def stochastic_rows(f: h5py.File) -> tuple[list[str], list[list[str]]]:
    """Seed-000-style table: per (mean, variance) R %, its interval, E[LLE], STD[LLE]; with
    both methods also the quadrature's R, E and STD."""
    g = f["stochastic"]
    p = g.attrs["parameter_label"]
    primary = g.attrs["primary_method"]
    header = [f"mean μ ({p})", "variance σ²", "σ", f"R % ({primary})"]
    has_ci = "chaotic_index_ci" in g
    if has_ci:
        header.append(f"R {100 * g.attrs['confidence']:.0f}% CI")
    header += ["E[LLE]", "STD[LLE]"]
    quad = "quadrature" in g and isinstance(g["quadrature"], h5py.Group)
    if quad:
        header += ["R % (quadrature)", "E[LLE] (quad)", "STD[LLE] (quad)"]
    rows = []
    means, variances = g["mean"][()], g["variance"][()]
    R, E, S = g["chaotic_index"][()], g["lle_mean"][()], g["lle_std"][()]
    ci = g["chaotic_index_ci"][()] if has_ci else None
    for i, mu in enumerate(means):
        for j, var in enumerate(variances):
            row = [f"{mu:.6g}", f"{var:.6g}", f"{np.sqrt(var):.4g}", _num(R[i, j], ".2f")]
            if has_ci:
                row.append(f"[{ci[i, j, 0]:.2f}, {ci[i, j, 1]:.2f}]")
            row += [_num(E[i, j], ".4f"), _num(S[i, j], ".4f")]
            if quad:
                q = g["quadrature"]
                row += [
                    _num(q["chaotic_index"][i, j], ".4f"),
                    _num(q["lle_mean"][i, j], ".4f"),
                    _num(q["lle_std"][i, j], ".4f"),
                ]
            rows.append(row)
    return header, rows


def critical_rows(f: h5py.File) -> tuple[list[str], list[list[str]]]:
    """Critical variance σc² (and σc) per mean of the grid, for each method."""
    g = f["stochastic"]
    p = g.attrs["parameter_label"]
    primary = g.attrs["primary_method"]
    cols = [(primary, g["critical_variance"][()])]
    if "quadrature" in g and isinstance(g["quadrature"], h5py.Group):
        cols.append(("quadrature", g["quadrature/critical_variance"][()]))
    header = [f"mean μ ({p})"]
    for name, _ in cols:
        header += [f"σc² ({name})", f"σc ({name})"]
    rows = []
    for i, mu in enumerate(g["mean"][()]):
        row = [f"{mu:.6g}"]
        for _, v in cols:
            row += [_num(v[i], ".6g"), _num(np.sqrt(v[i]), ".5g")]
        rows.append(row)
    return header, rows


def critical_value_rows(f: h5py.File) -> tuple[list[str], list[list[str]]]:
    """The critical parameter values (boundaries of LLE sign or motion class) with the class
    on either side, from the quadrature's LLE map."""
    from gearsweep.analysis.classify import motion_label

    g = f["stochastic"]
    p = g.attrs["parameter_label"]
    x, lle = g["map/values"][()], g["map/lle"][()]
    motion, period = g["map/motion"][()], g["map/period"][()]
    header = [f"critical value ({p})", "below", "LLE below", "above", "LLE above"]
    rows = []
    for c in g["critical_values"][()]:
        i = int(np.searchsorted(x, c))
        i = min(max(i, 1), len(x) - 1)
        rows.append(
            [
                f"{c:.6f}",
                motion_label(motion[i - 1], period[i - 1]),
                _num(lle[i - 1], ".4f"),
                motion_label(motion[i], period[i]),
                _num(lle[i], ".4f"),
            ]
        )
    return header, rows


def interval_rows(f: h5py.File) -> tuple[list[str], list[list[str]]]:
    """Intervals of equal motion class along each sweep line."""
    parameter = f["sweep"].attrs["parameter"]
    header = [
        "direction",
        f"{parameter} from",
        f"{parameter} to",
        "motion",
        "points",
        "LLE min",
        "LLE max",
    ]
    rows = []
    for direction in f["sweep"]:
        d = f["sweep"][direction]
        values, motion, period = d["values"][()], d["motion"][()], d["period"][()]
        lle = d["lyapunov"][()]
        order = np.argsort(values, kind="stable")
        pos = 0
        for r in intervals(values, motion, period):
            idx = order[pos : pos + r["points"]]
            pos += r["points"]
            lo = hi = float("nan")
            if lle.shape[1] and np.any(np.isfinite(lle[idx, 0])):
                lo, hi = float(np.nanmin(lle[idx, 0])), float(np.nanmax(lle[idx, 0]))
            rows.append(
                [
                    direction,
                    f"{r['start']:.6g}",
                    f"{r['stop']:.6g}",
                    motion_label(r["motion"], r["period"]),
                    str(r["points"]),
                    _num(lo, ".5f"),
                    _num(hi, ".5f"),
                ]
            )
    return header, rows


def format_table(header: list[str], rows: list[list[str]], as_csv: bool = False) -> str:
    """Markdown (default) or CSV text of one table, ending with a newline."""
    if as_csv:
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(header)
        w.writerows(rows)
        return buf.getvalue()
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines) + "\n"
