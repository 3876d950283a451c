"""``phase``: one figure per kept time history (``/points/<i>``): phase portrait + time series.

Left panel: state[:, 0] vs state[:, 1] over the last :data:`PHASE_PERIODS` forcing periods
(a thin line), with the stroboscopic points (the state at every integer multiple of the forcing
period T over the whole kept history) on top.  Right panel: state[:, 0] vs τ over the last
:data:`SERIES_PERIODS` periods, the stroboscopic instants marked.  The kept history is sampled
every ``stride`` integration steps, which in general does not divide the steps per period, so
the stroboscopic states are interpolated (cubic, from the four nearest samples) at t = kT
rather than taken from the nearest sample (which would smear a period-1 point over up to half
a sample spacing of phase).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np
from matplotlib.figure import Figure

from gearsweep.analysis.classify import MOTION_NAMES, motion_label
from gearsweep.plot._common import (
    DIRECTION_COLORS,
    _model_name,
    attr_json,
    attr_str,
    humanize,
    new_figure,
    save_figure,
    study_name,
    style,
    with_symbol,
)

PHASE_PERIODS = 50
SERIES_PERIODS = 10
FIGSIZE = (10.0, 4.6)
LINE_COLOR = DIRECTION_COLORS["independent"]
STROBE_COLOR = "#ff7f0e"
MAX_TITLE_PARAMS = 4


# --------------------------------------------------------------------------- pure helpers


def stroboscopic(t: np.ndarray, state: np.ndarray, period: float) -> tuple[np.ndarray, np.ndarray]:
    """(times kT, states there) for every multiple kT of ``period`` inside ``[t[0], t[-1]]``.

    ``t`` must be increasing.  A multiple within 1e-9 T of a sample takes that sample; others
    are interpolated with the cubic through the four nearest samples (linear at the ends).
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
    k0 = math.ceil((t[0] - eps) / period)
    k1 = math.floor((t[-1] + eps) / period)
    if k1 < k0:
        return empty
    tk = np.arange(k0, k1 + 1, dtype=float) * period
    n = t.size
    if n == 1:
        return tk[:1], y[:1].copy()
    j = np.clip(np.searchsorted(t, tk, side="right") - 1, 0, n - 2)  # t[j] <= tk < t[j+1]
    out = np.empty((tk.size, dim))
    cubic = (j >= 1) & (j <= n - 3)
    # linear where there are not two samples on either side
    lin = ~cubic
    if lin.any():
        jl = j[lin]
        w = (tk[lin] - t[jl]) / (t[jl + 1] - t[jl])
        out[lin] = (1 - w)[:, None] * y[jl] + w[:, None] * y[jl + 1]
    if cubic.any():
        jc = j[cubic]
        idx = jc[:, None] + np.arange(-1, 3)[None, :]  # (m, 4) sample indices
        tn = t[idx]
        x = tk[cubic][:, None]
        acc = np.zeros((jc.size, dim))
        for a in range(4):
            basis = np.ones(jc.size)
            for b in range(4):
                if b != a:
                    basis *= (x[:, 0] - tn[:, b]) / (tn[:, a] - tn[:, b])
            acc += basis[:, None] * y[idx[:, a]]
        out[cubic] = acc
    # exact hits keep the sample itself
    near = np.abs(t[j] - tk) <= eps
    out[near] = y[j[near]]
    near1 = np.abs(t[j + 1] - tk) <= eps
    out[near1] = y[j[near1] + 1]
    return tk, out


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


# --------------------------------------------------------------------------- store reading


@dataclass
class Point:
    """One ``/points/<i>`` group (the history is read into memory)."""

    index: int
    params: dict
    t: np.ndarray
    state: np.ndarray
    status: int = 0
    lyapunov: np.ndarray = field(default_factory=lambda: np.empty(0))
    motion: int | None = None
    period: int = 0

    @property
    def lle(self) -> float:
        lya = np.asarray(self.lyapunov, dtype=float).ravel()
        return float(lya[0]) if lya.size else float("nan")


def _model(name: str):
    try:
        from gearsweep.models import get_model

        return get_model(name)
    except Exception:  # unregistered or not importable: plot with generic labels
        return None


