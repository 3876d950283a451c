"""``spectrum``: the amplitude spectra of one kept point (``/points/<i>``), one panel each.

One figure per computed kept point with spectra: the stored amplitude spectrum of every
spectrum observable (``analysis.spectrum.observables``) in stacked panels, on the stored
frequency axis in multiples of the mesh (forcing) frequency ωh ("orders"). The amplitude axis
is logarithmic with a floor at :data:`FLOOR` times the largest amplitude of the panel (the
numerical noise floor of a periodic response lies many decades below its harmonics). The mesh
harmonics are marked by faint vertical lines at the integer orders, labelled ωh, 2ωh, … on top
(:func:`gearsweep.analysis.spectral.harmonic_marks`), and the stored dominant peaks are
annotated with their order. The title gives the point's parameters and motion (as the
``phase`` figure's title) and the window the spectra were taken over.

Points not computed yet (a partial store) and points without spectra have no figure.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import NullLocator
from matplotlib.transforms import Bbox

from gearsweep.analysis.spectral import harmonic_marks
from gearsweep.plot.layers import (
    LINE_COLORS,
    fmt_value,
    humanize,
    new_figure,
    no_data_text,
    style,
    with_symbol,
    with_units,
    wrap_parts,
)
from gearsweep.plot.phase import render_points, state_line
from gearsweep.store import KeptPoint, StoreReader

#: the amplitude axis starts at this fraction of the panel's largest amplitude
FLOOR = 1e-6
#: headroom above the largest amplitude (a factor on the log axis) for the peak labels
HEADROOM = 12.0
#: (width, height of one panel) in inches: one journal column
WIDTH, PANEL_HEIGHT = 4.2, 2.0
#: room right of the last order, a fraction of the range (a peak there stays visible)
X_PAD = 0.02
#: height of the title block, inches
TITLE_HEIGHT = 1.05
#: at most this many harmonic labels on the top axis (every k-th harmonic beyond)
MAX_HARMONIC_LABELS = 10
#: symbol of the mesh frequency in labels
MESH = "ωh"
FREQUENCY_LABEL = f"frequency / mesh frequency ω/{MESH}"


def frequency_label(excitation_orders) -> str:
    """The frequency axis label: 'frequency / mesh frequency ω/ωh' for a gear model whose
    first excitation is the mesh frequency, 'frequency / forcing frequency ω/ω₀' else."""
    first = str(excitation_orders[0][0]) if excitation_orders else MESH
    return FREQUENCY_LABEL if first == MESH else "frequency / forcing frequency ω/ω₀"


LINE_COLOR = LINE_COLORS["independent"]
PEAK_COLOR = "#c0392b"
HARMONIC_STYLE = {"color": "0.55", "lw": 0.6, "alpha": 0.55, "ls": "-", "zorder": 1}
#: characters in a line of the title
TITLE_CHARS = 50


# ------------------------------------------------------------------------------ text


def spectral_symbol(point: KeptPoint, i: int) -> str:
    """The symbol of spectrum observable ``i`` (its humanized name when it has none)."""
    symbols = point.spectral_symbols
    sym = str(symbols[i]).strip() if i < len(symbols) else ""
    return sym or humanize(point.spectral[i])


def spectral_unit(point: KeptPoint, i: int) -> str:
    units = point.spectral_units
    return str(units[i]) if i < len(units) else "-"


def amplitude_label(point: KeptPoint, i: int) -> str:
    """'amplitude of λ [b_c]'."""
    return with_units(f"amplitude of {spectral_symbol(point, i)}", spectral_unit(point, i))


def observable_title(point: KeptPoint, i: int) -> str:
    """'mesh displacement λ'."""
    symbols = point.spectral_symbols
    return with_symbol(point.spectral[i], symbols[i] if i < len(symbols) else "")


def window_text(point: KeptPoint) -> str:
    """'spectra: first 64 analysed periods, Hann window, Δf = 1/64 ωh' (what the spectra are of)."""
    parts = []
    if point.spectrum_periods:
        parts.append(f"first {point.spectrum_periods} analysed periods")
    window = str(point.spectrum_window or "").strip()
    if window:
        parts.append("no window" if window == "rectangular" else f"{window.capitalize()} window")
    f = np.asarray(point.frequency, dtype=float)
    if f.size > 1 and np.isfinite(f[1] - f[0]) and f[1] > f[0]:
        step = float(f[1] - f[0])
        inverse = 1.0 / step
        exact = abs(inverse - round(inverse)) < 1e-6 * inverse
        parts.append(f"Δf = {f'1/{round(inverse)}' if exact else fmt_value(step)} {MESH}")
    return f"spectra: {', '.join(parts)}" if parts else ""


def title(point: KeptPoint, study: str, params_text: list[str]) -> str:
    """'study — point i · b = 0.9' / 'period-1, LLE …' / the spectrum window."""
    head = wrap_parts([f"{study} — point {point.index}", *params_text], TITLE_CHARS)
    lines = [head, state_line(point)]
    window = window_text(point)
    if window:
        lines.append(window)
    return "\n".join(lines)


# ------------------------------------------------------------------------------ pure helpers


def mesh_harmonics(
    max_order: float, excitations: list | tuple = ((MESH, 1.0),)
) -> list[tuple[float, str]]:
    """(order, label) of the excitation harmonics (ωh, 2ωh, …) and, with a second excitation
    frequency (the store's ``excitation_orders``, e.g. ωF ≠ ωh), their combinations, up to
    ``max_order``."""
    if not (math.isfinite(max_order) and max_order > 0.0) or not excitations:
        return []
    labels = tuple(str(label) for label, _ in excitations)
    ratios = tuple(float(order) for _, order in excitations)
    return harmonic_marks(max_order, ratios=ratios, labels=labels)


def amplitude_limits(amplitude: np.ndarray) -> tuple[float, float] | None:
    """(floor, top) of a log amplitude axis: :data:`FLOOR` and :data:`HEADROOM` times the
    largest finite amplitude; None when there is no positive one (a linear axis then)."""
    a = np.asarray(amplitude, dtype=float)
    a = a[np.isfinite(a)]
    peak = float(a.max()) if a.size else 0.0
    if not peak > 0:
        return None
    return FLOOR * peak, HEADROOM * peak


def _overlaps(box, boxes, pad: float = 1.0) -> bool:
    return any(
        box.x0 < b.x1 + pad and b.x0 < box.x1 + pad and box.y0 < b.y1 + pad and b.y0 < box.y1 + pad
        for b in boxes
    )


# ------------------------------------------------------------------------------ figure


def _top_labels(ax, marks: list[tuple[float, str]], primary: str = "") -> None:
    """The harmonic labels on a secondary top axis: at most :data:`MAX_HARMONIC_LABELS`,
    spaced at least 1/MAX_HARMONIC_LABELS of the range apart; the harmonics of the ``primary``
    excitation (the mesh) first, then the other excitations', the combination tones where
    there is room (several excitation frequencies give many)."""
    if not marks:
        return
    span = max(o for o, _ in marks)
    gap = span / MAX_HARMONIC_LABELS

    def rank(mark):
        order, label = mark
        combination = "+" in label or "−" in label
        return (combination, not (primary and label.endswith(primary)), order)

    ranked = sorted(marks, key=rank)
    shown: list[tuple[float, str]] = []
    for order, label in ranked:
        if len(shown) < MAX_HARMONIC_LABELS and all(abs(order - o) >= gap for o, _ in shown):
            shown.append((order, label))
    shown.sort()
    top = ax.secondary_xaxis("top")
    top.set_xticks([o for o, _ in shown], [lab for _, lab in shown])
    top.xaxis.set_minor_locator(NullLocator())
    top.tick_params(axis="x", length=2.5, pad=1.5, labelsize="small", colors="0.3")


def _inside(points: np.ndarray, box) -> np.ndarray:
    return (
        (points[:, 0] >= box.x0)
        & (points[:, 0] <= box.x1)
        & (points[:, 1] >= box.y0)
        & (points[:, 1] <= box.y1)
    )


def _clutter(box, leader: np.ndarray | None, avoid: list, line: np.ndarray) -> int:
    """How much a label box (and its leader line, sampled points) collides: with the boxes
    in ``avoid`` (heavily) and with the spectrum's vertices ``line``."""
    score = 100 * int(_overlaps(box, avoid)) + int(_inside(line, box).sum())
    if leader is not None:
        score += 100 * sum(int(_inside(leader, b).any()) for b in avoid)
    return score


def _line_points(ax) -> np.ndarray:
    """Display coordinates of the spectrum's vertices (finite ones)."""
    line = next(ln for ln in ax.lines if ln.get_gid() == "spectrum")
    xy = ax.transData.transform(np.column_stack(line.get_data()))
    return xy[np.all(np.isfinite(xy), axis=1)]


def _annotate_peaks(ax, orders: np.ndarray, amplitudes: np.ndarray, renderer) -> list:
    """Circle the peaks and write their order above them, largest first. A label that would
    cover another label, a peak marker or the spectrum is lifted (with a leader line to its
    peak) to the least covered height. Returns the boxes of markers and labels (display
    coordinates)."""
    keep = np.isfinite(orders) & np.isfinite(amplitudes) & (amplitudes > 0)
    orders, amplitudes = orders[keep], amplitudes[keep]
    ax.plot(
        orders,
        amplitudes,
        ls="none",
        marker="o",
        ms=3.2,
        mfc="none",
        mec=PEAK_COLOR,
        mew=0.8,
        zorder=5,
        gid="peaks",
    )
    r = 0.5 * 3.2 * renderer.points_to_pixels(1.0)
    centres = ax.transData.transform(np.column_stack([orders, amplitudes]))
    boxes: list = [Bbox.from_extents(x - r, y - r, x + r, y + r) for x, y in centres]
    line = _line_points(ax)
    base = 2.5
    text = {
        "textcoords": "offset points",
        "va": "bottom",
        "fontsize": "x-small",
        "color": PEAK_COLOR,
        "zorder": 6,
        "gid": "peak_label",
    }
    to_px = renderer.points_to_pixels(1.0)
    for o, a, (px, py) in zip(orders, amplitudes, centres, strict=True):
        probe = ax.annotate(fmt_value(o), xy=(o, a), xytext=(0, base), ha="center", **text)
        width = probe.get_window_extent(renderer).width / to_px  # points
        candidates = sorted(
            (
                (dx, dy)
                for dy in np.arange(base, 45.0, 3.0)
                for dx in width * np.arange(-1.5, 2, 0.5)
            ),
            key=lambda d: (abs(d[0]) + d[1] - base, abs(d[0])),
        )
        best = None
        for dx, dy in candidates:
            probe.set_position((dx, dy))
            box = probe.get_window_extent(renderer)
            leader = None
            if dy > base or dx:
                tip = np.array([box.x0 + 0.5 * box.width, box.y0])
                w = np.linspace(0.0, 1.0, 12)[2:-1, None]  # off the marker and the label
                leader = (1 - w) * np.array([px, py]) + w * tip
            score = _clutter(box, leader, boxes, line)
            if best is None or score < best[0]:
                best = (score, dx, dy, box)
            if score == 0:
                break
        probe.remove()
        _, dx, dy, box = best
        leader = {"arrowstyle": "-", "lw": 0.5, "color": PEAK_COLOR, "shrinkA": 0, "shrinkB": 2.5}
        ax.annotate(
            fmt_value(o),
            xy=(o, a),
            xytext=(dx, dy),
            ha="center",
            arrowprops=leader if (dy > base or dx) else None,
            **text,
        )
        boxes.append(box)
    return boxes


def _place_name(ax, text, renderer, avoid: list) -> None:
    """Put the panel's observable name in the first top corner where it covers neither the
    spectrum nor a peak label (top right, top left, top centre)."""
    xy = _line_points(ax)
    best, best_hits = None, None
    for x, ha in ((0.99, "right"), (0.01, "left"), (0.5, "center")):
        text.set(x=x, ha=ha)
        box = text.get_window_extent(renderer)
        inside = (xy[:, 0] >= box.x0) & (xy[:, 0] <= box.x1) & (xy[:, 1] >= box.y0)
        hits = int(inside.sum()) + (1000 if _overlaps(box, avoid) else 0)
        if best_hits is None or hits < best_hits:
            best, best_hits = (x, ha), hits
        if hits == 0:
            break
    text.set(x=best[0], ha=best[1])


def _panel(ax, point: KeptPoint, i: int, marks):
    """Draw spectrum ``i`` with the harmonic lines; returns the observable's name text."""
    f = np.asarray(point.frequency, dtype=float)
    a = np.asarray(point.spectrum[i], dtype=float)
    ax.plot(f, a, "-", color=LINE_COLOR, lw=0.9, zorder=3, gid="spectrum")
    for order, _ in marks:
        ax.axvline(order, gid="harmonic", **HARMONIC_STYLE)
    limits = amplitude_limits(a)
    if limits is not None:
        ax.set_yscale("log")
        ax.set_ylim(*limits)
    else:
        no_data_text(ax, "no finite amplitude")
    lo, hi = float(np.nanmin(f)), float(np.nanmax(f))
    ax.set_xlim(lo, hi + X_PAD * (hi - lo))
    ax.grid(axis="x", visible=False)
    ax.set_ylabel(amplitude_label(point, i))
    return ax.text(
        0.99,
        0.96,
        observable_title(point, i),
        transform=ax.transAxes,
        ha="right",
        va="top",
        fontsize="small",
        bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "none", "alpha": 0.85},
        zorder=7,
        gid="observable_name",
    )


