"""``bifurcation``: Poincaré samples vs the swept parameter, with the largest Lyapunov exponent.

Top panel: stroboscopic samples of one observable vs the parameter (one file per observable:
``bifurcation.<fmt>`` for the first, ``bifurcation_<observable>.<fmt>`` for the others).
Bottom panel (when the store has Lyapunov exponents): λ1 vs the parameter with the LLE = 0
line. Chaotic ranges are shaded in both panels, failed points are marked with red crosses at
the bottom and counted in the title; rows not computed yet (a partial store) are left out.
"""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure

from gearsweep.plot.layers import (
    Sweep,
    finish_sweep,
    line_handles,
    new_figure,
    plot_rows,
    poincare_dots,
    safe_filename,
    save_figure,
    shade,
    style,
    sweep_chaos,
)
from gearsweep.store import StoreReader


def figure(sweep: Sweep, index: int = 0) -> Figure:
    """The bifurcation figure of observable ``index`` (not saved).

    Parameters
    ----------
    sweep : the store's sweep lines (:meth:`Sweep.read`)
    index : observable, a column of the lines' ``poincare`` (n, samples, n_obs)
    """
    with style():
        fig = new_figure()
        if sweep.has_lyapunov:
            ax_bif, ax_lle = fig.subplots(
                2, 1, sharex=True, gridspec_kw={"height_ratios": [2.2, 1.0]}
            )
            axes = [ax_bif, ax_lle]
        else:
            ax_bif, ax_lle = fig.subplots(1, 1), None
            axes = [ax_bif]
        handles = line_handles(sweep) + shade(axes, sweep_chaos(sweep))
        poincare_dots(ax_bif, sweep, index)
        ax_bif.set_ylabel(sweep.observable_label(index))
        if ax_lle is not None:
            plot_rows(ax_lle, sweep, lambda ln: ln.lle if ln.lyapunov.shape[1] else None)
            ax_lle.axhline(0.0, color="0.25", lw=0.8, ls="--", zorder=2)
            ax_lle.set_ylabel(sweep.lle_label())
            ax_bif.tick_params(labelbottom=False)
        finish_sweep(fig, axes[-1], sweep, handles)
    return fig


def stems(sweep: Sweep) -> list[str]:
    """File stems, one per observable with Poincaré samples."""
    out: list[str] = []
    for i in range(sweep.n_poincare):
        stem = "bifurcation" if i == 0 else f"bifurcation_{safe_filename(sweep.observable_name(i))}"
        while stem in out:
            stem += f"_{i}"
        out.append(stem)
    return out


def render(reader: StoreReader, out_dir: Path, fmt: str) -> list[Path]:
    """Write ``bifurcation.<fmt>`` (+ one per further observable); [] when the store has no
    sweep line with Poincaré samples."""
    sweep = Sweep.read(reader)
    if sweep is None:
        return []
    return [
        save_figure(figure(sweep, i), out_dir, stem, fmt) for i, stem in enumerate(stems(sweep))
    ]
