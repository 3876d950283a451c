"""``waterfall``: the amplitude spectrum of the response over the swept parameter, for sweep
lines with spectra (``analysis.spectrum.sweep``).

Per sweep line and spectrum observable, two files:

* ``waterfall_<line>_<observable>.<fmt>``: the spectra as an image, x the frequency in
  orders (multiples of the mesh frequency, 0 .. ``max_harmonic``), y the swept parameter,
  colour the amplitude on a log scale from a floor :data:`DYNAMIC_RANGE` below the largest
  amplitude (lower values take the floor's colour), a colour bar with the observable's unit;
  rows not computed or failed are grey;
* ``waterfall3d_<line>_<observable>.<fmt>``: a 3-D waterfall (one spectrum line per parameter
  value, at most :data:`MAX_3D_LINES` evenly spaced ones; log amplitude up), each line in the
  colour of its point's motion class.

The integer orders (the mesh harmonics) are marked with faint lines in both. ``<line>`` is
the line's path through :func:`~gearsweep.plot.layers.safe_filename` ('ζ = 0.05/forward' ->
'zeta_0.05_forward').
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib import colormaps
from matplotlib import colors as mcolors
from matplotlib.figure import Figure

from gearsweep.plot.layers import (
    DPI,
    Sweep,
    cell_edges,
    figure_title,
    humanize,
    legend_columns,
    new_figure,
    pick_indices,
    safe_filename,
    save_figure,
    style,
    with_symbol,
    with_units,
    wrap_parts,
)
from gearsweep.plot.motion_classes import class_handles, key_color, line_keys
from gearsweep.store import LineData, StoreReader

#: the colour scale spans this factor below the largest amplitude shown
DYNAMIC_RANGE = 1e-4
#: at most this many spectra (parameter values) in a 3-D waterfall
MAX_3D_LINES = 60
CMAP = "viridis"
MISSING_COLOR = "0.82"
ORDER_LABEL = "order (frequency / mesh frequency)"
FIGSIZE = (6.4, 4.8)
FIGSIZE_3D = (7.0, 5.6)
#: [left, bottom, width, height] of the 3-D axes in figure fractions (title above, legend below)
AXES_3D = (0.0, 0.08, 0.94, 0.83)
HARMONIC_STYLE = {"color": "white", "lw": 0.6, "alpha": 0.35, "ls": (0, (3, 3))}


# ------------------------------------------------------------------------------ data


def spectrum_grid(line: LineData, index: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(values (n,), orders (n_freq,), amplitude (n, n_freq)) of spectrum observable
    ``index``, rows sorted by parameter value; NaN rows where not computed or failed."""
    order = line.order
    amp = np.asarray(line.spectrum[:, index, :], dtype=float)[order].copy()
    hidden = (~line.done | line.failed)[order]
    amp[hidden] = np.nan
    return line.values[order], np.asarray(line.frequency, dtype=float), amp


def amplitude_range(amp: np.ndarray) -> tuple[float, float]:
    """(floor, top) of the colour scale: the largest finite amplitude and
    :data:`DYNAMIC_RANGE` times it (1e-12, 1 for an all-zero or empty spectrum)."""
    finite = amp[np.isfinite(amp) & (amp > 0)]
    top = float(finite.max()) if finite.size else 1.0
    return top * DYNAMIC_RANGE if finite.size else 1e-12, top


def spectral_label(line: LineData, index: int, units: bool = True) -> str:
    """'mesh displacement λ [b_c]'."""
    name = line.spectral[index] if index < len(line.spectral) else f"observable_{index}"
    symbols, unit_list = line.spectral_symbols, line.spectral_units
    label = with_symbol(name, symbols[index] if index < len(symbols) else "")
    unit = unit_list[index] if index < len(unit_list) else "-"
    return with_units(label, unit) if units else label


