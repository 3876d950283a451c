"""``scalogram``: the Morlet wavelet time–frequency diagram of one kept point (``/points/<i>``).

One figure per computed kept point with observable samples: the continuous complex Morlet
wavelet transform (:func:`gearsweep.analysis.wavelet.scalogram` with the wavelet
:data:`WAVELET`, amplitude in the unit of the observable) of the first spectrum observable
(the first observable of the model when the point has no spectra) over the last
:data:`PERIODS` forcing periods of the kept history, or all of it when it is shorter.
Nothing is decimated: the transform runs on every kept sample, ``dt = t[1] - t[0]``.

Bottom panel: amplitude vs time in forcing periods (t / T) and frequency in multiples of the
mesh frequency ωh (orders: f = order / T cycles per time unit), from :data:`MIN_ORDER` to the
highest order of the point's spectra (:data:`DEFAULT_MAX_ORDER` without spectra) but at most
:data:`NYQUIST_FRACTION` of the Nyquist frequency; a logarithmic colour scale over
:data:`DECADES` decades below the largest amplitude, so that the harmonics beside the
dominant order show. The cone of influence (edge effects of the transform,
:func:`gearsweep.analysis.wavelet.cone_of_influence`) is greyed and hatched. Top panel: the
time series itself over the same span.

The wavelet ``cmor8-2.0`` (bandwidth B = 8, centre frequency C = 2) resolves frequency to
about 4 % of the frequency (Gaussian standard deviation ``f / (2π C sqrt(B / 2))``), so that
the mesh harmonics ωh, 2ωh, 3ωh … and subharmonics such as ωh/2 are separate bands, at a time
resolution of about four periods of the frequency analysed; the analysis module's default
``cmor1.5-1.0`` smears ωh over 0.7–1.5 orders.

Points not computed yet (a partial store) have no figure.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib import colors as mcolors
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from gearsweep.analysis.wavelet import cone_of_influence, scalogram
from gearsweep.plot.layers import (
    LINE_COLORS,
    figure_legend,
    humanize,
    new_figure,
    no_data_text,
    style,
    with_symbol,
    with_units,
    wrap_parts,
)
from gearsweep.plot.phase import forcing_period, render_points, state_line
from gearsweep.plot.spectrum import TITLE_CHARS, frequency_label
from gearsweep.store import KeptPoint, StoreReader

#: the complex Morlet wavelet "cmorB-C"
WAVELET = "cmor8-2.0"
#: forcing periods transformed (the end of the kept history)
PERIODS = 64
#: lowest order analysed
MIN_ORDER = 0.05
#: highest order analysed for a point without spectra
DEFAULT_MAX_ORDER = 4.0
#: highest frequency analysed, a fraction of the Nyquist frequency
NYQUIST_FRACTION = 0.8
#: frequencies (rows) of the scalogram, evenly spaced in orders
N_FREQUENCIES = 240
#: at most this many time columns of the image (the transform itself uses every sample)
MAX_COLUMNS = 1600
#: decades of the colour scale below the largest amplitude
DECADES = 3.0
WIDTH, HEIGHT = 4.2, 4.9
COLORMAP = "magma"
LINE_COLOR = LINE_COLORS["independent"]
COI_FACE = (0.55, 0.55, 0.55, 0.55)
COI_HATCH = "////"
COI_LABEL = "cone of influence (edge effects)"
TIME_LABEL = "time t/T (forcing periods)"


# ------------------------------------------------------------------------------ pure helpers


def signal_index(point: KeptPoint) -> int | None:
    """Column of ``point.observables`` transformed: the first spectrum observable, else the
    first observable; None when the point has no observable samples."""
    names = list(point.observable)
    obs = np.asarray(point.observables)
    if obs.ndim != 2 or obs.shape[1] == 0 or not names:
        return None
    if point.has_spectra and point.spectral and point.spectral[0] in names:
        return names.index(point.spectral[0])
    return 0


def window(point: KeptPoint, periods: int = PERIODS) -> tuple[np.ndarray, np.ndarray, int]:
    """(t, x, periods) of the transformed span: the last ``min(periods, available)`` whole
    forcing periods of the kept history of :func:`signal_index` (all of it when shorter than
    one period or without a forcing period); empty arrays when there is nothing to transform.
    """
    j = signal_index(point)
    n = int(point.n_samples)
    if j is None or n < 2:
        return np.empty(0), np.empty(0), 0
    t = np.asarray(point.t[:n], dtype=float)
    x = np.asarray(point.observables[:n, j], dtype=float)
    finite = np.isfinite(t) & np.isfinite(x)
    if not finite.all():  # the trailing run of finite samples
        bad = np.flatnonzero(~finite)
        t, x = t[bad[-1] + 1 :], x[bad[-1] + 1 :]
    if t.size < 2:
        return np.empty(0), np.empty(0), 0
    dt = float(t[1] - t[0])
    period = forcing_period(point)
    if period is None or not dt > 0:
        return t, x, 0
    available = int(math.floor((t[-1] - t[0] + dt) / period + 1e-6))
    use = min(int(periods), available)
    if use < 1:
        return t, x, 0
    count = min(t.size, int(round(use * period / dt)))
    return t[-count:], x[-count:], use


def orders(point: KeptPoint, dt: float, period: float, n: int = N_FREQUENCIES) -> np.ndarray:
    """(n,) orders analysed: :data:`MIN_ORDER` to min(highest spectrum order,
    :data:`NYQUIST_FRACTION` of the Nyquist order ``0.5 T / dt``), evenly spaced; empty when
    that range is empty."""
    f = np.asarray(point.frequency, dtype=float)
    f = f[np.isfinite(f)]
    top = float(f.max()) if point.has_spectra and f.size else DEFAULT_MAX_ORDER
    top = min(top, NYQUIST_FRACTION * 0.5 * period / dt)
    if not top > MIN_ORDER:
        return np.empty(0)
    return np.linspace(MIN_ORDER, top, n)


def coi_widths(mask: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(left, right) widths in time units of the cone of influence of each row of ``mask``
    (n_freq, n) (True inside the cone), from the record's start and end."""
    mask = np.asarray(mask, dtype=bool)
    n = mask.shape[1]
    left = np.where(mask.all(axis=1), n, np.argmin(mask, axis=1))
    right = np.where(mask.all(axis=1), n, np.argmin(mask[:, ::-1], axis=1))
    return left * dt, right * dt


