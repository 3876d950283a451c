"""``chaotic_index``: heat map of the chaotic index R(μ, σ²) of a stochastic study, in percent.

One panel per method that ran: Monte Carlo (R over the valid draws, with its Clopper-Pearson
interval) and the quadrature over the LLE map corrected by its verification draws (with that
estimate's interval). Values are written in the cells for grids up to 12 x 12, with the
interval for grids up to 36 cells.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib import colors as mcolors
from matplotlib.figure import Figure

from gearsweep.plot.layers import (
    fmt_percent,
    fmt_value,
    mean_label,
    new_figure,
    pick_indices,
    render_stochastic,
    stochastic_title,
    style,
    variance_label,
)
from gearsweep.records import StochasticRecord
from gearsweep.store import StoreReader

CMAP = "magma_r"
MAX_ANNOTATED = 12  # cells are annotated up to this many rows and columns
MAX_INTERVALS = 36  # … with their interval up to this many cells


@dataclass
class CellAxis:
    """How one grid (means or variances) is laid out on a heat-map axis.

    ``mode`` is "linear" (evenly spaced values), "log" (positive, evenly spaced in log) or
    "index" (anything else: equal cells at 0, 1, … labelled with the values).
    """

    mode: str
    edges: np.ndarray
    centres: np.ndarray
    values: np.ndarray

    @classmethod
    def of(cls, values: np.ndarray) -> CellAxis:
        v = np.asarray(values, dtype=float)
        n = v.size
        if n >= 2 and np.all(np.isfinite(v)) and np.all(np.diff(v) > 0):
            d = np.diff(v)
            if np.allclose(d, d[0], rtol=1e-3, atol=0.0):
                edges = np.concatenate([[v[0] - d[0] / 2], v[:-1] + d / 2, [v[-1] + d[-1] / 2]])
                return cls("linear", edges, v.copy(), v)
            if n >= 3 and v[0] > 0:
                lv = np.log(v)
                ld = np.diff(lv)
                if np.allclose(ld, ld[0], rtol=1e-3, atol=0.0):
                    le = np.concatenate(
                        [[lv[0] - ld[0] / 2], lv[:-1] + ld / 2, [lv[-1] + ld[-1] / 2]]
                    )
                    return cls("log", np.exp(le), v.copy(), v)
        idx = np.arange(n, dtype=float)
        return cls("index", np.arange(n + 1, dtype=float) - 0.5, idx, v)

    def apply(self, ax, which: str) -> None:
        """Scale, limits and ticks of ``ax``'s ``which`` ("x" or "y") axis."""
        set_scale = ax.set_xscale if which == "x" else ax.set_yscale
        set_lim = ax.set_xlim if which == "x" else ax.set_ylim
        set_ticks = ax.set_xticks if which == "x" else ax.set_yticks
        set_scale("log" if self.mode == "log" else "linear")
        set_lim(self.edges[0], self.edges[-1])
        n = self.values.size
        if self.mode == "index" or n <= MAX_ANNOTATED:
            pick = pick_indices(n, MAX_ANNOTATED)
            set_ticks(self.centres[pick], [fmt_value(x) for x in self.values[pick]])
            if which == "x" and n > 6:
                ax.tick_params(axis="x", labelrotation=45)
            if self.mode == "log":  # no extra minor-tick labels between the cells
                (ax.xaxis if which == "x" else ax.yaxis).set_minor_formatter("")


@dataclass
class Panel:
    """One heat map: R (m, v) in percent, its interval (m, v, 2) or None, the method and the
    name of the interval (for the title)."""

    r: np.ndarray
    ci: np.ndarray | None
    method: str
    interval: str


def panels(rec: StochasticRecord) -> list[Panel]:
    """One panel per method that ran, Monte Carlo first."""
    conf = f"{rec.confidence:.0%} " if np.isfinite(rec.confidence) else ""
    out = []
    if rec.monte_carlo is not None:
        n = f", N = {rec.samples}" if rec.samples else ""
        mc = rec.monte_carlo
        interval = f"{conf}Clopper-Pearson interval"
        out.append(Panel(mc.chaotic_index, mc.chaotic_index_ci, f"Monte Carlo{n}", interval))
    if rec.quadrature is not None:
        q = rec.quadrature
        method = "quadrature + verification draws"
        out.append(Panel(q.chaotic_index, q.chaotic_index_ci, method, f"{conf}interval"))
    return out


