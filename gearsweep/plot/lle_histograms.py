"""``lle_histograms``: histograms of the Monte Carlo LLE draws per (μ, σ²) cell.

A grid of at most 8 x 8 histograms (evenly spaced rows and columns of larger grids). Each bar
is split by the stored motion class of its draws: chaotic draws (no period and LLE above the
tolerance, :func:`~gearsweep.analysis.classify.is_chaotic`) on top of the others, so that the
chaotic share of a bar is what R counts. Each cell's title gives its R and E[LLE]; failed
draws and draws outside the parameter's valid range are left out, as R leaves them out.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from gearsweep.analysis.classify import is_chaotic
from gearsweep.plot.layers import (
    CHAOS_RULE,
    LLE_LABEL,
    figure_legend,
    fmt_lle,
    fmt_percent,
    fmt_value,
    new_figure,
    no_data_text,
    parameter_text,
    pick_indices,
    plural,
    render_stochastic,
    stochastic_title,
    style,
    with_units,
)
from gearsweep.records import MonteCarloRecord, StochasticRecord
from gearsweep.solvers.status import OK
from gearsweep.store import StoreReader

OTHER_COLOR = "#6b8fc4"  # draws that are not chaotic
CHAOTIC_COLOR = "#8e44ad"
MAX_HIST = 8  # at most this many histogram rows and columns
N_BINS = 30


def has_samples(rec: StochasticRecord) -> bool:
    mc = rec.monte_carlo
    return mc is not None and mc.sample_lle.ndim == 3 and min(mc.sample_lle.shape) > 0


def draws(mc: MonteCarloRecord, i: int, j: int) -> tuple[np.ndarray, np.ndarray]:
    """(LLE, chaotic) of the valid draws of cell (i, j): computed and inside the range."""
    lle = np.asarray(mc.sample_lle[i, j], dtype=float)
    valid = (np.asarray(mc.sample_status[i, j]) == OK) & np.isfinite(lle)
    return lle[valid], np.asarray(is_chaotic(mc.sample_motion[i, j]))[valid]


def bin_edges(mc: MonteCarloRecord, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """Common bins over the shown cells' valid draws and LLE = 0, one edge on 0."""
    shown = [draws(mc, i, j)[0] for i in rows for j in cols]
    x = np.concatenate(shown) if shown else np.empty(0)
    lo, hi = (float(x.min()), float(x.max())) if x.size else (-1.0, 1.0)
    lo, hi = min(lo, 0.0), max(hi, 0.0)
    if hi <= lo:
        pad = max(abs(lo), 1e-3) * 0.1
        lo, hi = lo - pad, hi + pad
    pad = 0.03 * (hi - lo)
    edges = np.linspace(lo - pad, hi + pad, N_BINS + 1)
    k = int(np.argmin(np.abs(edges)))
    if 0 < k < edges.size - 1:
        edges[k] = 0.0
    return edges


def _cell(ax, rec: StochasticRecord, i: int, j: int, edges: np.ndarray, head: str) -> None:
    """One histogram: stacked counts of the other and the chaotic draws of cell (i, j),
    titled ``head`` over its R and E[LLE]."""
    mc = rec.monte_carlo
    x, chaotic = draws(mc, i, j)
    other, _ = np.histogram(x[~chaotic], bins=edges)
    chaos, _ = np.histogram(x[chaotic], bins=edges)
    left, width = edges[:-1], np.diff(edges)
    ax.grid(False)
    ax.bar(left, other, width=width, align="edge", color=OTHER_COLOR, lw=0)
    ax.bar(left, chaos, width=width, bottom=other, align="edge", color=CHAOTIC_COLOR, lw=0)
    ax.axvline(0.0, color="black", lw=0.8, ls="--")
    ax.tick_params(labelleft=False, left=False, labelsize=6.5)
    r = float(mc.chaotic_index[i, j])
    if not np.isfinite(r) and x.size:
        r = 100.0 * float(np.mean(chaotic))
    e = float(mc.lle_mean[i, j])
    if not np.isfinite(e) and x.size:
        e = float(np.mean(x))
    title = f"{head}R = {fmt_percent(r)}%, E[LLE] = {fmt_lle(e)}"
    ax.set_title(title, fontsize=6.5, pad=2)
    if x.size == 0:
        no_data_text(ax, "no samples", fontsize=6.5)


def figure(rec: StochasticRecord, study: str = "", model: str = "") -> Figure:
    """Histograms of the Monte Carlo LLE per (μ, σ²), at most :data:`MAX_HIST` per side."""
    mc = rec.monte_carlo
    rows, cols = pick_indices(rec.mean.size, MAX_HIST), pick_indices(rec.variance.size, MAX_HIST)
    edges = bin_edges(mc, rows, cols)
    nr, nc = rows.size, cols.size
    with style():
        fig = new_figure((max(6.0, 1.45 * nc + 1.3), max(4.0, 1.2 * nr + 1.6)))
        axes = fig.subplots(nr, nc, sharex=True, squeeze=False)
        for a, i in enumerate(rows):
            for b, j in enumerate(cols):
                head = f"σ² = {fmt_value(rec.variance[j])}\n" if a == 0 else ""
                _cell(axes[a, b], rec, i, j, edges, head)
                if b == 0:
                    axes[a, b].set_ylabel(f"μ = {fmt_value(rec.mean[i])}", fontsize=7.5)
        axes[-1, 0].set_xlim(edges[0], edges[-1])
        for ax in axes[-1]:
            ax.tick_params(axis="x", labelrotation=45)
            ax.set_xlabel(with_units(LLE_LABEL, rec.lle_unit), fontsize=7.5, labelpad=1)
        notes = []
        if nr < rec.mean.size or nc < rec.variance.size:
            notes.append(f"{nr} of {rec.mean.size} means × {nc} of {rec.variance.size} variances")
        if mc.n_failed:
            notes.append(f"{plural(mc.n_failed, 'draw')} failed or out of range, left out")
        tail = f" ({'; '.join(notes)})" if notes else ""
        head = f"LLE of the Monte Carlo samples of {parameter_text(rec)}: "
        fig.suptitle(stochastic_title(rec, study, model, head=head, tail=tail))
        handles = [
            Patch(facecolor=OTHER_COLOR, label="not chaotic"),
            Patch(facecolor=CHAOTIC_COLOR, label=f"chaotic ({CHAOS_RULE})"),
            Line2D([], [], color="black", lw=0.8, ls="--", label="LLE = 0"),
        ]
        figure_legend(fig, handles, ncols=3)
    return fig


def render(reader: StoreReader, out_dir: Path, fmt: str) -> list[Path]:
    """Write ``lle_histograms.<fmt>``; [] without Monte Carlo draws."""
    return render_stochastic(reader, out_dir, fmt, "lle_histograms", has_samples, figure)
