"""``bifurcation``: Poincaré samples vs the swept parameter, with the largest Lyapunov exponent
and the motion class of every point.

Top panel: stroboscopic samples of one observable vs the parameter (one file per observable:
``bifurcation.<fmt>`` for the first, ``bifurcation_<observable>.<fmt>`` for the others), one
colour per sweep line (cases overlaid: one colour per case, its backward line lighter and
dashed; legends name case and direction). Middle panel (when the store has Lyapunov
exponents): λ1 vs the parameter with the LLE = 0 line. Bottom: the class strip, one thin row
per line whose cells are the points coloured by motion class (period-k, quasi-periodic,
chaotic …, :mod:`gearsweep.plot.motion_classes`); where the store has the 0–1 test, the points
where the two chaos indicators disagree (chaotic class vs K > 0.5) are ticked in black on the
strip and counted in its legend. Chaotic ranges are shaded in the panels, failed points are
marked with red crosses and counted in the title; rows not computed yet (a partial store) are
left out (white cells in the strip). A store with bifurcation events (``analysis.events``) has
them marked on the top edge of the first observable's panel: one row of markers per line, a
dotted line at each jump and period doubling, hysteresis intervals as a grey bar.

The strip is a child axes of the panel above it (``fig.axes`` holds the panels only; the
strip is :func:`strip_axes`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib import transforms as mtransforms
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from gearsweep.plot.layers import (
    FIGSIZE,
    Sweep,
    cell_edges,
    finish_sweep,
    legend_columns,
    line_handles,
    new_figure,
    plot_rows,
    plural,
    poincare_dots,
    robust_ylim,
    safe_filename,
    save_figure,
    shade,
    style,
    sweep_chaos,
    sweep_poincare_values,
)
from gearsweep.plot.motion_classes import class_handles, disagree, key_color, line_keys
from gearsweep.store import LineData, StoreReader

#: height of one strip row and the gap between the panel above and the strip, inches
STRIP_ROW_IN = 0.16
STRIP_GAP_IN = 0.06
#: the strip's gid (find it with :func:`strip_axes`)
STRIP_GID = "class_strip"
DISAGREE_MARK = {"ls": "none", "marker": "|", "ms": 7.0, "mew": 1.1, "color": "black"}


def disagree_label(n: int) -> str:
    """'LLE and 0–1 disagree: 3 points'."""
    return f"LLE and 0–1 disagree: {plural(n, 'point')}"


def strip_label(line: LineData, sweep: Sweep) -> str:
    """A strip row's label: the direction for one case, 'case, direction' for several."""
    cases = {ln.case for ln in sweep.lines}
    return line.label if len(cases) > 1 else (line.direction or line.name)


def strip_axes(fig: Figure) -> Axes | None:
    """The class strip of a :func:`figure` (a child axes of its lowest panel), or None."""
    for ax in fig.axes:
        for child in ax.child_axes:
            if child.get_gid() == STRIP_GID:
                return child
    return None


