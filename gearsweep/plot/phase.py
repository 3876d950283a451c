"""``phase``: one figure per kept time history (``/points/<i>``): phase portrait + time series.

Left panel: state[:, 0] vs state[:, 1] (for models with more than two states, the first two
observables: the mesh displacement and velocity) over the last :data:`PHASE_PERIODS` forcing periods
(a thin line), with the stroboscopic points (the state at every integer multiple of the forcing
period T over the whole kept history) on top. Right panel: state[:, 0] vs time over the last
:data:`SERIES_PERIODS` periods, the stroboscopic instants marked. T is the point's stored
``forcing_period``. The kept history is sampled every ``stride`` integration steps, which in
general does not divide the steps per period, so the stroboscopic states are interpolated
(cubic, from the four nearest samples) at t = kT rather than taken from the nearest sample
(which would smear a period-1 point over up to half a sample spacing of phase).

Points not computed yet (a partial store) have no figure.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from gearsweep.analysis.classify import MOTION_NAMES, motion_label
from gearsweep.plot.layers import (
    LINE_COLORS,
    figure_legend,
    fmt_lle,
    new_figure,
    no_data_text,
    save_figure,
    state_symbol,
    study_model,
    style,
    with_symbol,
    with_units,
    with_value_unit,
)
from gearsweep.solvers.status import MESSAGES, OK
from gearsweep.store import KeptPoint, StoreReader

PHASE_PERIODS = 50
SERIES_PERIODS = 10
FIGSIZE = (10.0, 4.6)
LINE_COLOR = LINE_COLORS["independent"]
STROBE_COLOR = "#ff7f0e"
MAX_TITLE_PARAMS = 4


# ------------------------------------------------------------------------------ pure helpers


def stroboscopic(t: np.ndarray, state: np.ndarray, period: float) -> tuple[np.ndarray, np.ndarray]:
    """(times kT, states there) for every multiple kT of ``period`` inside ``[t[0], t[-1]]``.

    ``t`` (T,) must be increasing, ``state`` is (T, dim). A multiple within 1e-9 T of a sample
    takes that sample; others are interpolated with the cubic through the four nearest samples
    (linear at the ends).
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(state, dtype=float)
    if y.ndim == 1:
        y = y[:, None]
    dim = y.shape[1] if y.ndim == 2 else 0
    empty = (np.empty(0), np.empty((0, dim)))
    if t.size == 0 or not (np.isfinite(period) and period > 0):
        return empty
    eps = 1e-9 * period
    k0, k1 = math.ceil((t[0] - eps) / period), math.floor((t[-1] + eps) / period)
    if k1 < k0:
        return empty
    tk = np.arange(k0, k1 + 1, dtype=float) * period
    n = t.size
    if n == 1:
        return tk[:1], y[:1].copy()
    j = np.clip(np.searchsorted(t, tk, side="right") - 1, 0, n - 2)  # t[j] <= tk < t[j+1]
    out = np.empty((tk.size, dim))
    cubic = (j >= 1) & (j <= n - 3)
    lin = ~cubic  # linear where there are not two samples on either side
    if lin.any():
        jl = j[lin]
        w = (tk[lin] - t[jl]) / (t[jl + 1] - t[jl])
        out[lin] = (1 - w)[:, None] * y[jl] + w[:, None] * y[jl + 1]
    if cubic.any():
        out[cubic] = _lagrange4(t, y, j[cubic], tk[cubic])
    near = np.abs(t[j] - tk) <= eps  # exact hits keep the sample itself
    out[near] = y[j[near]]
    near1 = np.abs(t[j + 1] - tk) <= eps
    out[near1] = y[j[near1] + 1]
    return tk, out


def _lagrange4(t: np.ndarray, y: np.ndarray, j: np.ndarray, x: np.ndarray) -> np.ndarray:
    """The cubic through samples j-1 .. j+2 evaluated at x, (m,) each -> (m, dim)."""
    idx = j[:, None] + np.arange(-1, 3)[None, :]  # (m, 4) sample indices
    tn = t[idx]
    acc = np.zeros((j.size, y.shape[1]))
    for a in range(4):
        basis = np.ones(j.size)
        for b in range(4):
            if b != a:
                basis *= (x - tn[:, b]) / (tn[:, a] - tn[:, b])
        acc += basis[:, None] * y[idx[:, a]]
    return acc


def distinct_count(
    points: np.ndarray, reference: np.ndarray | None = None, rel: float = 1e-3
) -> int:
    """Number of distinct rows of ``points`` at a resolution of ``rel`` x the range of
    ``reference`` (the whole trajectory; ``points`` themselves when None)."""
    pts = np.asarray(points, dtype=float)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if pts.shape[0] == 0:
        return 0
    ref = pts if reference is None else np.asarray(reference, dtype=float)
    ref = ref[np.all(np.isfinite(ref), axis=1)]
    scale = np.ptp(ref, axis=0) if ref.shape[0] else np.zeros(pts.shape[1])
    scale = np.where(scale > 0, scale * rel, 1.0)
    return int(np.unique(np.round(pts / scale), axis=0).shape[0])


