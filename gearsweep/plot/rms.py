"""``rms``: RMS of each observable vs the swept parameter, one panel per observable.

Every sweep line is a curve on the same axes: forward and backward overlaid (amplitude vs
parameter curves of both continuation directions), and the cases of a study with
``sweep.cases`` (e.g. several damping ratios) too, one colour per case with its backward
line lighter and dashed; the legend names case and direction (:attr:`LineData.label`).
Chaotic ranges are shaded in every panel, failed points marked at the bottom; rows not
computed yet are left out (gaps in the lines).
"""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure

from gearsweep.plot.layers import (
    FIGSIZE,
    Sweep,
    finish_sweep,
    line_handles,
    new_figure,
    plot_rows,
    robust_ylim,
    row_series,
    save_figure,
    shade,
    style,
    sweep_chaos,
    with_units,
)
from gearsweep.store import StoreReader


def figure(sweep: Sweep) -> Figure:
    """The RMS figure (not saved): one panel per column of the lines' ``rms`` (n, n_obs)."""
    n_obs = sweep.n_rms
    height = FIGSIZE[1] if n_obs <= 3 else 2.0 * n_obs
    with style():
        fig = new_figure((FIGSIZE[0], height))
        axes = list(fig.subplots(n_obs, 1, sharex=True, squeeze=False)[:, 0])
        handles = line_handles(sweep) + shade(axes, sweep_chaos(sweep))
        for i, ax in enumerate(axes):
            plot_rows(ax, sweep, lambda ln, i=i: ln.rms[:, i] if i < ln.rms.shape[1] else None)
            robust_ylim(
                ax, [row_series(ln, ln.rms[:, i])[1] for ln in sweep.lines if i < ln.rms.shape[1]]
            )
            label = f"RMS {sweep.observable_symbol(i)}"
            ax.set_ylabel(with_units(label, sweep.observable_unit(i)))
            ax.set_title(sweep.observable_label(i, units=False), loc="left", fontsize="medium")
            if ax is not axes[-1]:
                ax.tick_params(labelbottom=False)
        finish_sweep(fig, axes[-1], sweep, handles)
    return fig


def render(reader: StoreReader, out_dir: Path, fmt: str) -> list[Path]:
    """Write ``rms.<fmt>``; [] when the store has no sweep line with RMS values."""
    sweep = Sweep.read(reader)
    if sweep is None or sweep.n_rms == 0:
        return []
    return [save_figure(figure(sweep), out_dir, "rms", fmt)]