def forcing_period(model, params: dict) -> float | None:
    """The model's forcing period at ``params`` (defaults filled), or 2π/omega, or None."""
    if model is not None:
        try:
            full = model.defaults()
            full.update(params)
            value = float(model.period(full))
            if np.isfinite(value) and value > 0:
                return value
        except Exception:
            pass
    omega = params.get("omega")
    if isinstance(omega, int | float) and not isinstance(omega, bool) and omega > 0:
        return 2.0 * math.pi / float(omega)
    return None


def state_labels(store: h5py.File, model, dim: int) -> list[str]:
    """Axis labels of the state components: the model's symbols ("λ", "λ'") when there is one
    per component, else its state names, else ``/sweep`` ``state_names``, else y0, y1, ..."""
    labels: list[str] = []
    if model is not None:
        symbols = list(getattr(model, "observable_labels", []) or [])
        names = list(getattr(model, "state_names", []) or [])
        if len(symbols) == dim and len(names) == dim:
            labels = [str(s) for s in symbols]
        elif len(names) == dim:
            labels = [humanize(n) for n in names]
    if not labels and isinstance(store.get("sweep"), h5py.Group):
        names = attr_json(store["sweep"], "state_names", []) or []
        if isinstance(names, list) and len(names) == dim:
            labels = [humanize(n) for n in names]
    labels += [f"y{i}" for i in range(len(labels), dim)]
    return labels


def read_points(store: h5py.File) -> list[Point]:
    group = store.get("points")
    if not isinstance(group, h5py.Group):
        return []
    points = []
    for key in sorted((k for k in group if k.isdigit()), key=int):
        g = group[key]
        if not isinstance(g, h5py.Group) or "t" not in g or "state" not in g:
            continue
        t = np.asarray(g["t"][()], dtype=float).ravel()
        state = np.asarray(g["state"][()], dtype=float)
        if state.ndim == 1:
            state = state[:, None]
        n = min(t.size, state.shape[0])
        t, state = t[:n], state[:n]
        order = np.argsort(t, kind="stable")
        if np.any(np.diff(order) != 1):
            t, state = t[order], state[order]
        params = attr_json(g, "params", {}) or {}
        motion = g.attrs.get("motion")
        points.append(
            Point(
                index=int(key),
                params=params if isinstance(params, dict) else {},
                t=t,
                state=state,
                status=int(g.attrs.get("status", 0)),
                lyapunov=np.atleast_1d(np.asarray(g.attrs.get("lyapunov", []), dtype=float)),
                motion=None if motion is None else int(motion),
                period=int(g.attrs.get("period", 0)),
            )
        )
    return points


def title_params(
    points: list[Point], point: Point, sweep_parameter: str | None, model
) -> list[str]:
    """Names of the parameters shown in a point's title: the swept parameter, then those that
    differ between the points; for a lone point those that differ from the model defaults."""
    keys: list[str] = []
    if sweep_parameter and sweep_parameter in point.params:
        keys.append(sweep_parameter)
    for key in point.params:
        if key in keys:
            continue
        if any(p.params.get(key) != point.params[key] for p in points):
            keys.append(key)
    if not keys and model is not None:
        try:
            defaults = model.defaults()
        except Exception:
            defaults = {}
        keys = [
            k
            for k, v in point.params.items()
            if k in defaults and defaults[k] is not None and v != defaults[k]
        ]
    return keys[:MAX_TITLE_PARAMS]


def _param_text(name: str, value, model) -> str:
    symbol = None
    if model is not None:
        try:
            symbol = model.parameter(name).symbol
        except (KeyError, AttributeError):
            symbol = None
    return f"{with_symbol(name, symbol)} = {format_value(value)}"


# --------------------------------------------------------------------------- figure


def _tail(t: np.ndarray, periods: float, period: float | None, fallback: int) -> np.ndarray:
    if t.size == 0:
        return np.zeros(0, dtype=bool)
    if period is None:
        keep = np.zeros(t.size, dtype=bool)
        keep[-fallback:] = True
        return keep
    return t >= t[-1] - periods * period * (1 + 1e-9)