def amplitude_label(line: LineData, index: int) -> str:
    """'amplitude of λ [b_c]' (the colour bar / vertical axis)."""
    symbols = line.spectral_symbols
    name = line.spectral[index] if index < len(line.spectral) else f"observable_{index}"
    sym = str(symbols[index]).strip() if index < len(symbols) else ""
    units = line.spectral_units[index] if index < len(line.spectral_units) else "-"
    return with_units(f"amplitude of {sym or humanize(name)}", units)


def title(line: LineData, index: int, study: str, model: str, notes=()) -> str:
    """'study — model' over 'spectrum of <observable> · <line> · <window> window, P periods'
    (and ``notes``)."""
    parts = [f"spectrum of {spectral_label(line, index, units=False)}", line.label]
    window = f"{humanize(line.spectrum_window).capitalize()} window" if line.spectrum_window else ""
    if line.spectrum_periods:
        window = f"{window}, {line.spectrum_periods} periods" if window else ""
    if window:
        parts.append(window)
    return f"{figure_title(study, model)}\n{wrap_parts([*parts, *notes])}"


def harmonics(orders: np.ndarray) -> np.ndarray:
    """The integer orders 1, 2, … inside the order axis."""
    top = float(np.nanmax(orders)) if orders.size else 0.0
    return np.arange(1, math.floor(top + 1e-9) + 1, dtype=float)


def parameter_label(sweep: Sweep) -> str:
    return sweep.xlabel


# ------------------------------------------------------------------------------ figures


def figure(sweep: Sweep, line: LineData, index: int = 0) -> Figure:
    """The spectrum image of spectrum observable ``index`` of ``line`` (not saved).

    Parameters
    ----------
    sweep : the store's sweep lines (:meth:`Sweep.read`: labels, study and model)
    line : one of them, with spectra (``line.has_spectra``)
    index : spectrum observable, a column of ``line.spectrum`` (n, n_spec, n_freq)

    Returns
    -------
    the figure: ``fig.axes[0]`` holds the image (a ``QuadMesh`` whose array is the
    amplitude, rows sorted by parameter value), ``fig.axes[1]`` the colour bar
    """
    values, orders, amp = spectrum_grid(line, index)
    floor, top = amplitude_range(amp)
    cmap = colormaps[CMAP].with_extremes(under=colormaps[CMAP](0.0), bad=MISSING_COLOR)
    norm = mcolors.LogNorm(vmin=floor, vmax=top, clip=False)
    with style():
        fig = new_figure(FIGSIZE)
        ax = fig.subplots(1, 1)
        ax.grid(False)
        # zeros (exact harmonics of a periodic response have none between them) take the
        # floor's colour: LogNorm would mask them as missing
        shown = np.where(np.isfinite(amp) & (amp <= 0), floor * 0.5, amp)
        mesh = ax.pcolormesh(
            cell_edges(orders),
            cell_edges(values),
            shown,
            cmap=cmap,
            norm=norm,
            shading="flat",
            rasterized=True,
        )
        for k in harmonics(orders):
            ax.axvline(k, zorder=3, **HARMONIC_STYLE)
        ax.set_xlim(float(orders.min()), float(orders.max()))
        ax.set_xlabel(ORDER_LABEL)
        ax.set_ylabel(parameter_label(sweep))
        bar = fig.colorbar(mesh, ax=ax, extend="min", pad=0.02, fraction=0.06)
        bar.set_label(amplitude_label(line, index))
        fig.suptitle(title(line, index, sweep.study, sweep.model))
    return fig


