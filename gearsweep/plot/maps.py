"""``map``: the two-parameter maps of a study (``/map/<name>``), one figure per map.

A map sweeps ``sweep.parameter`` along each row (x, sorted ascending) for every value of
``sweep.map.parameter`` (y, sorted ascending). One figure per map, its panels on one shared
grid of cells (each cell centred on its grid point, its edges half way to the neighbours):

* (a) the largest Lyapunov exponent λ1, a diverging colour map centred at 0 (red above,
  blue below, each side to its own extreme), with a colour bar in the exponent's unit;
* (b) K of the 0–1 test (0 regular … 1 chaotic), when the map has it;
* period: period-1, -2, … in the colours of :mod:`gearsweep.plot.motion_classes` (periods
  of nine and above share one), no period found in grey;
* motion class: :func:`~gearsweep.plot.motion_classes.class_key` of the stored motion and
  period (the one definition of chaos: no period and LLE above the tolerance), with a
  legend of the classes present.

On every panel the class boundaries are drawn: the cell edges between neighbouring cells
whose classes differ (exact on the grid, no interpolated contour), and failed cells are
marked with red crosses; cells without a value (not computed yet in a partial store, or
failed) are left blank (white), and cells not computed have no boundary. The discrete panels
have a colour bar of their categories (the legend of the classes present) where the
continuous ones have their colour bars.

One figure per map, ``map_<name>.<fmt>`` (``<name>`` the map's path through
:func:`~gearsweep.plot.layers.safe_filename`), two journal columns wide with each panel one
column wide: 2 × 2 panels, or three in a row without the 0–1 test.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib import colors as mcolors
from matplotlib import patheffects
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from gearsweep.analysis.classify import PERIODIC
from gearsweep.plot.layers import (
    CHAOS_DEFINITION,
    FAILED_COLOR,
    LLE_LABEL,
    figure_legend,
    figure_title,
    new_figure,
    no_data_text,
    plural,
    safe_filename,
    save_figure,
    study_model,
    style,
    with_symbol,
    with_units,
)
from gearsweep.plot.motion_classes import (
    LONG_PERIOD,
    PENDING,
    PENDING_COLOR,
    class_key,
    key_color,
    key_label,
    legend_order,
)
from gearsweep.solvers.status import is_failure
from gearsweep.store import StoreReader
from gearsweep.store.read import MapData

#: (width, height) in inches: two journal columns, two rows of panels
FIGSIZE = (7.0, 6.0)
#: (width, height) of a map without the 0–1 test: three panels in a row
FIGSIZE_ROW = (7.0, 3.0)
LLE_CMAP = "RdBu_r"
ZERO_ONE_CMAP = "cividis"
#: colour of cells without a value (not computed, failed), as the class map's "not computed"
BLANK_COLOR = PENDING_COLOR
#: period map: cells without a period
NO_PERIOD = 0
NO_PERIOD_COLOR = "#d9d9d9"
BOUNDARY_STYLE = {"colors": "black", "linewidths": 1.0, "zorder": 4, "capstyle": "projecting"}
#: a thin white halo under the boundaries keeps them visible on dark cells
HALO_STYLE = {"colors": "white", "linewidths": 2.4, "zorder": 3.9, "capstyle": "projecting"}
BOUNDARY_LABEL = "class boundary"
_FAILED_MARK = {"ls": "none", "marker": "x", "mew": 1.3, "color": FAILED_COLOR}
_HALO = [patheffects.withStroke(linewidth=2.6, foreground="white")]


# ------------------------------------------------------------------------------ grid


def cell_edges(values: np.ndarray) -> np.ndarray:
    """(n + 1,) edges of cells centred on the ascending ``values`` (n,): half way between
    neighbours, the outer ones half a spacing beyond the ends (a lone value gets ±5 % of
    itself, ±0.5 at 0)."""
    v = np.asarray(values, dtype=float)
    if v.size == 1:
        half = 0.05 * abs(v[0]) or 0.5
        return np.array([v[0] - half, v[0] + half])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])


@dataclass
class MapGrid:
    """A map on its display grid: columns sorted by the swept value, rows by the row value.
    Every ``(n_row, n_col)`` array here is in that order."""

    data: MapData
    study: str = ""
    model: str = ""

    def __post_init__(self) -> None:
        self.cols = np.argsort(np.asarray(self.data.values, dtype=float), kind="stable")
        self.rows = np.argsort(np.asarray(self.data.row_values, dtype=float), kind="stable")
        self.x = np.asarray(self.data.values, dtype=float)[self.cols]
        self.y = np.asarray(self.data.row_values, dtype=float)[self.rows]
        self.x_edges, self.y_edges = cell_edges(self.x), cell_edges(self.y)

    def grid(self, key: str) -> np.ndarray:
        """Field ``key`` ((n_row, n_col, …) in store order) on the display grid."""
        return np.asarray(self.data.fields[key])[self.rows][:, self.cols]

    @property
    def shape(self) -> tuple[int, int]:
        return (self.y.size, self.x.size)

    @property
    def done(self) -> np.ndarray:
        return self.grid("done").astype(bool)

    @property
    def failed(self) -> np.ndarray:
        return self.done & is_failure(self.grid("status"))

    @property
    def ok(self) -> np.ndarray:
        return self.done & (self.grid("status") == 0)

    @property
    def keys(self) -> np.ndarray:
        """(n_row, n_col) class keys, :data:`PENDING` where not computed."""
        keys = class_key(self.grid("motion"), self.grid("period"))
        return np.where(self.done, keys, PENDING)

    @property
    def periods(self) -> np.ndarray:
        """(n_row, n_col) period of the periodic cells (≥ :data:`LONG_PERIOD` as one), 0
        elsewhere."""
        periodic = self.ok & (self.grid("motion") == PERIODIC)
        period = np.minimum(np.maximum(self.grid("period"), 1), LONG_PERIOD)
        return np.where(periodic, period, NO_PERIOD)

    @property
    def has_lyapunov(self) -> bool:
        lya = np.asarray(self.data.fields["lyapunov"])
        return lya.ndim == 3 and lya.shape[2] > 0

    @property
    def lle(self) -> np.ndarray:
        """(n_row, n_col) λ1, NaN where failed, not computed or not computed at all."""
        if not self.has_lyapunov:
            return np.full(self.shape, np.nan)
        return np.where(self.ok, self.grid("lyapunov")[..., 0].astype(float), np.nan)

    @property
    def has_zero_one(self) -> bool:
        if not bool(self.data.fields.get("zero_one_test", False)):
            return False
        return bool(np.isfinite(self.zero_one).any())

    @property
    def zero_one(self) -> np.ndarray:
        """(n_row, n_col) K of the 0–1 test, NaN where failed or not computed."""
        return np.where(self.ok, self.grid("zero_one").astype(float), np.nan)

    # -------------------------------------------------------------------- text

    @property
    def xlabel(self) -> str:
        d = self.data
        return with_units(with_symbol(d.parameter, d.parameter_symbol), d.parameter_unit)

    @property
    def ylabel(self) -> str:
        d = self.data
        label = with_symbol(d.row_parameter, d.row_parameter_symbol)
        return with_units(label, d.row_parameter_unit)

    @property
    def label(self) -> str:
        """'forward' or 'ζ = 0.05, forward'."""
        d = self.data
        return f"{d.case}, {d.direction}" if d.case else str(d.direction or d.name)

    def title(self) -> str:
        n_failed, n_pending = int(self.failed.sum()), int((~self.done).sum())
        notes = [plural(n_failed, "failed point")] if n_failed else []
        if n_pending:
            notes.append(f"{n_pending} of {plural(self.done.size, 'point')} pending")
        rows, cols = self.shape
        head = figure_title(self.study, self.model, notes)
        return f"{head}\nmap {self.label}, {rows} × {cols} points · {CHAOS_DEFINITION}"


# ------------------------------------------------------------------------------ boundaries


def boundary_segments(keys: np.ndarray, x_edges: np.ndarray, y_edges: np.ndarray) -> np.ndarray:
    """(m, 2, 2) cell-edge segments ``[[x0, y0], [x1, y1]]`` between neighbouring cells of
    different class key; none beside a cell not computed (:data:`PENDING`).

    ``keys`` is (n_row, n_col) on the display grid; the edge between cells (i, j) and
    (i, j + 1) is the vertical segment at ``x_edges[j + 1]`` from ``y_edges[i]`` to
    ``y_edges[i + 1]``, the one between (i, j) and (i + 1, j) the horizontal segment at
    ``y_edges[i + 1]`` from ``x_edges[j]`` to ``x_edges[j + 1]``.
    """
    keys = np.asarray(keys)
    known = keys != PENDING
    segments = []
    ii, jj = np.nonzero((keys[:, 1:] != keys[:, :-1]) & known[:, 1:] & known[:, :-1])
    for i, j in zip(ii, jj, strict=True):
        x = x_edges[j + 1]
        segments.append([[x, y_edges[i]], [x, y_edges[i + 1]]])
    ii, jj = np.nonzero((keys[1:, :] != keys[:-1, :]) & known[1:, :] & known[:-1, :])
    for i, j in zip(ii, jj, strict=True):
        y = y_edges[i + 1]
        segments.append([[x_edges[j], y], [x_edges[j + 1], y]])
    return np.asarray(segments, dtype=float).reshape(-1, 2, 2)


# ------------------------------------------------------------------------------ panels


def _discrete(ax, g: MapGrid, codes: np.ndarray, colors: list, gid: str):
    """Cells coloured by ``codes`` (an index into ``colors`` per cell)."""
    cmap = mcolors.ListedColormap(colors).with_extremes(bad=BLANK_COLOR)
    norm = mcolors.BoundaryNorm(np.arange(len(colors) + 1) - 0.5, len(colors))
    return ax.pcolormesh(g.x_edges, g.y_edges, codes, cmap=cmap, norm=norm, gid=gid, zorder=1)


def _continuous(ax, g: MapGrid, values: np.ndarray, cmap: str, norm, gid: str):
    colormap = matplotlib.colormaps[cmap].with_extremes(bad=BLANK_COLOR)
    data = np.ma.masked_invalid(values)
    return ax.pcolormesh(g.x_edges, g.y_edges, data, cmap=colormap, norm=norm, gid=gid, zorder=1)


def lle_norm(lle: np.ndarray) -> mcolors.Normalize:
    """A diverging norm centred at 0 over the finite values of ``lle`` (each side to its own
    extreme; a side without values gets 5 % of the other's range)."""
    v = lle[np.isfinite(lle)]
    lo, hi = (float(v.min()), float(v.max())) if v.size else (-1.0, 1.0)
    span = max(abs(lo), abs(hi)) or 1.0
    lo, hi = min(lo, -0.05 * span), max(hi, 0.05 * span)
    return mcolors.TwoSlopeNorm(vcenter=0.0, vmin=lo, vmax=hi)


def _lle_panel(fig, ax, g: MapGrid, letter: str = "a") -> None:
    ax.set_title(f"({letter}) largest Lyapunov exponent", loc="left", fontsize="medium")
    lle = g.lle
    if not np.isfinite(lle).any():
        _blank(ax, g)
        no_data_text(ax, "LLE not computed" if not g.has_lyapunov else "no LLE")
        return
    mesh = _continuous(ax, g, lle, LLE_CMAP, lle_norm(lle), "lle_map")
    bar = fig.colorbar(mesh, ax=ax, pad=0.02, fraction=0.08)
    bar.set_label(with_units(LLE_LABEL, g.data.lle_unit))
    bar.ax.axhline(0.0, color="0.2", lw=0.8)


def _zero_one_panel(fig, ax, g: MapGrid, letter: str = "b") -> None:
    ax.set_title(f"({letter}) 0–1 test for chaos", loc="left", fontsize="medium")
    norm = mcolors.Normalize(0.0, 1.0, clip=True)
    mesh = _continuous(ax, g, g.zero_one, ZERO_ONE_CMAP, norm, "zero_one_map")
    bar = fig.colorbar(mesh, ax=ax, pad=0.02, fraction=0.08, ticks=[0, 0.25, 0.5, 0.75, 1])
    bar.set_label("K (0 regular, 1 chaotic)")


def _blank(ax, g: MapGrid) -> None:
    ax.pcolormesh(
        g.x_edges, g.y_edges, np.zeros(g.shape), cmap=mcolors.ListedColormap([BLANK_COLOR])
    )


def category_bar(fig, ax, mesh, labels: list[str]):
    """A colour bar of categories, one block per label, first label on top: the legend of a
    discrete panel, beside it where the continuous panels have theirs."""
    bar = fig.colorbar(
        mesh, ax=ax, pad=0.02, fraction=0.08, ticks=np.arange(len(labels)), drawedges=True
    )
    bar.ax.set_yticklabels(labels)
    bar.ax.invert_yaxis()
    bar.ax.minorticks_off()
    bar.ax.tick_params(length=0, labelsize="small")
    bar.outline.set_linewidth(0.6)
    bar.dividers.set(color="white", linewidth=1.2)
    return bar


def period_codes(periods: np.ndarray, ok: np.ndarray) -> tuple[np.ndarray, list, list[str]]:
    """(codes (n_row, n_col), colours, labels) of the period panel: the periods present
    ascending, then "none" (computed, no period found); a code per cell, -1 (left blank)
    where ``ok`` is False (failed or not computed)."""
    present = sorted({int(p) for p in np.unique(periods[ok]) if p != NO_PERIOD})
    has_none = bool((periods[ok] == NO_PERIOD).any())
    values = present + ([NO_PERIOD] if has_none else [])
    colors = [key_color(p) if p != NO_PERIOD else NO_PERIOD_COLOR for p in values]
    labels = [
        (f"≥ {LONG_PERIOD}" if p >= LONG_PERIOD else str(p)) if p != NO_PERIOD else "none"
        for p in values
    ]
    codes = np.full(periods.shape, -1, dtype=int)
    for code, p in enumerate(values):
        codes[ok & (periods == p)] = code
    return codes, colors, labels


def class_codes(keys: np.ndarray) -> tuple[np.ndarray, list[int]]:
    """(codes (n_row, n_col), the keys in legend order): a code per cell, the index of its
    key in :func:`~gearsweep.plot.motion_classes.legend_order`."""
    order = legend_order(keys)
    codes = np.zeros(keys.shape, dtype=int)
    for code, key in enumerate(order):
        codes[keys == key] = code
    return codes, order


def _period_panel(fig, ax, g: MapGrid, letter: str = "c") -> None:
    ax.set_title(f"({letter}) period", loc="left", fontsize="medium")
    codes, colors, labels = period_codes(g.periods, g.ok)
    if not colors:
        _blank(ax, g)
        return
    mesh = _discrete(ax, g, np.ma.masked_less(codes, 0), colors, "period_map")
    category_bar(fig, ax, mesh, labels)


def _class_panel(fig, ax, g: MapGrid, letter: str = "d") -> None:
    ax.set_title(f"({letter}) motion class", loc="left", fontsize="medium")
    codes, order = class_codes(g.keys)
    mesh = _discrete(ax, g, codes, [key_color(k) for k in order], "class_map")
    category_bar(fig, ax, mesh, [key_label(k) for k in order])


def _overlay(ax, g: MapGrid, segments: np.ndarray, marker_size: float) -> None:
    """Class boundaries and failed crosses on one panel."""
    if segments.size:
        ax.add_collection(LineCollection(segments, gid="class_boundaries_halo", **HALO_STYLE))
        ax.add_collection(LineCollection(segments, gid="class_boundaries", **BOUNDARY_STYLE))
    failed = g.failed
    if failed.any():
        ii, jj = np.nonzero(failed)
        ax.plot(
            g.x[jj],
            g.y[ii],
            ms=marker_size,
            zorder=5,
            path_effects=_HALO,
            gid="failed",
            **_FAILED_MARK,
        )
    ax.set_xlim(g.x_edges[0], g.x_edges[-1])
    ax.set_ylim(g.y_edges[0], g.y_edges[-1])
    ax.grid(False)


def _marker_size(g: MapGrid, panel_width_in: float = 2.6) -> float:
    """Failed-cross size (points) from the cell width."""
    cell_pt = panel_width_in * 72.0 / max(g.shape[1], 1)
    return float(np.clip(0.45 * cell_pt, 2.5, 6.0))


def figure(g: MapGrid) -> Figure:
    """The map figure (not saved).

    Parameters
    ----------
    g : MapGrid
        The map on its display grid (with the study and model names for the title).

    Returns
    -------
    matplotlib.figure.Figure
        Panels LLE, K, period and class on a 2 × 2 grid of shared axes (LLE, period and class
        in a row without the 0–1 test); the cells of each
        are a ``QuadMesh`` with ``gid`` "lle_map", "zero_one_map", "period_map" and
        "class_map", the boundaries a ``LineCollection`` with ``gid`` "class_boundaries".
    """
    with style():
        if g.has_zero_one:
            fig = new_figure(FIGSIZE)
            grid = fig.subplots(2, 2, sharex=True, sharey=True)
            ax_lle, ax_k, ax_per, ax_cls = grid.ravel()
            _zero_one_panel(fig, ax_k, g)
            panels = [ax_lle, ax_k, ax_per, ax_cls]
        else:  # three panels in a row
            fig = new_figure(FIGSIZE_ROW)
            grid = fig.subplots(1, 3, sharex=True, sharey=True)[None, :]
            ax_lle, ax_per, ax_cls = grid.ravel()
            panels = [ax_lle, ax_per, ax_cls]
        fig.get_layout_engine().set(wspace=0.05)
        letters = "abcd" if g.has_zero_one else "a_bc"
        _lle_panel(fig, ax_lle, g, letters[0])
        _period_panel(fig, ax_per, g, letters[2])
        _class_panel(fig, ax_cls, g, letters[3])
        segments = boundary_segments(g.keys, g.x_edges, g.y_edges)
        ms = _marker_size(g, 7.0 / grid.shape[1] - 0.9)
        for ax in panels:
            _overlay(ax, g, segments, ms)
        for ax in grid[-1]:
            ax.set_xlabel(g.xlabel)
        for ax in grid[:, 0]:
            ax.set_ylabel(g.ylabel)
        handles = []
        if segments.size:
            boundary = Line2D([], [], color="black", lw=1.0, label=BOUNDARY_LABEL)
            boundary.set_path_effects([patheffects.withStroke(linewidth=2.4, foreground="white")])
            handles.append(boundary)
        n_failed = int(g.failed.sum())
        if n_failed:
            handles.append(
                Line2D(
                    [], [], ms=5, path_effects=_HALO, label=f"failed ({n_failed})", **_FAILED_MARK
                )
            )
        if (~g.done).any():
            handles.append(Patch(facecolor=BLANK_COLOR, edgecolor="0.4", label="not computed"))
        figure_legend(fig, handles)
        fig.suptitle(g.title())
    return fig


def stems(names: list[str]) -> list[str]:
    """``map_<name>`` per map path, made unique."""
    out: list[str] = []
    for i, name in enumerate(names):
        stem = f"map_{safe_filename(name)}"
        while stem in out:
            stem += f"_{i}"
        out.append(stem)
    return out


def render(reader: StoreReader, out_dir: Path, fmt: str) -> list[Path]:
    """Write ``map_<name>.<fmt>`` per map of the store; [] when it has none."""
    maps = [m for m in reader.maps() if m.shape[0] > 0 and m.shape[1] > 0]
    if not maps:
        return []
    study, model = study_model(reader)
    return [
        save_figure(figure(MapGrid(m, study, model)), out_dir, stem, fmt)
        for m, stem in zip(maps, stems([m.name for m in maps]), strict=True)
    ]