def columns(n: int, cap: int = MAX_COLUMNS) -> np.ndarray:
    """Every ``ceil(n / cap)``-th column index of an image of ``n`` columns."""
    return np.arange(0, n, max(1, math.ceil(n / cap)))


def ridge_orders(image: np.ndarray, extent: tuple[float, float, float, float]) -> np.ndarray:
    """Order of the largest amplitude in each column of a scalogram image (rows evenly spaced
    from ``extent[2]`` to ``extent[3]``, the cell edges, origin lower)."""
    image = np.ma.filled(np.ma.masked_invalid(np.asarray(image, dtype=float)), -np.inf)
    n_rows = image.shape[0]
    lo, hi = extent[2], extent[3]
    centres = lo + (np.arange(n_rows) + 0.5) * (hi - lo) / n_rows
    return centres[np.argmax(image, axis=0)]


# ------------------------------------------------------------------------------ text


def signal_label(point: KeptPoint, j: int) -> tuple[str, str, str]:
    """(name with symbol, symbol, unit) of observable ``j``."""
    names, symbols, units = point.observable, point.observable_symbols, point.observable_units
    sym = str(symbols[j]).strip() if j < len(symbols) else ""
    unit = str(units[j]) if j < len(units) else "-"
    return with_symbol(names[j], sym), sym or humanize(names[j]), unit


def title(point: KeptPoint, study: str, params_text: list[str], periods: int, dt: float) -> str:
    """'study — point i · b = 0.9' / 'period-1, LLE …' / what was transformed."""
    head = wrap_parts([f"{study} — point {point.index}", *params_text], TITLE_CHARS)
    period = forcing_period(point)
    parts = [f"Morlet {WAVELET}", f"last {periods} periods" if periods else "whole history"]
    if period is not None and math.isfinite(dt) and dt > 0:
        parts.append(f"dt = T/{period / dt:.4g}")
    return "\n".join([head, state_line(point), "wavelet: " + ", ".join(parts)])


# ------------------------------------------------------------------------------ figure


def _draw_cone(ax, y: np.ndarray, left: np.ndarray, right: np.ndarray, x0, x1) -> None:
    mid = 0.5 * (x0 + x1)
    style_ = {"facecolor": COI_FACE, "edgecolor": "0.25", "hatch": COI_HATCH, "lw": 0, "zorder": 3}
    ax.fill_betweenx(y, x0, np.minimum(x0 + left, mid), gid="coi", **style_)
    ax.fill_betweenx(y, np.maximum(x1 - right, mid), x1, gid="coi", **style_)
    edge = {"color": "white", "lw": 0.8, "ls": "--", "zorder": 4}
    ax.plot(np.minimum(x0 + left, mid), y, **edge)
    ax.plot(np.maximum(x1 - right, mid), y, **edge)