def class_strip(fig: Figure, ax: Axes, sweep: Sweep) -> Axes:
    """The class strip under ``ax`` (sharing its x axis): row ``i`` is ``sweep.lines[i]``,
    one cell per row of the line (a ``broken_barh`` collection with gid = the line name, cells
    in ascending parameter order) coloured by :func:`~gearsweep.plot.motion_classes.key_color`.
    Points where LLE and 0–1 test disagree get a black tick; the strip's legend (below its x
    label) lists the classes present and the number of disagreeing points."""
    n_rows = len(sweep.lines)
    height = STRIP_ROW_IN * n_rows
    # bounds: x in axes fractions of ``ax``, y in inches from its bottom (fixed row height)
    y_inches = fig.dpi_scale_trans + mtransforms.ScaledTranslation(0, 0, ax.transAxes)
    trans = mtransforms.blended_transform_factory(ax.transAxes, y_inches)
    strip = ax.inset_axes([0.0, -STRIP_GAP_IN - height, 1.0, height], transform=trans, sharex=ax)
    strip.set_gid(STRIP_GID)
    keys_shown: list[np.ndarray] = []
    n_disagree, any_zero_one = 0, False
    for row, line in enumerate(sweep.lines):
        order = line.order
        keys = line_keys(line)[order]
        edges = cell_edges(line.values)
        cells = list(zip(edges[:-1], np.diff(edges), strict=True))
        strip.broken_barh(
            cells,
            (row + 0.1, 0.8),
            facecolors=[key_color(int(k)) for k in keys],
            edgecolors="none",
            linewidth=0,
            gid=line.name,
            rasterized=len(cells) > 200,
        )
        keys_shown.append(keys)
        if line.zero_one_test:
            any_zero_one = True
            off = disagree(line)
            n_disagree += int(off.sum())
            if off.any():
                xs = line.values[off]
                strip.plot(xs, np.full(xs.shape, row + 0.5), zorder=4, **DISAGREE_MARK)
    strip.set_ylim(n_rows, 0)
    strip.set_yticks(np.arange(n_rows) + 0.5, [strip_label(ln, sweep) for ln in sweep.lines])
    strip.tick_params(axis="y", length=0, labelsize="small")
    strip.grid(False)
    for side in ("top", "right", "left"):
        strip.spines[side].set_visible(False)
    handles = class_handles(np.concatenate(keys_shown))
    if any_zero_one:
        handles.append(Line2D([], [], label=disagree_label(n_disagree), **DISAGREE_MARK))
    ncols = len(handles) if len(handles) <= 6 else -(-len(handles) // 2)
    ncols = legend_columns(fig, [h.get_label() for h in handles], ncols)
    # below the strip's tick labels and x label: an offset of fixed inches under its bottom
    anchor = mtransforms.offset_copy(strip.transAxes, fig=fig, y=-0.42, units="inches")
    strip.legend(
        handles=handles,
        loc="upper center",
        bbox_to_anchor=(0.5, 0.0),
        bbox_transform=anchor,
        ncols=ncols,
        frameon=False,
        handlelength=1.1,
        handletextpad=0.5,
        columnspacing=1.1,
        borderaxespad=0.0,
    )
    return strip


#: marker of each event kind on the top edge of the bifurcation panel (analysis.events)
EVENT_MARKS = {
    "jump": ("v", "jump"),
    "period_doubling": ("D", "period doubling"),
    "grazing": ("|", "grazing"),
    "chaos_onset": (">", "chaos onset"),
    "chaos_end": ("<", "chaos end"),
}
#: height of one row of event marks, in axes fraction of the bifurcation panel
EVENT_ROW = 0.035


def event_marks(ax: Axes, sweep: Sweep) -> list:
    """Mark the bifurcation events of the figure's lines on the top edge of ``ax``: one row
    per line (its colour), one marker per kind, a thin dotted line down the panel at each
    jump and period doubling; hysteresis intervals as a grey bar above the rows. Returns the
    legend entries of the kinds present."""
    if sweep.events is None or not sweep.events.events:
        return []
    trans = mtransforms.blended_transform_factory(ax.transData, ax.transAxes)
    kinds: set[str] = set()
    names = [ln.name for ln in sweep.lines]
    for e in sweep.events.events:
        if e.kind == "hysteresis":
            ax.plot(
                [e.lower, e.upper],
                [0.985, 0.985],
                transform=trans,
                color="0.35",
                lw=3.0,
                solid_capstyle="butt",
                zorder=6,
                clip_on=False,
            )
            kinds.add(e.kind)
            continue
        if e.line not in names or e.kind not in EVENT_MARKS:
            continue
        row = names.index(e.line)
        y = 0.95 - EVENT_ROW * row
        marker, _ = EVENT_MARKS[e.kind]
        edge = sweep.colors[row] if marker == "|" else "black"
        ax.plot(
            [e.value],
            [y],
            transform=trans,
            ls="none",
            marker=marker,
            ms=5.5,
            mfc=sweep.colors[row],
            mec=edge,
            mew=0.5 if marker != "|" else 1.2,
            zorder=7,
            clip_on=False,
        )
        if e.kind in ("jump", "period_doubling"):
            ax.axvline(e.value, color=sweep.colors[row], lw=0.6, ls=":", zorder=1)
        kinds.add(e.kind)
    handles = [
        Line2D([], [], ls="none", marker=m, ms=5.5, mfc="white", mec="black", mew=0.6, label=t)
        for k, (m, t) in EVENT_MARKS.items()
        if k in kinds
    ]
    if "hysteresis" in kinds:
        handles.append(Line2D([], [], color="0.35", lw=3.0, label="hysteresis"))
    return handles


def figure(sweep: Sweep, index: int = 0) -> Figure:
    """The bifurcation figure of observable ``index`` (not saved).

    Parameters
    ----------
    sweep : the store's sweep lines (:meth:`Sweep.read`)
    index : observable, a column of the lines' ``poincare`` (n, samples, n_obs)

    Returns
    -------
    the figure; ``fig.axes`` are the Poincaré panel and the LLE panel (when the store has
    exponents), the class strip is :func:`strip_axes`
    """
    extra = STRIP_ROW_IN * max(len(sweep.lines) - 2, 0)  # the strip grows beyond 2 lines
    with style():
        fig = new_figure((FIGSIZE[0], FIGSIZE[1] + extra))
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
        robust_ylim(ax_bif, sweep_poincare_values(sweep.lines, index))
        if index == 0:
            lo, hi = ax_bif.get_ylim()
            n_rows = len(sweep.lines) + 1
            if sweep.events is not None and sweep.events.events:
                # head room for the rows of event marks
                ax_bif.set_ylim(lo, hi + (hi - lo) * EVENT_ROW * n_rows / (1 - EVENT_ROW * n_rows))
            handles += event_marks(ax_bif, sweep)
        ax_bif.set_ylabel(sweep.observable_label(index))
        if ax_lle is not None:
            plot_rows(ax_lle, sweep, lambda ln: ln.lle if ln.lyapunov.shape[1] else None)
            ax_lle.axhline(0.0, color="0.25", lw=0.8, ls="--", zorder=2)
            ax_lle.set_ylabel(sweep.lle_label())
            ax_bif.tick_params(labelbottom=False)
        bottom = axes[-1]
        finish_sweep(fig, bottom, sweep, handles)
        strip = class_strip(fig, bottom, sweep)
        # the strip carries the x tick labels and the x label of the lowest panel
        bottom.tick_params(labelbottom=False)
        bottom.xaxis.label.set_visible(False)
        strip.set_xlabel(bottom.get_xlabel())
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
