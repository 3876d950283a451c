"""``rms``: RMS of each observable vs the swept parameter, one panel per observable."""

from __future__ import annotations

from pathlib import Path

import h5py
from matplotlib.figure import Figure

from gearsweep.plot._common import (
    FIGSIZE,
    Sweep,
    direction_handles,
    finish,
    line_style,
    mark_failed,
    new_figure,
    read_sweep,
    save_figure,
    set_xrange,
    shade_chaos,
    style,
)


def n_observables(sweep: Sweep) -> int:
    return max((d.n_rms_obs for d in sweep.directions), default=0)


def figure(sweep: Sweep) -> Figure:
    """The RMS figure (not saved)."""
    n_obs = n_observables(sweep)
    height = FIGSIZE[1] if n_obs <= 3 else 2.0 * n_obs
    with style():
        fig = new_figure((FIGSIZE[0], height))
        axes = list(fig.subplots(n_obs, 1, sharex=True, squeeze=False)[:, 0])
        handles = direction_handles(sweep, marker="o")
        handles += shade_chaos(axes, sweep)
        for i, ax in enumerate(axes):
            for d in sweep.directions:
                if i >= d.n_rms_obs:
                    continue
                ax.plot(
                    *d.line(d.rms, i),
                    "-",
                    color=d.color,
                    alpha=0.9,
                    zorder=3,
                    **line_style(d.n),
                )
            ax.set_ylabel(f"RMS {sweep.observable_symbol(i)}")
            ax.set_title(sweep.observable_label(i), loc="left", fontsize="medium")
            if ax is not axes[-1]:
                ax.tick_params(labelbottom=False)
        handles += mark_failed(axes[-1], sweep)
        axes[-1].set_xlabel(sweep.xlabel)
        set_xrange(axes[-1], sweep)
        finish(fig, sweep, handles)
    return fig


def render(store: h5py.File, out_dir: Path, fmt: str) -> list[Path]:
    """Write ``rms.<fmt>``; [] when the store has no sweep with RMS values."""
    sweep = read_sweep(store)
    if sweep is None or n_observables(sweep) == 0:
        return []
    return [save_figure(figure(sweep), out_dir, "rms", fmt)]
