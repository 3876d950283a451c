"""Result tables of a store (``gearsweep table``): typed records in, rows of strings out.

Each table is a :class:`Table` (name, title, header, rows). Intervals are two columns (low,
high), so that CSV needs no quoting. Rows of a partial store that are not computed yet are
shown as such, never as failed.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass

import numpy as np

from gearsweep.analysis.classify import (
    CHAOTIC,
    PERIODIC,
    QUASI_PERIODIC,
    intervals,
    motion_label,
)
from gearsweep.records import EventTable, StochasticRecord
from gearsweep.store import LineData
from gearsweep.store.read import MapData

#: motion code of rows not computed yet (partial stores), for the intervals table only
PENDING = -1

METHOD_NAMES = {"monte_carlo": "Monte Carlo", "quadrature": "quadrature"}


@dataclass
class Table:
    name: str
    title: str
    header: list[str]
    rows: list[list[str]]


def num(x: float, fmt: str) -> str:
    """A number in ``fmt``, or ``n/a`` when not finite."""
    return "n/a" if not np.isfinite(x) else format(x, fmt)


def _label(motion: int, period: int) -> str:
    return "not computed" if motion == PENDING else motion_label(motion, period)


def interval_table(lines: list[LineData]) -> Table:
    """Intervals of equal motion class along each sweep line (sorted by parameter value)."""
    parameter = lines[0].parameter
    header = [
        "line",
        f"{parameter} from",
        f"{parameter} to",
        "motion",
        "points",
        "LLE min",
        "LLE max",
    ]
    rows = []
    for line in lines:
        motion = np.where(line.done, line.motion, PENDING)
        order = line.order
        pos = 0
        lle = line.lle
        for run in intervals(line.values, motion, line.period):
            idx = order[pos : pos + run["points"]]
            pos += run["points"]
            finite = lle[idx][np.isfinite(lle[idx])]
            lo, hi = (finite.min(), finite.max()) if finite.size else (np.nan, np.nan)
            rows.append(
                [
                    line.label,
                    f"{run['start']:.6g}",
                    f"{run['stop']:.6g}",
                    _label(run["motion"], run["period"]),
                    str(run["points"]),
                    num(lo, ".5f"),
                    num(hi, ".5f"),
                ]
            )
    return Table("intervals", "Intervals of motion along each sweep line", header, rows)


def _method_columns(sto: StochasticRecord) -> list[tuple[str, object]]:
    return [
        (METHOD_NAMES[name], rec)
        for name, rec in (("monte_carlo", sto.monte_carlo), ("quadrature", sto.quadrature))
        if rec is not None
    ]


def stochastic_table(sto: StochasticRecord) -> Table:
    """Seed-000-style table: per (mean, variance) R %, E[LLE], STD[LLE] with their intervals,
    for each method (Monte Carlo also with its valid draws)."""
    p = sto.parameter_symbol
    conf = f"{100 * sto.confidence:.0f}%"
    header = [f"mean μ ({p})", "variance σ²", "σ"]
    methods = _method_columns(sto)
    for name, _ in methods:
        short = "MC" if name == "Monte Carlo" else "quad"
        header += [
            f"R % ({short})",
            f"R {conf} low",
            f"R {conf} high",
            f"E[LLE] ({short})",
            f"STD[LLE] ({short})",
        ]
        if name == "Monte Carlo":
            header.append("valid draws")
    rows = []
    for i, mu in enumerate(sto.mean):
        for j, var in enumerate(sto.variance):
            row = [f"{mu:.6g}", f"{var:.6g}", f"{np.sqrt(var):.4g}"]
            for name, rec in methods:
                ci = rec.chaotic_index_ci[i, j]
                row += [
                    num(rec.chaotic_index[i, j], ".2f"),
                    num(ci[0], ".2f"),
                    num(ci[1], ".2f"),
                    num(rec.lle_mean[i, j], ".4f"),
                    num(rec.lle_std[i, j], ".4f"),
                ]
                if name == "Monte Carlo":
                    row.append(f"{rec.n_valid[i, j]}/{sto.samples}")
            rows.append(row)
    return Table(
        "stochastic", "Chaotic index and LLE statistics per mean and variance", header, rows
    )


def _sigma_cells(value: float, ci, band, batched: bool, with_band: bool) -> list[str]:
    cells = [num(value, ".6g")]
    if batched:
        cells += [num(ci[0], ".6g"), num(ci[1], ".6g")]
        if with_band:
            cells += [num(band[0], ".6g"), num(band[1], ".6g")]
    return cells + [num(np.sqrt(value) if np.isfinite(value) else np.nan, ".5g")]


def _sigma_table(sto: StochasticRecord, means, parts: list, name: str, title: str) -> Table:
    """One row per mean; ``parts``: (method name, σc² (m,), interval (m, 2), band (m, 2))."""
    batched = sto.criterion == "batch_probability"
    header = [f"mean μ ({sto.parameter_symbol})"]
    for method, *_ in parts:
        short = "MC" if method == "Monte Carlo" else "quad"
        header.append(f"σc² ({short})")
        if batched:
            what = f"{100 * sto.confidence:.0f}%" if short == "MC" else "map"
            header += [f"σc² {what} low ({short})", f"σc² {what} high ({short})"]
            if short == "MC":
                header += ["σc² 10% batch (MC)", "σc² 90% batch (MC)"]
        header.append(f"σc ({short})")
    nan2 = np.full((len(means), 2), np.nan)
    rows = []
    for i, mu in enumerate(means):
        row = [f"{mu:.6g}"]
        for method, value, ci, band in parts:
            ci = nan2 if ci is None else ci
            with_band = method == "Monte Carlo"
            band = nan2 if band is None else band
            row += _sigma_cells(value[i], ci[i], band[i], batched, with_band)
        rows.append(row)
    return Table(name, f"{title}. {sto.definition()}", header, rows)


def critical_variance_table(sto: StochasticRecord) -> Table:
    """σc² per mean of the grid for each method, with its interval (Monte Carlo: the
    order-statistics interval of the c-quantile at the study's confidence; quadrature: the
    map-resolution bounds) and the Monte Carlo 10–90 % band of the replicate batches."""
    parts = []
    for name, rec in _method_columns(sto):
        band = getattr(rec, "critical_variance_band", None)
        parts.append((name, rec.critical_variance, rec.critical_variance_ci, band))
    return _sigma_table(sto, sto.mean, parts, "critical_variance", "Critical variance per mean")


def critical_curve_table(sto: StochasticRecord) -> Table | None:
    """The σc²(μ) curve of the headline figure, as :func:`critical_variance_table`."""
    c = sto.curve
    parts = []
    if c.variance_monte_carlo is not None:
        parts.append(
            (
                "Monte Carlo",
                c.variance_monte_carlo,
                c.variance_monte_carlo_ci,
                c.variance_monte_carlo_band,
            )
        )
    if c.variance_quadrature is not None:
        parts.append(("quadrature", c.variance_quadrature, c.variance_quadrature_ci, None))
    if not parts or c.mean.size == 0:
        return None
    return _sigma_table(sto, c.mean, parts, "critical_curve", "Critical variance curve σc²(μ)")


def critical_values_table(sto: StochasticRecord) -> Table:
    """The critical parameter values (boundaries of the motion classes) with the class on
    either side, from the LLE map."""
    m = sto.lle_map
    header = [
        f"critical value ({sto.parameter_symbol})",
        "below",
        "LLE below",
        "above",
        "LLE above",
    ]
    rows = []
    for c in sto.critical_values:
        i = min(max(int(np.searchsorted(m.values, c)), 1), len(m.values) - 1)
        rows.append(
            [
                f"{c:.6f}",
                motion_label(m.motion[i - 1], m.period[i - 1]),
                num(m.lle[i - 1], ".4f"),
                motion_label(m.motion[i], m.period[i]),
                num(m.lle[i], ".4f"),
            ]
        )
    return Table(
        "critical_values", "Critical values (boundaries of the stable intervals)", header, rows
    )


def _values_text(values: np.ndarray, limit: int = 12) -> str:
    shown = ", ".join(f"{v:.6g}" for v in values[:limit])
    return shown + (f", … ({values.size - limit} more)" if values.size > limit else "")


def indicator_table(lines: list[LineData]) -> Table:
    """Per line: how often the two chaos indicators agree (the motion class, from the LLE and
    the period, vs the 0–1 test's K > 0.5), and where they disagree."""
    header = ["line", "points", "agree", "agree %", "chaotic, K <= 0.5", "not chaotic, K > 0.5"]
    rows = []
    for line in lines:
        o = line.order
        ok, off, v = line.zero_one_valid[o], line.indicators_disagree[o], line.values[o]
        by_class = line.chaotic[o]
        n = int(np.count_nonzero(ok))
        agree = n - int(np.count_nonzero(off))
        rows.append(
            [
                line.label,
                str(n),
                str(agree),
                num(100.0 * agree / n if n else np.nan, ".1f"),
                _values_text(v[off & by_class]),
                _values_text(v[off & ~by_class]),
            ]
        )
    return Table(
        "indicators",
        "Chaos indicators: motion class (no period, LLE > tolerance) vs the 0–1 test (K > 0.5)",
        header,
        rows,
    )


def _spans_text(values: np.ndarray, mask: np.ndarray) -> str:
    """'a–b; c–d': the first and last value of each run of ``mask`` along sorted values."""
    o = np.argsort(values, kind="stable")
    v, m = values[o], np.asarray(mask, bool)[o]
    runs, start = [], None
    for i, flag in enumerate(m):
        if flag and start is None:
            start = i
        if start is not None and (not flag or i == m.size - 1):
            stop = i if flag else i - 1
            runs.append(f"{v[start]:.4g}–{v[stop]:.4g}")
            start = None
    return "; ".join(runs) or "none"


def map_table(maps: list[MapData]) -> Table:
    """Per map row: the cells of each kind and the chaotic ranges of the swept parameter."""
    header = [
        "map",
        "row value",
        "periodic",
        "quasi-periodic",
        "chaotic",
        "failed",
        "chaotic ranges",
    ]
    rows = []
    for m in maps:
        for i, r in enumerate(m.row_values):
            line = m.row(i)
            done = line.done
            counts = [
                int(np.count_nonzero(done & (line.motion == code)))
                for code in (PERIODIC, QUASI_PERIODIC, CHAOTIC)
            ]
            rows.append(
                [
                    m.name,
                    f"{m.row_parameter} = {r:.6g}",
                    *map(str, counts),
                    str(int(np.count_nonzero(line.failed))),
                    _spans_text(line.values, line.chaotic),
                ]
            )
    return Table("map", "Two-parameter map: motion per row", header, rows)


#: how the events table names each kind
EVENT_NAMES = {
    "jump": "jump",
    "hysteresis": "hysteresis",
    "period_doubling": "period doubling",
    "grazing": "grazing",
    "chaos_onset": "chaos onset",
    "chaos_end": "chaos end",
}


def event_table(events: EventTable) -> Table:
    """Bifurcation events along each sweep line: kind, location (the bracket's middle), the
    bracket, what changes, the bisection's kernel calls."""
    p = events.parameter
    header = ["line", "event", p, f"{p} low", f"{p} high", "what changes", "calls", "located"]
    rows = []
    for e in events.events:
        rows.append(
            [
                e.line,
                EVENT_NAMES.get(e.kind, e.kind),
                num(e.value, ".5g"),
                num(e.lower, ".6g"),
                num(e.upper, ".6g"),
                e.detail,
                str(e.evaluations),
                "yes" if e.located else "no",
            ]
        )
    tol = ", ".join(f"{k}: {v:.3g}" for k, v in events.tolerance.items())
    title = f"Bifurcation events along each sweep line (located to: {tol})"
    return Table("events", title, header, rows)


def _relative(value: float, measured: float) -> str:
    if not np.isfinite(value) or measured == 0.0:
        return "-"
    return f"{100.0 * (value - measured) / measured:+.1f} %"


def comparison_table(lines: list[LineData], comparison: dict) -> Table:
    """The study's RMS (and mean |·|) of ``comparison["observable"]`` per row beside the
    measured and the reference model's values, with the relative errors (value − measured) /
    measured. ``comparison`` is the resolved ``comparison:`` section as YAML data."""
    obs = comparison["observable"]
    abs_obs = comparison.get("mean_abs_observable")
    ref_label = comparison.get("reference_label", "reference model")
    header = ["case", "value", "measured", ref_label, "error", "RMS", "error"]
    if abs_obs:
        header += ["mean |·|", "error"]
    rows = []
    for row in comparison["rows"]:
        line = next(
            (ln for ln in lines if ln.case == row["case"] and ln.direction != "backward"), None
        )
        measured = float(row["measured"])
        ref = row.get("reference_model")
        ref_text = (
            [num(ref, ".4g"), _relative(float(ref), measured)] if ref is not None else ["-", "-"]
        )
        if line is None:
            rows.append([row["case"], "-", num(measured, ".4g"), *ref_text, "not run", "-"])
            continue
        at = row.get("at")
        k = 0 if at is None else int(np.argmin(np.abs(line.values - float(at))))
        done = bool(line.done[k])
        rms = float(line.rms[k, line.observable.index(obs)]) if done else float("nan")
        cells = [row["case"], num(float(line.values[k]), ".4g"), num(measured, ".4g"), *ref_text]
        cells += [num(rms, ".4g") if done else "pending", _relative(rms, measured)]
        if abs_obs:
            mean_abs = float(line.rms[k, line.observable.index(abs_obs)]) ** 2 if done else np.nan
            cells += [num(mean_abs, ".4g") if done else "pending", _relative(mean_abs, measured)]
        rows.append(cells)
    return Table("comparison", comparison.get("title", "Comparison"), header, rows)


def store_tables(
    lines: list[LineData],
    sto: StochasticRecord | None,
    maps: list[MapData] | None = None,
    events: EventTable | None = None,
    comparison: dict | None = None,
) -> list[Table]:
    """Every table that fits a store, in display order."""
    tables = []
    if comparison is not None and lines:
        tables.append(comparison_table(lines, comparison))
    if sto is not None:
        tables += [stochastic_table(sto), critical_variance_table(sto)]
        curve = critical_curve_table(sto)
        tables += ([curve] if curve is not None else []) + [critical_values_table(sto)]
    if lines:
        tables.append(interval_table(lines))
        if any(line.zero_one_test for line in lines):
            tables.append(indicator_table([ln for ln in lines if ln.zero_one_test]))
    if events is not None:
        tables.append(event_table(events))
    if maps:
        tables.append(map_table(maps))
    return tables


def format_table(table: Table, as_csv: bool = False) -> str:
    """Markdown (with the title as a heading) or CSV text of one table, ending with a newline."""
    if as_csv:
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(table.header)
        w.writerows(table.rows)
        return buf.getvalue()
    lines = [
        f"### {table.title}",
        "",
        "| " + " | ".join(table.header) + " |",
        "|" + "|".join("---" for _ in table.header) + "|",
    ]
    lines += ["| " + " | ".join(r) + " |" for r in table.rows]
    return "\n".join(lines) + "\n"