def format_value(value) -> str:
    if isinstance(value, bool) or value is None:
        return str(value)
    if isinstance(value, int | float):
        return f"{float(value):.6g}"
    return json.dumps(value, separators=(",", ":"))


def forcing_period(point: KeptPoint) -> float | None:
    """The point's stored forcing period T (None when not finite and positive)."""
    period = float(point.forcing_period)
    return period if math.isfinite(period) and period > 0 else None


def state_labels(point: KeptPoint) -> list[str]:
    """Axis labels of the state components: symbol from the stored name, with its unit."""
    units = list(point.state_units) + ["-"] * len(point.component)
    return [with_units(state_symbol(n), u) for n, u in zip(point.component, units, strict=False)]


def title_params(points: list[KeptPoint], point: KeptPoint, swept: str | None) -> list[str]:
    """Parameters shown in a point's title: the swept parameter, those the ``points:`` entry
    sets, then those that differ between the points (at most :data:`MAX_TITLE_PARAMS`)."""
    keys = [swept] if swept and swept in point.params else []
    keys += [k for k in point.overrides if k in point.params]
    keys += [k for k in point.params if any(p.params.get(k) != point.params[k] for p in points)]
    return list(dict.fromkeys(keys))[:MAX_TITLE_PARAMS]


def param_text(name: str, value, symbols: dict[str, str]) -> str:
    """'backlash b = 0.9' (the symbol where the store gives one)."""
    return f"{with_symbol(name, symbols.get(name))} = {format_value(value)}"


def state_line(point: KeptPoint) -> str:
    """'period-1, LLE λ1 = -0.03 1/τ', or 'failed: <message>'."""
    if point.status != OK:
        why = point.status_message or MESSAGES.get(point.status, f"status {point.status}")
        return f"failed: {why}"
    motion = int(point.motion)
    parts = [motion_label(motion, point.period) if motion in MOTION_NAMES else f"motion {motion}"]
    lle = point.lle
    if np.isfinite(lle):
        parts.append(with_value_unit(f"LLE λ1 = {fmt_lle(lle)}", point.lle_unit))
    else:
        parts.append("LLE not computed")
    return ", ".join(parts)


# ------------------------------------------------------------------------------ figure


def _tail(t: np.ndarray, periods: float, period: float | None, fallback: int) -> np.ndarray:
    if t.size == 0:
        return np.zeros(0, dtype=bool)
    if period is None:
        keep = np.zeros(t.size, dtype=bool)
        keep[-fallback:] = True
        return keep
    return t >= t[-1] - periods * period * (1 + 1e-9)


def _phase_coordinates(point: KeptPoint):
    """(t (T,), xy (T, 2), labels): the finite samples of the history, the two plotted
    coordinates and their axis labels: for a model with more than two states, its first two
    observables (every built-in gear model's mesh displacement and velocity: x1 vs y1 of a
    multi-DOF model says little); else the state's first two, or a lone state and its
    numerical derivative."""
    t, y = point.history()
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float).reshape(len(t), max(len(point.component), 1))
    obs = np.asarray(point.observables, dtype=float)
    if len(point.component) > 2 and obs.ndim == 2 and obs.shape[1] >= 2 and len(obs) == len(t):
        y = obs[:, :2]
        units = list(point.observable_units) + ["-", "-"]
        symbols = list(point.observable_symbols) or list(point.observable)
        labels = [with_units(symbols[k], units[k]) for k in range(2)]
    else:
        labels = state_labels(point) or ["y0"]
    finite = np.isfinite(t) & np.all(np.isfinite(y), axis=1)
    t, y = t[finite], y[finite]
    if y.shape[1] >= 2:
        return t, y[:, :2], labels[:2]
    x0 = y[:, 0] if y.size else np.empty(0)
    x1 = np.gradient(x0, t) if x0.size > 1 else np.zeros_like(x0)
    return t, np.column_stack([x0, x1]), [labels[0], f"d{labels[0]}/dt"]