def figure(
    point: Point,
    labels: list[str],
    period: float | None,
    study: str,
    params_text: list[str],
) -> Figure:
    """The phase figure of one point (not saved)."""
    t, y = point.t, point.state
    finite = np.isfinite(t) & np.all(np.isfinite(y), axis=1)
    t, y = t[finite], y[finite]
    if y.shape[1] >= 2:
        x0, x1 = y[:, 0], y[:, 1]
        lab0, lab1 = labels[0], labels[1]
        yy = y
    else:  # one state: plot against its numerical derivative
        x0 = y[:, 0] if y.size else np.empty(0)
        x1 = np.gradient(x0, t) if x0.size > 1 else np.zeros_like(x0)
        lab0, lab1 = labels[0], f"d{labels[0]}/dτ"
        yy = np.column_stack([x0, x1])
    tk, yk = stroboscopic(t, yy, period) if period is not None else (np.empty(0), None)

    with style():
        fig = new_figure(FIGSIZE)
        ax_ph, ax_ts = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.0, 1.25]})
        if t.size == 0:
            for ax in (ax_ph, ax_ts):
                ax.text(
                    0.5,
                    0.5,
                    "no finite samples",
                    transform=ax.transAxes,
                    ha="center",
                    va="center",
                    color="0.4",
                )
        else:
            ph = _tail(t, PHASE_PERIODS, period, fallback=t.size)
            ax_ph.plot(
                x0[ph],
                x1[ph],
                "-",
                color=LINE_COLOR,
                lw=0.6,
                alpha=0.85,
                zorder=2,
                label=f"orbit, last {PHASE_PERIODS} periods" if period is not None else "orbit",
            )
            if tk.size:
                n_distinct = distinct_count(yk, yy)
                ms = 4.5 if n_distinct <= 64 else (2.0 if n_distinct <= 500 else 1.0)
                ax_ph.plot(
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
            fig.legend(
                loc="outside lower center",
                ncols=2,
                frameon=False,
                handlelength=1.6,
                columnspacing=1.4,
            )

            ts = _tail(t, SERIES_PERIODS, period, fallback=min(t.size, 500))
            ax_ts.plot(t[ts], x0[ts], "-", color=LINE_COLOR, lw=0.9, zorder=2)
            if tk.size:
                sel = tk >= t[ts][0]
                ax_ts.plot(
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
            ax_ts.set_xlim(t[ts][0], t[ts][-1])
        ax_ph.set_xlabel(lab0)
        ax_ph.set_ylabel(lab1)
        ax_ph.set_title("phase portrait", loc="left", fontsize="medium")
        ax_ts.set_xlabel("τ (dimensionless time)")
        ax_ts.set_ylabel(lab0)
        span = f"last {SERIES_PERIODS} periods" if period is not None else "end of history"
        ax_ts.set_title(
            f"time series, {span}" + (f" (T = {period:.4g})" if period is not None else ""),
            loc="left",
            fontsize="medium",
        )

        head = f"{study} — point {point.index}"
        if params_text:
            head += ": " + ", ".join(params_text)
        fig.suptitle(head + "\n" + _state_line(point))
    return fig


def _state_line(point: Point) -> str:
    if point.status != 0:
        try:
            from gearsweep.solvers.status import MESSAGES

            why = MESSAGES.get(point.status, f"status {point.status}")
        except Exception:
            why = f"status {point.status}"
        return f"failed: {why}"
    parts = []
    if point.motion is not None:
        if point.motion in MOTION_NAMES:
            parts.append(motion_label(point.motion, point.period))
        else:
            parts.append(f"motion {point.motion}")
    lle = point.lle
    parts.append(f"LLE λ1 = {lle:.4g}" if np.isfinite(lle) else "LLE not computed")
    return ", ".join(parts)


def render(store: h5py.File, out_dir: Path, fmt: str) -> list[Path]:
    """Write ``phase_<i>.<fmt>`` per ``/points/<i>``; [] when the store keeps no histories."""
    points = read_points(store)
    if not points:
        return []
    model = _model(_model_name(store))
    study = study_name(store, Path(store.filename))
    sweep = store.get("sweep")
    sweep_parameter = attr_str(sweep, "parameter") if isinstance(sweep, h5py.Group) else None
    paths = []
    for point in points:
        labels = state_labels(store, model, point.state.shape[1])
        period = forcing_period(model, point.params)
        keys = title_params(points, point, sweep_parameter, model)
        text = [_param_text(k, point.params[k], model) for k in keys]
        fig = figure(point, labels, period, study, text)
        paths.append(save_figure(fig, out_dir, f"phase_{point.index}", fmt))
    return paths