def figure_3d(sweep: Sweep, line: LineData, index: int = 0) -> Figure:
    """The 3-D waterfall of spectrum observable ``index`` of ``line`` (not saved): one line
    per shown parameter value (at most :data:`MAX_3D_LINES`), log10 amplitude up (from the
    floor of :func:`amplitude_range`), coloured by motion class.

    Returns
    -------
    the figure: ``fig.axes[0]`` is the 3-D axes, its ``lines`` the spectra (gid = the row's
    parameter value) followed by the harmonic marks
    """
    values, orders, amp = spectrum_grid(line, index)
    floor, top = amplitude_range(amp)
    keys = line_keys(line)[line.order]
    rows = np.flatnonzero(np.isfinite(amp).any(axis=1))
    rows = rows[pick_indices(rows.size, MAX_3D_LINES)]
    z_floor = math.log10(floor)
    with style():
        # placed by hand: constrained layout does not see a 3-D axes' labels
        fig = Figure(figsize=FIGSIZE_3D, dpi=DPI)
        ax = fig.add_axes(AXES_3D, projection="3d")
        for r in rows:
            z = np.log10(np.maximum(np.nan_to_num(amp[r], nan=floor), floor))
            ax.plot(
                orders,
                np.full(orders.shape, values[r]),
                z,
                color=key_color(int(keys[r])),
                lw=0.7,
                alpha=0.9,
                gid=repr(float(values[r])),
            )
        v_lo, v_hi = (float(values.min()), float(values.max())) if values.size else (0.0, 1.0)
        for k in harmonics(orders):
            ax.plot(
                [k, k],
                [v_lo, v_hi],
                [z_floor, z_floor],
                color="0.45",
                lw=0.6,
                alpha=0.6,
                ls=(0, (3, 3)),
            )
        ax.set_xlim(float(orders.min()), float(orders.max()))
        ax.set_zlim(z_floor, math.log10(top) + 0.05 * (math.log10(top) - z_floor))
        decades = np.arange(math.ceil(z_floor), math.floor(math.log10(top)) + 1)
        ax.set_zticks(decades, [f"$10^{{{int(d)}}}$" for d in decades])
        ax.set_xlabel(ORDER_LABEL, labelpad=6)
        ax.set_ylabel(parameter_label(sweep), labelpad=6)
        ax.set_zlabel(amplitude_label(line, index), labelpad=8)
        ax.view_init(elev=28, azim=-58)
        ax.set_box_aspect((1.5, 1.5, 0.85), zoom=1.0)
        n_shown = int(np.isfinite(amp).any(axis=1).sum())
        notes = [f"{rows.size} of {n_shown} values"] if rows.size < n_shown else []
        fig.suptitle(title(line, index, sweep.study, sweep.model, notes), y=0.985, va="top")
        handles = class_handles(keys[rows], marker=None)
        fig.legend(
            handles=handles,
            loc="lower center",
            bbox_to_anchor=(0.5, 0.01),
            ncols=legend_columns(fig, [h.get_label() for h in handles], len(handles)),
            frameon=False,
            handlelength=1.6,
            columnspacing=1.4,
        )
    return fig


# ------------------------------------------------------------------------------ files


def stems(sweep: Sweep) -> list[tuple[LineData, int, str]]:
    """(line, spectrum observable, stem) of every image: ``<line>_<observable>`` (made
    unique) for every line with spectra."""
    out: list[tuple[LineData, int, str]] = []
    used: set[str] = set()
    for line in sweep.lines:
        if not line.has_spectra:
            continue
        for i in range(line.spectrum.shape[1]):
            name = line.spectral[i] if i < len(line.spectral) else f"observable_{i}"
            stem = f"{safe_filename(line.name)}_{safe_filename(name)}"
            base, k = stem, 2
            while stem in used:
                stem, k = f"{base}_{k}", k + 1
            used.add(stem)
            out.append((line, i, stem))
    return out


def render(reader: StoreReader, out_dir: Path, fmt: str) -> list[Path]:
    """Write ``waterfall_<line>_<observable>.<fmt>`` and ``waterfall3d_…`` for every line
    and spectrum observable; [] when no sweep line of the store has spectra."""
    sweep = Sweep.read(reader)
    if sweep is None:
        return []
    paths = []
    for line, i, stem in stems(sweep):
        paths.append(save_figure(figure(sweep, line, i), out_dir, f"waterfall_{stem}", fmt))
        paths.append(save_figure(figure_3d(sweep, line, i), out_dir, f"waterfall3d_{stem}", fmt))
    return paths
