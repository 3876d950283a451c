"""``bifurcation``: Poincaré samples vs the swept parameter, with the largest Lyapunov exponent.

Top panel: stroboscopic samples of one observable vs the parameter (one file per observable:
``bifurcation.<fmt>`` for the first, ``bifurcation_<observable>.<fmt>`` for the others).
Bottom panel (when the store has Lyapunov exponents): ``lyapunov[:, 0]`` vs the parameter with
the LLE = 0 line.  Chaotic ranges are shaded in both panels, failed points are marked with red
crosses at the bottom and counted in the title.
"""

from __future__ import annotations

from pathlib import Path

import h5py
from matplotlib.figure import Figure

from gearsweep.plot._common import (
    Sweep,
    direction_handles,
    dot_size,
    finish,
    line_style,
    mark_failed,
    new_figure,
    read_sweep,
    safe_filename,
    save_figure,
    set_xrange,
    shade_chaos,
    style,
    with_units,
)

LLE_LABEL = r"$\lambda_1$ (LLE)"


def n_observables(sweep: Sweep) -> int:
    return max((d.n_poincare_obs for d in sweep.directions), default=0)


def has_lyapunov(sweep: Sweep) -> bool:
    return any(d.n_lyapunov > 0 for d in sweep.directions)


def figure(sweep: Sweep, index: int = 0) -> Figure:
    """The bifurcation figure of observable ``index`` (not saved)."""
    with style():
        fig = new_figure()
        with_lle = has_lyapunov(sweep)
        if with_lle:
            ax_bif, ax_lle = fig.subplots(
                2, 1, sharex=True, gridspec_kw={"height_ratios": [2.2, 1.0]}
            )
            axes = [ax_bif, ax_lle]
        else:
            ax_bif = fig.subplots(1, 1)
            ax_lle = None
            axes = [ax_bif]

        handles = direction_handles(sweep, marker="o")
        handles += shade_chaos(axes, sweep)

        multi = len(sweep.directions) > 1
        size = dot_size(sweep)
        for rank, d in enumerate(sweep.directions):
            if index >= d.n_poincare_obs:
                continue
            x, y = d.poincare_samples(index)
            # later directions are drawn smaller on top, so coinciding attractors stay visible
            ms = size if rank == 0 or not multi else 0.55 * size
            ax_bif.plot(
                x,
                y,
                ls="none",
                marker="o",
                ms=ms,
                mew=0,
                color=d.color,
                alpha=0.8,
                rasterized=True,
                zorder=2,
            )
        ax_bif.set_ylabel(sweep.observable_label(index))

        if ax_lle is not None:
            units = next((d.lyapunov_units for d in sweep.directions if d.lyapunov_units), None)
            for d in sweep.directions:
                if d.n_lyapunov == 0:
                    continue
                ax_lle.plot(
                    *d.line(d.lyapunov, 0),
                    "-",
                    color=d.color,
                    alpha=0.9,
                    zorder=3,
                    **line_style(d.n),
                )
            ax_lle.axhline(0.0, color="0.25", lw=0.8, ls="--", zorder=2)
            ax_lle.set_ylabel(with_units(LLE_LABEL, units))
            ax_bif.tick_params(labelbottom=False)

        bottom = axes[-1]
        handles += mark_failed(bottom, sweep)
        bottom.set_xlabel(sweep.xlabel)
        set_xrange(bottom, sweep)
        finish(fig, sweep, handles)
    return fig


def render(store: h5py.File, out_dir: Path, fmt: str) -> list[Path]:
    """Write ``bifurcation.<fmt>`` (+ one per further observable); [] when the store has no
    sweep with Poincaré samples."""
    sweep = read_sweep(store)
    if sweep is None:
        return []
    paths = []
    used: set[str] = set()
    for i in range(n_observables(sweep)):
        stem = "bifurcation" if i == 0 else f"bifurcation_{safe_filename(sweep.observable_name(i))}"
        while stem in used:
            stem += f"_{i}"
        used.add(stem)
        fig = figure(sweep, i)
        paths.append(save_figure(fig, out_dir, stem, fmt))
    return paths