def _draw_portrait(ax, xy, tail, tk, yk, period: float | None) -> None:
    ax.plot(
        xy[tail, 0],
        xy[tail, 1],
        "-",
        color=LINE_COLOR,
        lw=0.6,
        alpha=0.85,
        zorder=2,
        label=f"orbit, last {PHASE_PERIODS} periods" if period is not None else "orbit",
    )
    if tk.size:
        n_distinct = distinct_count(yk, xy)
        ms = 4.5 if n_distinct <= 64 else (2.0 if n_distinct <= 500 else 1.0)
        ax.plot(
            yk[:, 0],
            yk[:, 1],
            ls="none",
            marker="o",
            ms=ms,
            mew=0.5 if ms > 2 else 0,
            mec="0.15",
            color=STROBE_COLOR,
            zorder=3,
            rasterized=tk.size > 500,
            label=f"stroboscopic, t = kT ({tk.size} periods)",
        )


def _draw_series(ax, t, x0, tk, yk, period: float | None) -> None:
    ts = _tail(t, SERIES_PERIODS, period, fallback=min(t.size, 500))
    ax.plot(t[ts], x0[ts], "-", color=LINE_COLOR, lw=0.9, zorder=2)
    if tk.size:
        sel = tk >= t[ts][0]
        ax.plot(
            tk[sel],
            yk[sel, 0],
            ls="none",
            marker="o",
            ms=3.5,
            mew=0.5,
            mec="0.15",
            color=STROBE_COLOR,
            zorder=3,
        )
    ax.set_xlim(t[ts][0], t[ts][-1])


def figure(point: KeptPoint, study: str, params_text: list[str]) -> Figure:
    """The phase figure of one kept point (not saved).

    Parameters
    ----------
    point : the ``points:`` entry, with its history, forcing period and units
    study : study name for the title
    params_text : 'name symbol = value' of the parameters to show in the title
    """
    t, xy, (lab0, lab1) = _phase_coordinates(point)
    period = forcing_period(point)
    tk, yk = stroboscopic(t, xy, period) if period is not None else (np.empty(0), None)
    with style():
        fig = new_figure(FIGSIZE)
        ax_ph, ax_ts = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.0, 1.25]})
        if t.size == 0:
            for ax in (ax_ph, ax_ts):
                no_data_text(ax, "no finite samples")
        else:
            tail = _tail(t, PHASE_PERIODS, period, fallback=t.size)
            _draw_portrait(ax_ph, xy, tail, tk, yk, period)
            figure_legend(fig, ax_ph.get_legend_handles_labels()[0], ncols=2)
            _draw_series(ax_ts, t, xy[:, 0], tk, yk, period)
        ax_ph.set_xlabel(lab0)
        ax_ph.set_ylabel(lab1)
        ax_ph.set_title("phase portrait", loc="left", fontsize="medium")
        ax_ts.set_xlabel(with_units("time", point.time_unit))
        ax_ts.set_ylabel(lab0)
        span = f"last {SERIES_PERIODS} periods" if period is not None else "end of history"
        if period is not None:
            span += f" ({with_value_unit(f'T = {period:.4g}', point.time_unit)})"
        ax_ts.set_title(f"time series, {span}", loc="left", fontsize="medium")
        head = f"{study} — point {point.index}"
        if params_text:
            head += ": " + ", ".join(params_text)
        fig.suptitle(head + "\n" + state_line(point))
    return fig


def parameter_symbols(reader: StoreReader) -> tuple[str | None, dict[str, str]]:
    """(swept parameter, {parameter: symbol}) from the store's sweep lines and stochastic
    study (the parameters whose symbols a store records)."""
    symbols: dict[str, str] = {}
    swept = None
    for line in reader.lines():
        swept = swept or line.parameter
        symbols[line.parameter] = line.parameter_symbol
    record = reader.stochastic()
    if record is not None:
        symbols.setdefault(record.parameter, record.parameter_symbol)
    return swept, symbols


def render_points(
    reader: StoreReader,
    out_dir: Path,
    fmt: str,
    stem: str,
    draw: Callable[[KeptPoint, str, list[str]], Figure],
    shows: Callable[[KeptPoint], bool] = lambda point: True,
) -> list[Path]:
    """``<stem>_<i>.<fmt>`` drawn by ``draw(point, study, params_text)`` for every computed
    ``/points/<i>`` that ``shows``; the title names the parameters that differ between the
    computed points. [] when none is shown."""
    points = [p for p in reader.points() if p.done]
    shown = [p for p in points if shows(p)]
    if not shown:
        return []
    study, _ = study_model(reader)
    swept, symbols = parameter_symbols(reader)
    paths = []
    for point in shown:
        keys = title_params(points, point, swept)
        text = [param_text(k, point.params[k], symbols) for k in keys]
        paths.append(save_figure(draw(point, study, text), out_dir, f"{stem}_{point.index}", fmt))
    return paths


def render(reader: StoreReader, out_dir: Path, fmt: str) -> list[Path]:
    """Write ``phase_<i>.<fmt>`` per computed ``/points/<i>``; [] when there is none."""
    return render_points(reader, out_dir, fmt, "phase", figure)