def figure(point: KeptPoint, study: str, params_text: list[str]) -> Figure:
    """The scalogram figure of one kept point (not saved).

    Parameters
    ----------
    point : KeptPoint
        A computed ``points:`` entry with observable samples and its forcing period.
    study : str
        Study name for the title.
    params_text : list of str
        'name symbol = value' of the parameters to show in the title.

    Returns
    -------
    matplotlib.figure.Figure
        Top axes: the time series; bottom axes: the scalogram, an image (``gid``
        "scalogram", origin lower) whose extent is the cell edges in t / T and orders, with
        a colour bar.
    """
    t, x, periods = window(point)
    period = forcing_period(point)
    j = signal_index(point)
    with style():
        fig = new_figure((WIDTH, HEIGHT))
        ax_ts, ax_sc = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [1.0, 2.6]})
        dt = float(t[1] - t[0]) if t.size > 1 else math.nan
        y = orders(point, dt, period) if period is not None and t.size > 1 else np.empty(0)
        if y.size == 0 or j is None:
            why = "no forcing period" if period is None else "no samples to transform"
            for ax in (ax_ts, ax_sc):
                no_data_text(ax, why)
            fig.suptitle(f"{study} — point {point.index}\n{state_line(point)}", fontsize="medium")
            return fig
        name, sym, unit = signal_label(point, j)
        f = y / period
        amplitude, _ = scalogram(x, dt, f, WAVELET)
        left, right = coi_widths(cone_of_influence(x.size, dt, f, WAVELET), dt)
        tau = t / period
        x0, x1 = tau[0] - 0.5 * dt / period, tau[-1] + 0.5 * dt / period

        ax_ts.plot(tau, x, "-", color=LINE_COLOR, lw=0.5)
        ax_ts.set_ylabel(with_units(sym, unit))
        ax_ts.set_title(name, loc="left", fontsize="small")
        ax_ts.tick_params(labelbottom=False)

        cols = columns(x.size)
        image = amplitude[:, cols]
        step = (y[-1] - y[0]) / max(y.size - 1, 1)
        dx = (cols[1] - cols[0]) * dt / period if cols.size > 1 else dt / period
        extent = (
            tau[cols[0]] - 0.5 * dx,
            tau[cols[-1]] + 0.5 * dx,
            y[0] - 0.5 * step,
            y[-1] + 0.5 * step,
        )
        top = float(np.nanmax(amplitude)) if np.isfinite(amplitude).any() else 1.0
        top = top if top > 0 else 1.0
        norm = mcolors.LogNorm(vmin=top * 10.0**-DECADES, vmax=top, clip=True)
        im = ax_sc.imshow(
            image,
            origin="lower",
            aspect="auto",
            extent=extent,
            cmap=COLORMAP,
            norm=norm,
            gid="scalogram",
            zorder=1,
        )
        _draw_cone(ax_sc, y, left / period, right / period, x0, x1)
        ax_sc.set_xlim(x0, x1)
        ax_sc.set_ylim(extent[2], extent[3])
        ax_sc.grid(False)
        ax_sc.set_xlabel(TIME_LABEL)
        ax_sc.set_ylabel(frequency_label(point.excitation_orders))
        bar = fig.colorbar(im, ax=[ax_ts, ax_sc], location="right", shrink=0.72, anchor=(0, 0))
        bar.set_label(with_units(f"amplitude of {sym}", unit))
        handles = [Patch(facecolor=COI_FACE, edgecolor="0.25", hatch=COI_HATCH, label=COI_LABEL)]
        figure_legend(fig, handles)
        fig.suptitle(title(point, study, params_text, periods, dt), fontsize="medium")
    return fig


def render(reader: StoreReader, out_dir: Path, fmt: str) -> list[Path]:
    """Write ``scalogram_<i>.<fmt>`` per computed ``/points/<i>`` with observable samples; []
    when there is none."""
    return render_points(
        reader,
        out_dir,
        fmt,
        "scalogram",
        figure,
        lambda p: signal_index(p) is not None and int(p.n_samples) > 1,
    )