def _text_color(rgba) -> str:
    r, g, b = mcolors.to_rgb(rgba)
    return "black" if 0.299 * r + 0.587 * g + 0.114 * b > 0.5 else "white"


def _annotate(ax, xa: CellAxis, ya: CellAxis, panel: Panel, cmap, norm) -> None:
    """R (and its interval on small grids) written in every cell."""
    r = np.asarray(panel.r, dtype=float)
    m, v = r.shape
    size = 7.5 if max(m, v) <= 8 else 6.0
    with_ci = panel.ci is not None and m * v <= MAX_INTERVALS
    for i in range(m):
        for j in range(v):
            val = r[i, j]
            text = fmt_percent(val)
            color = _text_color(cmap(norm(val))) if np.isfinite(val) else "0.3"
            lo, hi = panel.ci[i, j] if with_ci else (np.nan, np.nan)
            if np.isfinite(lo) and np.isfinite(hi) and hi > lo:  # not an exact value
                text = f"{text}\n[{fmt_percent(lo)}, {fmt_percent(hi)}]"
            ax.text(
                xa.centres[i],
                ya.centres[j],
                text,
                ha="center",
                va="center",
                color=color,
                fontsize=size if "\n" not in text else size - 1,
                linespacing=1.0,
            )


def _heat(ax, rec: StochasticRecord, panel: Panel, norm):
    xa, ya = CellAxis.of(rec.mean), CellAxis.of(rec.variance)
    data = np.ma.masked_invalid(np.asarray(panel.r, dtype=float).T)  # rows = variances
    cmap = matplotlib.colormaps[CMAP]
    mesh = ax.pcolormesh(xa.edges, ya.edges, data, cmap=cmap, norm=norm, shading="flat")
    ax.set_facecolor("0.85")  # NaN cells
    ax.grid(False)
    xa.apply(ax, "x")
    ya.apply(ax, "y")
    annotated = rec.mean.size <= MAX_ANNOTATED and rec.variance.size <= MAX_ANNOTATED
    if annotated:
        _annotate(ax, xa, ya, panel, cmap, norm)
    title = f"R ({panel.method}"
    if annotated and panel.ci is not None and rec.mean.size * rec.variance.size <= MAX_INTERVALS:
        title += f"; {panel.interval}"  # named where shown
    ax.set_title(title + ")", loc="left", fontsize="medium")
    ax.set_xlabel(mean_label(rec))
    return mesh


def has_index(rec: StochasticRecord) -> bool:
    return bool(panels(rec)) and rec.mean.size > 0 and rec.variance.size > 0


def figure(rec: StochasticRecord, study: str = "", model: str = "") -> Figure:
    """Heat map(s) of R(μ, σ²) in percent, one per method (not saved)."""
    shown = panels(rec)
    finite = np.concatenate([np.ravel(p.r[np.isfinite(p.r)]) for p in shown])
    vmax = max(float(finite.max()) if finite.size else 0.0, 1.0)
    norm = mcolors.PowerNorm(gamma=0.5, vmin=0.0, vmax=vmax)
    width = 7.0 if len(shown) == 1 else 11.5
    with style():
        fig = new_figure((width, 5.4))
        axes = list(fig.subplots(1, len(shown), squeeze=False, sharey=True)[0])
        meshes = [_heat(ax, rec, p, norm) for ax, p in zip(axes, shown, strict=True)]
        axes[0].set_ylabel(variance_label(rec))
        for ax in axes[1:]:
            ax.tick_params(labelleft=False)
        cbar = fig.colorbar(meshes[-1], ax=axes, shrink=0.95, pad=0.02)
        cbar.set_label("R (%)")
        cbar.ax.grid(False)
        fig.suptitle(stochastic_title(rec, study, model, head="chaotic index R(μ, σ²): "))
    return fig


def render(reader: StoreReader, out_dir: Path, fmt: str) -> list[Path]:
    """Write ``chaotic_index.<fmt>``; [] without an R(μ, σ²) grid."""
    return render_stochastic(reader, out_dir, fmt, "chaotic_index", has_index, figure)
