"""``bifurcation_classes``: Poincaré samples vs the swept parameter, coloured by motion class,
one panel per sweep line.

The panels are stacked with a shared parameter axis and a shared sample axis, at most
:data:`MAX_PANELS` to a figure (more lines: further files). Each point's samples take the
colour of its motion class (period-1, -2, …, quasi-periodic, chaotic, unclassified;
:mod:`gearsweep.plot.motion_classes`); failed points are red crosses at the bottom of their
panel; rows not computed yet are left out. One legend lists the classes present. Files:
``bifurcation_classes.<fmt>`` for the first observable, ``bifurcation_classes_<observable>``
for the others (as :func:`gearsweep.plot.bifurcation.stems`), ``…_part<k>`` for the lines
beyond the first figure's.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from gearsweep.plot.layers import (
    FIGSIZE,
    Sweep,
    dot_size,
    figure_legend,
    legend_columns,
    mark_diverged,
    mark_failed,
    new_figure,
    robust_ylim,
    safe_filename,
    save_figure,
    set_xrange,
    style,
    sweep_poincare_values,
)
from gearsweep.plot.motion_classes import class_handles, key_color, legend_order, line_keys
from gearsweep.store import LineData, StoreReader

#: at most this many panels (lines) in one figure
MAX_PANELS = 6
#: height of one panel (at least), of all panels (at least) and of the title and legend, inches
PANEL_IN = 1.45
PANELS_IN = 4.0
FRAME_IN = 1.5
STEM = "bifurcation_classes"


def class_dots(ax, line: LineData, index: int, ms: float) -> list[int]:
    """The Poincaré samples of observable ``index`` of one line, one ``plot`` per class
    (gid ``class <key>``), classes in legend order; returns the keys drawn."""
    keys = line_keys(line)
    if line.poincare.shape[1] == 0 or index >= line.poincare.shape[2]:
        return []
    drawn = []
    for key in legend_order(keys[keys > 0].tolist() + keys[keys < -1].tolist()):
        rows = keys == key
        y = np.asarray(line.poincare[rows, :, index], dtype=float)
        x = np.broadcast_to(line.values[rows, None], y.shape)
        keep = np.isfinite(y) & np.isfinite(x)
        if not keep.any():
            continue
        ax.plot(
            x[keep],
            y[keep],
            ls="none",
            marker="o",
            ms=ms,
            mew=0,
            color=key_color(key),
            alpha=0.85,
            rasterized=True,
            zorder=2,
            gid=f"class {key}",
        )
        drawn.append(key)
    return drawn


def figure(sweep: Sweep, index: int = 0, lines: list[LineData] | None = None) -> Figure:
    """The class-coloured bifurcation figure of observable ``index`` (not saved).

    Parameters
    ----------
    sweep : the store's sweep lines (:meth:`Sweep.read`)
    index : observable, a column of the lines' ``poincare`` (n, samples, n_obs)
    lines : the lines to draw, one panel each (default: all of ``sweep``; at most
        :data:`MAX_PANELS` make a readable figure)

    Returns
    -------
    the figure; ``fig.axes[i]`` is the panel of ``lines[i]``
    """
    lines = list(sweep.lines if lines is None else lines)
    n = max(len(lines), 1)
    with style():
        fig = new_figure((FIGSIZE[0], FRAME_IN + max(PANEL_IN * n, PANELS_IN)))
        axes = list(fig.subplots(n, 1, sharex=True, sharey=True, squeeze=False)[:, 0])
        ms = dot_size(sweep)
        keys: list[int] = []
        failed: list = []
        n_failed = 0
        for ax, line in zip(axes, lines, strict=False):
            keys += class_dots(ax, line, index, ms)
            ax.set_title(line.label, loc="left", fontsize="medium")
        # after every panel has its data: the bulk of the samples (shared y), then room for the
        # failed markers, made once
        robust_ylim(axes, sweep_poincare_values(lines, index))
        base = axes[0].get_ylim()
        diverged: list = []
        n_diverged = 0
        for ax, line in zip(axes, lines, strict=False):
            if line.failed.any():
                failed = mark_failed(ax, line.values[line.failed])
                n_failed += int(line.failed.sum())
                ax.set_ylim(base)
            if line.diverged.any():  # unbounded responses: triangles along the top
                diverged = mark_diverged(ax, line.values[line.diverged])
                n_diverged += int(line.diverged.sum())
        if n_failed:
            lo, hi = base
            axes[0].set_ylim(lo - 0.07 * (hi - lo), hi)
        for ax in axes[:-1]:
            ax.tick_params(labelbottom=False)
        axes[-1].set_xlabel(sweep.xlabel)
        set_xrange(axes[-1], np.concatenate([ln.values for ln in lines]) if lines else None)
        fig.supylabel(sweep.observable_label(index), fontsize=10)
        fig.suptitle(f"{sweep.title()}\nPoincaré samples by motion class")
        handles = class_handles(keys, marker="o", ms=5)
        if failed:  # one entry for the crosses of every panel
            failed[0].set_label(f"failed ({n_failed})")
            handles += failed[:1]
        if diverged:
            diverged[0].set_label(f"diverged ({n_diverged})")
            handles += diverged[:1]
        ncols = len(handles) if len(handles) <= 6 else -(-len(handles) // 2)
        figure_legend(fig, handles, legend_columns(fig, [h.get_label() for h in handles], ncols))
    return fig


def stems(sweep: Sweep) -> list[str]:
    """File stems, one per observable with Poincaré samples."""
    out: list[str] = []
    for i in range(sweep.n_poincare):
        stem = STEM if i == 0 else f"{STEM}_{safe_filename(sweep.observable_name(i))}"
        while stem in out:
            stem += f"_{i}"
        out.append(stem)
    return out


def chunks(lines: list[LineData], size: int = MAX_PANELS) -> list[list[LineData]]:
    """The lines in figures of at most ``size`` panels, as evenly filled as possible."""
    if not lines:
        return []
    parts = -(-len(lines) // size)
    per = -(-len(lines) // parts)
    return [lines[i : i + per] for i in range(0, len(lines), per)]


def render(reader: StoreReader, out_dir: Path, fmt: str) -> list[Path]:
    """Write ``bifurcation_classes.<fmt>`` (+ one per further observable, + ``_part<k>`` for
    lines beyond :data:`MAX_PANELS`); [] when the store has no line with Poincaré samples."""
    sweep = Sweep.read(reader)
    if sweep is None:
        return []
    paths = []
    for i, stem in enumerate(stems(sweep)):
        for k, part in enumerate(chunks(sweep.lines), start=1):
            name = stem if k == 1 else f"{stem}_part{k}"
            paths.append(save_figure(figure(sweep, i, part), out_dir, name, fmt))
    return paths