def _peaks(point: KeptPoint, i: int) -> tuple[np.ndarray, np.ndarray]:
    orders = np.asarray(point.dominant_order, dtype=float)
    amps = np.asarray(point.dominant_amplitude, dtype=float)
    if orders.ndim != 2 or i >= orders.shape[0] or amps.shape != orders.shape:
        return np.empty(0), np.empty(0)
    return orders[i], amps[i]


def figure(point: KeptPoint, study: str, params_text: list[str]) -> Figure:
    """The spectrum figure of one kept point (not saved).

    Parameters
    ----------
    point : KeptPoint
        A computed ``points:`` entry with spectra (``spectrum`` (n_spec, n_freq) on
        ``frequency`` (n_freq,) in mesh orders).
    study : str
        Study name for the title.
    params_text : list of str
        'name symbol = value' of the parameters to show in the title.

    Returns
    -------
    matplotlib.figure.Figure
        One panel per spectrum observable, top to bottom in the stored order; the spectrum is
        the first line of each panel.
    """
    n = max(int(point.spectrum.shape[0]), 1) if point.spectrum.ndim == 2 else 1
    f = np.asarray(point.frequency, dtype=float)
    max_order = float(np.nanmax(f)) if f.size and np.isfinite(f).any() else math.nan
    marks = mesh_harmonics(max_order, point.excitation_orders or ((MESH, 1.0),))
    with style():
        fig = new_figure((WIDTH, TITLE_HEIGHT + PANEL_HEIGHT * n))
        axes = list(fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0])
        if not point.has_spectra or f.size < 2:
            no_data_text(axes[0], "no spectra")
        else:
            names = []
            for i, ax in enumerate(axes):
                names.append(_panel(ax, point, i, marks))
                if ax is not axes[-1]:
                    ax.tick_params(labelbottom=False)
            primary = point.excitation_orders[0][0] if point.excitation_orders else MESH
            _top_labels(axes[0], marks, str(primary))
        axes[-1].set_xlabel(frequency_label(point.excitation_orders))
        fig.suptitle(title(point, study, params_text), fontsize="medium")
        if point.has_spectra and f.size >= 2:
            # labels are placed on the laid-out figure (overlaps are judged on the page)
            renderer = FigureCanvasAgg(fig).get_renderer()
            fig.draw_without_rendering()
            for i, (ax, name) in enumerate(zip(axes, names, strict=True)):
                boxes = _annotate_peaks(ax, *_peaks(point, i), renderer)
                _place_name(ax, name, renderer, boxes)
    return fig


def render(reader: StoreReader, out_dir: Path, fmt: str) -> list[Path]:
    """Write ``spectrum_<i>.<fmt>`` per computed ``/points/<i>`` with spectra; [] when there
    is none."""
    return render_points(
        reader, out_dir, fmt, "spectrum", figure, lambda p: p.has_spectra and p.frequency.size > 1
    )
