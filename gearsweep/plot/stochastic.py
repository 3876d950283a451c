"""Figures of a stochastic study (``/stochastic``, seed 000 §3): σc²(μ), R(μ, σ²), LLE samples.

``critical_variance``
    Top: the deterministic LLE map (``map/lle`` vs ``map/values``, the refined quadrature grid)
    with the LLE = 0 line, the chaotic ranges shaded and the critical values as thin vertical
    lines; above it a small bifurcation strip when the store also holds a ``/sweep``.  Bottom
    (shared x): the critical variance σc²(μ) of ``critical_curve`` on a log axis (Monte Carlo
    and quadrature in two colours) with the grid means' ``critical_variance`` as markers, so
    the stable intervals of the map line up with the curve.
``chaotic_index``
    Heat map of the chaotic index R(μ, σ²) in percent, values written in the cells for grids
    up to 12 x 12; a second panel with the quadrature R when a Monte Carlo study also ran the
    quadrature.
``lle_histograms``
    (Monte Carlo only) a grid of histograms of the sampled LLE per (μ, σ²), at most 8 x 8
    (evenly spaced rows / columns of larger grids), the threshold marked.

Stores are only read; each kind returns [] when the store has no (usable) ``/stochastic``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import h5py
import matplotlib
import numpy as np
from matplotlib import colors as mcolors
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from gearsweep.plot._common import (
    CHAOS_COLOR,
    CHAOS_LABEL,
    DEFAULT_CHAOTIC_CODE,
    FAILED_COLOR,
    FIGSIZE,
    Sweep,
    _model_name,
    attr_json,
    attr_str,
    chaos_layers,
    chaotic_spans,
    code_named_chaotic,
    dot_size,
    finish,
    humanize,
    new_figure,
    read_sweep,
    save_figure,
    study_name,
    style,
    with_symbol,
    with_units,
)

LLE_LABEL = r"$\lambda_1$ (LLE)"
SIGMA_C2 = r"$\sigma_c^2$"
MC_COLOR = "#1f77b4"
QUAD_COLOR = "#ff7f0e"
MAP_COLOR = "#1f4e8c"
CRITICAL_COLOR = "0.3"
BELOW_COLOR = "#6b8fc4"  # histogram bars at or below the threshold
ABOVE_COLOR = "#8e44ad"  # ... above it (chaotic samples)
CMAP = "magma_r"
MAX_ANNOTATED = 12  # heat-map cells are annotated up to this many rows and columns
MAX_HIST = 8  # at most this many histogram rows and columns
MAX_CRITICAL_LABELS = 10
METHOD_NAMES = {"monte_carlo": "Monte Carlo", "quadrature": "quadrature", "both": "Monte Carlo"}


# --------------------------------------------------------------------------- pure helpers


def pick_indices(n: int, cap: int = MAX_HIST) -> np.ndarray:
    """At most ``cap`` evenly spaced indices of ``range(n)``, first and last included."""
    if n <= 0:
        return np.empty(0, dtype=int)
    if n <= cap:
        return np.arange(n)
    return np.unique(np.round(np.linspace(0, n - 1, cap)).astype(int))


def fmt_value(x: float) -> str:
    """Compact tick / title text of a grid value (3 significant digits, no trailing zeros)."""
    x = float(x)
    if not math.isfinite(x):
        return "–"
    if x == 0:
        return "0"
    if abs(x) < 1e-3 or abs(x) >= 1e4:
        mant, exp = f"{x:.2e}".split("e")
        mant = mant.rstrip("0").rstrip(".")
        return f"{mant}e{int(exp)}"
    return f"{x:.3g}"


def fmt_percent(r: float) -> str:
    r = float(r)
    if not math.isfinite(r):
        return "–"
    if r == 0:
        return "0"
    if 0 < r < 0.005:
        return "<0.01"
    if r >= 99.95:
        return "100"
    if r >= 10:
        return f"{r:.0f}"
    if r >= 1:
        return f"{r:.1f}"
    return f"{r:.2f}"


@dataclass
class CellAxis:
    """How one grid (means or variances) is laid out on a heat-map axis.

    ``mode`` is "linear" (evenly spaced values), "log" (positive, evenly spaced in log) or
    "index" (anything else: equal cells at 0, 1, ... labelled with the values).
    """

    mode: str
    edges: np.ndarray
    centres: np.ndarray
    values: np.ndarray

    @classmethod
    def of(cls, values: np.ndarray) -> CellAxis:
        v = np.asarray(values, dtype=float)
        n = v.size
        if n >= 2 and np.all(np.isfinite(v)) and np.all(np.diff(v) > 0):
            d = np.diff(v)
            if np.allclose(d, d[0], rtol=1e-3, atol=0.0):
                edges = np.concatenate([[v[0] - d[0] / 2], v[:-1] + d / 2, [v[-1] + d[-1] / 2]])
                return cls("linear", edges, v.copy(), v)
            if n >= 3 and v[0] > 0:
                lv = np.log(v)
                ld = np.diff(lv)
                if np.allclose(ld, ld[0], rtol=1e-3, atol=0.0):
                    le = np.concatenate(
                        [[lv[0] - ld[0] / 2], lv[:-1] + ld / 2, [lv[-1] + ld[-1] / 2]]
                    )
                    return cls("log", np.exp(le), v.copy(), v)
        idx = np.arange(n, dtype=float)
        return cls("index", np.arange(n + 1, dtype=float) - 0.5, idx, v)

    def apply(self, ax, which: str) -> None:
        """Scale, limits and ticks of ``ax``'s ``which`` ("x" or "y") axis."""
        set_scale = ax.set_xscale if which == "x" else ax.set_yscale
        set_lim = ax.set_xlim if which == "x" else ax.set_ylim
        set_ticks = ax.set_xticks if which == "x" else ax.set_yticks
        set_scale("log" if self.mode == "log" else "linear")
        set_lim(self.edges[0], self.edges[-1])
        n = self.values.size
        if self.mode == "index" or n <= MAX_ANNOTATED:
            pick = pick_indices(n, MAX_ANNOTATED)
            set_ticks(self.centres[pick], [fmt_value(x) for x in self.values[pick]])
            if which == "x" and n > 6:
                ax.tick_params(axis="x", labelrotation=45)
            if self.mode == "log":  # no extra minor-tick labels between the cells
                (ax.xaxis if which == "x" else ax.yaxis).set_minor_formatter("")


def _text_color(rgba) -> str:
    r, g, b = mcolors.to_rgb(rgba)
    return "black" if 0.299 * r + 0.587 * g + 0.114 * b > 0.5 else "white"


# --------------------------------------------------------------------------- store reading


def _array(group: h5py.Group, name: str, shape: tuple | None = None) -> np.ndarray | None:
    """``group[name]`` as a float array, or None if absent or not of ``shape`` (None entries
    match anything; the length of ``shape`` fixes the number of dimensions)."""
    ds = group.get(name)
    if not isinstance(ds, h5py.Dataset):
        return None
    try:
        data = np.asarray(ds[()], dtype=float)
    except (TypeError, ValueError):
        return None
    if shape is not None:
        if data.ndim != len(shape):
            if len(shape) == 1 and data.size and data.ndim == 0:
                data = data.reshape(1)
            else:
                return None
        if any(s is not None and s != d for s, d in zip(shape, data.shape, strict=True)):
            return None
    return data


def _int_attr(obj, name: str) -> int | None:
    try:
        return int(obj.attrs[name]) if name in obj.attrs else None
    except (TypeError, ValueError):
        return None


def _float_attr(obj, name: str) -> float | None:
    try:
        return float(obj.attrs[name]) if name in obj.attrs else None
    except (TypeError, ValueError):
        return None


def _chaotic_code(ds) -> int:
    codes = attr_json(ds, "motion_codes") if ds is not None else None
    code = code_named_chaotic(codes) if isinstance(codes, dict) else None
    return DEFAULT_CHAOTIC_CODE if code is None else code


@dataclass
class Stochastic:
    """The ``/stochastic`` group, read into memory (grids sorted ascending)."""

    study: str
    model: str
    parameter: str
    parameter_label: str
    parameter_units: str | None
    distribution: str
    method: str
    threshold: float
    criterion: str
    confidence: float | None
    samples: int | None
    mean: np.ndarray | None = None
    variance: np.ndarray | None = None
    chaotic_index: np.ndarray | None = None  # primary method, (m, v), percent
    chaotic_index_ci: np.ndarray | None = None  # (m, v, 2), percent
    lle_mean: np.ndarray | None = None
    lle_std: np.ndarray | None = None
    critical_variance: np.ndarray | None = None  # (m,)
    sample_lle: np.ndarray | None = None  # (m, v, N)
    critical_values: np.ndarray | None = None
    quad_chaotic_index: np.ndarray | None = None  # present for method "both"
    quad_lle_mean: np.ndarray | None = None
    quad_critical_variance: np.ndarray | None = None
    map_values: np.ndarray | None = None
    map_lle: np.ndarray | None = None
    map_motion: np.ndarray | None = None
    map_chaotic_code: int = DEFAULT_CHAOTIC_CODE
    curve_mean: np.ndarray | None = None
    curve_mc: np.ndarray | None = None
    curve_quad: np.ndarray | None = None
    lle_units: str | None = None

    # ---- names and labels

    @property
    def primary(self) -> str:
        """ "Monte Carlo" or "quadrature": the method of ``chaotic_index``."""
        if self.method in METHOD_NAMES:
            return METHOD_NAMES[self.method]
        return "Monte Carlo" if self.sample_lle is not None else "quadrature"

    @property
    def primary_color(self) -> str:
        return MC_COLOR if self.primary == "Monte Carlo" else QUAD_COLOR

    @property
    def symbol(self) -> str:
        return with_symbol(self.parameter, self.parameter_label)

    @property
    def xlabel(self) -> str:
        """'μ (mean backlash b)' — the mean of the random parameter (same axis as b)."""
        return with_units(f"μ (mean {self.symbol})", self.parameter_units)

    @property
    def value_label(self) -> str:
        return with_units(self.symbol, self.parameter_units)

    def title(self) -> str:
        text = self.study
        if self.model:
            text = f"{text} — {self.model}"
        return f"{text}\n{self.subtitle()}"

    def subtitle(self) -> str:
        method = {
            "monte_carlo": "Monte Carlo",
            "quadrature": "quadrature",
            "both": "Monte Carlo + quadrature",
        }.get(self.method, humanize(self.method))
        parts = [f"{humanize(self.distribution)} {self.symbol}", method]
        if self.samples and self.method != "quadrature":
            parts.append(f"N = {self.samples}")
        parts.append(f"chaotic: LLE > {fmt_value(self.threshold)}")
        if self.criterion:
            crit = humanize(self.criterion)
            if self.confidence is not None:
                crit = f"{crit}, {self.confidence:.0%}"
            parts.append(f"σc²: {crit}")
        # at most ~70 characters a line
        lines, line = [], ""
        for part in parts:
            if line and len(line) + len(part) + 3 > 70:
                lines.append(line)
                line = part
            else:
                line = f"{line} · {part}" if line else part
        return "\n".join([*lines, line])

    # ---- what is there

    @property
    def n_mean(self) -> int:
        return 0 if self.mean is None else int(self.mean.size)

    @property
    def n_variance(self) -> int:
        return 0 if self.variance is None else int(self.variance.size)

    @property
    def has_map(self) -> bool:
        return bool(
            self.map_values is not None and self.map_lle is not None and self.map_values.size
        )

    @property
    def has_critical(self) -> bool:
        curve = self.curve_mean is not None and (
            self.curve_mc is not None or self.curve_quad is not None
        )
        return bool(curve or self.critical_variance is not None)

    @property
    def has_index(self) -> bool:
        return self.chaotic_index is not None and self.n_mean > 0 and self.n_variance > 0

    @property
    def map_chaotic(self) -> np.ndarray:
        if not self.has_map:
            return np.zeros(0, dtype=bool)
        if self.map_motion is not None:
            return self.map_motion == self.map_chaotic_code
        with np.errstate(invalid="ignore"):
            return self.map_lle > self.threshold

    def chaotic_layers(self, sweep: Sweep | None) -> list[tuple[tuple, list, str]]:
        """Chaotic shading: from the LLE map (the refined grid) or else from the sweep."""
        if self.has_map:
            spans = chaotic_spans(self.map_values, self.map_chaotic)
            return [(mcolors.to_rgb(CHAOS_COLOR), spans, CHAOS_LABEL)] if spans else []
        return chaos_layers(sweep) if sweep is not None else []

    def x_range(self) -> tuple[float, float] | None:
        parts = [a for a in (self.map_values, self.curve_mean, self.mean) if a is not None]
        vals = np.concatenate([np.ravel(a) for a in parts]) if parts else np.empty(0)
        vals = vals[np.isfinite(vals)]
        if vals.size == 0:
            return None
        return float(vals.min()), float(vals.max())


def read_stochastic(store: h5py.File) -> Stochastic | None:
    """The ``/stochastic`` group as a :class:`Stochastic`, or None when there is none."""
    g = store.get("stochastic")
    if not isinstance(g, h5py.Group):
        return None
    parameter = attr_str(g, "parameter") or "parameter"
    threshold = _float_attr(g, "threshold")
    s = Stochastic(
        study=study_name(store, Path(store.filename)),
        model=_model_name(store),
        parameter=parameter,
        parameter_label=attr_str(g, "parameter_label") or parameter,
        parameter_units=None,
        distribution=attr_str(g, "distribution") or "",
        method=(attr_str(g, "method") or "").strip().lower(),
        threshold=0.0 if threshold is None or not math.isfinite(threshold) else threshold,
        criterion=attr_str(g, "criterion") or "",
        confidence=_float_attr(g, "confidence"),
        samples=_int_attr(g, "samples"),
    )
    for name in ("mean", "map/values"):
        if isinstance(g.get(name), h5py.Dataset):
            s.parameter_units = attr_str(g[name], "units") or s.parameter_units
    if s.parameter_units is None and isinstance(store.get("sweep"), h5py.Group):
        for d in store["sweep"].values():
            if isinstance(d, h5py.Group) and "values" in d:
                s.parameter_units = attr_str(d["values"], "units")
                break

    mean, variance = _array(g, "mean", (None,)), _array(g, "variance", (None,))
    if mean is not None and variance is not None and mean.size and variance.size:
        m, v = mean.size, variance.size
        om, ov = np.argsort(mean, kind="stable"), np.argsort(variance, kind="stable")
        s.mean, s.variance = mean[om], variance[ov]

        def grid(name: str, *extra) -> np.ndarray | None:
            data = _array(g, name, (m, v, *extra))
            return None if data is None else data[om][:, ov]

        s.chaotic_index = grid("chaotic_index")
        s.chaotic_index_ci = grid("chaotic_index_ci", 2)
        s.lle_mean, s.lle_std = grid("lle_mean"), grid("lle_std")
        s.sample_lle = grid("samples/lle", None)
        s.quad_chaotic_index = grid("quadrature/chaotic_index")
        s.quad_lle_mean = grid("quadrature/lle_mean")
        cv = _array(g, "critical_variance", (m,))
        s.critical_variance = None if cv is None else cv[om]
        qcv = _array(g, "quadrature/critical_variance", (m,))
        s.quad_critical_variance = None if qcv is None else qcv[om]
        if s.sample_lle is not None and s.sample_lle.shape[2] == 0:
            s.sample_lle = None

    cvals = _array(g, "critical_values", (None,))
    if cvals is not None:
        cvals = np.sort(cvals[np.isfinite(cvals)])
        s.critical_values = cvals if cvals.size else None

    values, lle = _array(g, "map/values", (None,)), _array(g, "map/lle", (None,))
    if values is not None and lle is not None and values.size and values.size == lle.size:
        order = np.argsort(values, kind="stable")
        s.map_values, s.map_lle = values[order], lle[order]
        motion = _array(g, "map/motion", (values.size,))
        if motion is not None:
            s.map_motion = motion[order]
            s.map_chaotic_code = _chaotic_code(g["map/motion"])
        s.lle_units = attr_str(g["map/lle"], "units")

    cmean = _array(g, "critical_curve/mean", (None,))
    if cmean is not None and cmean.size:
        order = np.argsort(cmean, kind="stable")
        s.curve_mean = cmean[order]
        for attr, name in (("curve_mc", "monte_carlo"), ("curve_quad", "quadrature")):
            data = _array(g, f"critical_curve/variance_{name}", (cmean.size,))
            setattr(s, attr, None if data is None else data[order])
        if s.curve_mc is None and s.curve_quad is None:
            s.curve_mean = None
    return s


# --------------------------------------------------------------------------- drawing helpers


def _shade(axes, layers) -> list:
    handles = []
    for color, spans, label in layers:
        for ax in axes:
            for lo, hi in spans:
                if hi > lo:
                    ax.axvspan(lo, hi, color=color, lw=0, zorder=0)
                else:
                    ax.axvline(lo, color=color, lw=2.0, zorder=0)
        handles.append(Patch(facecolor=color, edgecolor="none", label=label))
    return handles


def _critical_lines(axes, s: Stochastic) -> list:
    if s.critical_values is None:
        return []
    for ax in axes:
        for x in s.critical_values:
            ax.axvline(x, color=CRITICAL_COLOR, lw=0.6, ls="--", alpha=0.8, zorder=1)
    # the values themselves on a top axis of the first panel
    if s.critical_values.size <= MAX_CRITICAL_LABELS:
        top = axes[0].secondary_xaxis("top")
        top.set_xticks(s.critical_values, [f"{x:.4g}" for x in s.critical_values])
        top.tick_params(axis="x", labelsize=6.5, length=2, pad=1, colors=CRITICAL_COLOR)
        if s.critical_values.size > 4:
            top.tick_params(axis="x", labelrotation=45)
    n = s.critical_values.size
    label = f"critical value{'s' if n != 1 else ''} ({n})"
    return [Line2D([], [], color=CRITICAL_COLOR, lw=0.8, ls="--", label=label)]


def _strip(ax, sweep: Sweep) -> None:
    """A compact bifurcation strip: Poincaré samples of the first observable."""
    size = 0.8 * dot_size(sweep)
    multi = len(sweep.directions) > 1
    for rank, d in enumerate(sweep.directions):
        if d.n_poincare_obs == 0:
            continue
        x, y = d.poincare_samples(0)
        ax.plot(
            x,
            y,
            ls="none",
            marker="o",
            ms=size if rank == 0 or not multi else 0.55 * size,
            mew=0,
            color=d.color,
            alpha=0.8,
            rasterized=True,
            zorder=2,
        )
    ax.set_ylabel(sweep.observable_symbol(0))
    ax.set_title(f"bifurcation diagram ({sweep.observable_label(0)})", loc="left", fontsize="small")


def _lle_map(ax, s: Stochastic) -> list:
    handles = []
    x, y = s.map_values, s.map_lle
    # dots on every map point (the refined grid is dense near the critical values)
    ax.plot(x, y, "-", color=MAP_COLOR, marker=".", ms=3 if x.size <= 120 else 1.6, zorder=3)
    handles.append(Line2D([], [], color=MAP_COLOR, marker=".", ms=4, label="LLE map"))
    ax.axhline(0.0, color="0.25", lw=0.8, ls="-", zorder=2)
    if s.threshold != 0:
        ax.axhline(s.threshold, color="0.25", lw=0.8, ls=":", zorder=2)
        handles.append(Line2D([], [], color="0.25", lw=0.8, ls=":", label="threshold"))
    if s.map_motion is not None:
        failed = s.map_motion == 0
        if failed.any():
            ax.plot(
                x[failed],
                np.full(int(failed.sum()), 0.04),
                transform=ax.get_xaxis_transform(),
                ls="none",
                marker="x",
                ms=4.5,
                mew=1.1,
                color=FAILED_COLOR,
                zorder=5,
            )
            handles.append(
                Line2D(
                    [],
                    [],
                    ls="none",
                    marker="x",
                    color=FAILED_COLOR,
                    label=f"failed ({failed.sum()})",
                )
            )
    ax.set_ylabel(with_units(LLE_LABEL, s.lle_units))
    ax.set_title(f"deterministic LLE vs {s.symbol}", loc="left", fontsize="small")
    return handles


def _positive(y: np.ndarray | None) -> np.ndarray:
    if y is None:
        return np.empty(0)
    y = np.asarray(y, dtype=float)
    return y[np.isfinite(y) & (y > 0)]


def _critical_panel(ax, s: Stochastic) -> list:
    """σc²(μ) on a log axis; returns legend handles."""
    handles = []
    ax.set_yscale("log")
    curves = [
        (s.curve_mc, MC_COLOR, "o", "Monte Carlo"),
        (s.curve_quad, QUAD_COLOR, "s", "quadrature"),
    ]
    drawn_any = []
    for y, color, marker, name in curves:
        if s.curve_mean is None or y is None:
            continue
        yy = np.where(np.isfinite(y) & (y > 0), y, np.nan)
        if not np.isfinite(yy).any():
            continue
        ax.plot(s.curve_mean, yy, "-", color=color, marker=marker, ms=2.5, lw=1.1, zorder=3)
        handles.append(Line2D([], [], color=color, marker=marker, ms=3, label=f"{SIGMA_C2} {name}"))
        drawn_any.append(yy)

    grid_sets = [(s.critical_variance, s.primary_color, s.primary)]
    if s.quad_critical_variance is not None and s.primary != "quadrature":
        grid_sets.append((s.quad_critical_variance, QUAD_COLOR, "quadrature"))
    not_reached, zero = [], []
    grid_handle = False
    if s.mean is not None:
        for y, color, _name in grid_sets:
            if y is None:
                continue
            ok = np.isfinite(y) & (y > 0)
            if ok.any():
                ax.plot(
                    s.mean[ok],
                    y[ok],
                    ls="none",
                    marker="D",
                    ms=5,
                    mfc=color,
                    mec="black",
                    mew=0.7,
                    zorder=4,
                )
                drawn_any.append(y[ok])
                grid_handle = True
            not_reached.append((s.mean[~np.isfinite(y)], color))
            zero.append((s.mean[np.isfinite(y) & (y <= 0)], color))
    if grid_handle:
        handles.append(
            Line2D(
                [],
                [],
                ls="none",
                marker="D",
                ms=4.5,
                mfc="0.6",
                mec="black",
                mew=0.7,
                label=f"{SIGMA_C2} at the grid means",
            )
        )

    # y range: the plotted values, else the variance grid, else a decade around 1e-2
    pos = np.concatenate([_positive(a) for a in drawn_any]) if drawn_any else np.empty(0)
    if pos.size == 0:
        pos = _positive(s.variance)
        if pos.size == 0:
            pos = np.array([1e-3, 1e-1])
        ax.text(
            0.5,
            0.5,
            f"{SIGMA_C2} not reached on the variance grid",
            transform=ax.transAxes,
            ha="center",
            va="center",
            color="0.35",
            fontsize="small",
        )
    lo, hi = float(pos.min()), float(pos.max())
    if s.variance is not None:
        vpos = _positive(s.variance)
        if vpos.size:
            hi = max(hi, float(vpos.max()))
    if hi <= lo:
        lo, hi = lo / 3, hi * 3
    ax.set_ylim(lo / 2.0, hi * 2.0)

    for xs, mk, yaxis, label in (
        (not_reached, "^", 0.965, "not reached (> max σ²)"),
        (zero, "v", 0.035, f"{SIGMA_C2} = 0"),
    ):
        any_drawn = False
        for k, (x, color) in enumerate(xs):
            x = x[np.isfinite(x)]
            if x.size == 0:
                continue
            # a second method's markers just inside the first's, so both stay visible
            y_at = yaxis + (0.055 * k if yaxis < 0.5 else -0.055 * k)
            ax.plot(
                x,
                np.full(x.size, y_at),
                transform=ax.get_xaxis_transform(),
                ls="none",
                marker=mk,
                ms=5,
                mfc="white",
                mec=color,
                mew=1.0,
                clip_on=False,
                zorder=5,
            )
            any_drawn = True
        if any_drawn:
            handles.append(
                Line2D([], [], ls="none", marker=mk, ms=4.5, mfc="white", mec="0.3", label=label)
            )
    ax.set_ylabel(f"critical variance {SIGMA_C2}")
    return handles


# --------------------------------------------------------------------------- figures


def critical_variance_figure(s: Stochastic, sweep: Sweep | None = None) -> Figure:
    """σc²(μ) under the LLE map (and a bifurcation strip when ``sweep`` has samples)."""
    strip = sweep is not None and any(d.n_poincare_obs for d in sweep.directions)
    kinds = (["strip"] if strip else []) + (["map"] if s.has_map else [])
    kinds += ["critical"] if s.has_critical else []
    ratios = {"strip": 0.8, "map": 1.3, "critical": 1.6}
    height = FIGSIZE[1] + (1.2 if strip else 0.0) - (2.0 if len(kinds) == 1 else 0.0)
    with style():
        fig = new_figure((FIGSIZE[0], height))
        axes = list(
            fig.subplots(
                len(kinds),
                1,
                sharex=True,
                squeeze=False,
                gridspec_kw={"height_ratios": [ratios[k] for k in kinds]},
            )[:, 0]
        )
        panel = dict(zip(kinds, axes, strict=True))
        handles = _shade(axes, s.chaotic_layers(sweep))
        if strip:
            _strip(panel["strip"], sweep)
        if "map" in panel:
            handles = _lle_map(panel["map"], s) + handles
        handles += _critical_lines(axes, s)
        if "critical" in panel:
            handles += _critical_panel(panel["critical"], s)
        for ax in axes[:-1]:
            ax.tick_params(labelbottom=False)
        bottom = axes[-1]
        bottom.set_xlabel(s.xlabel if "critical" in panel else s.value_label)
        rng = s.x_range()
        if rng is not None and rng[1] > rng[0]:
            pad = 0.01 * (rng[1] - rng[0])
            bottom.set_xlim(rng[0] - pad, rng[1] + pad)
        if strip:  # the strip's vertical range from the samples inside the x range
            _fit_strip_y(panel["strip"], sweep, bottom.get_xlim())
        finish(fig, s, handles)
    return fig


def _fit_strip_y(ax, sweep: Sweep, xlim) -> None:
    ys = []
    for d in sweep.directions:
        if d.n_poincare_obs == 0:
            continue
        x, y = d.poincare_samples(0)
        ys.append(y[(x >= xlim[0]) & (x <= xlim[1])])
    y = np.concatenate(ys) if ys else np.empty(0)
    if y.size:
        lo, hi = float(y.min()), float(y.max())
        pad = 0.06 * (hi - lo) if hi > lo else max(abs(lo), 1.0) * 0.05
        ax.set_ylim(lo - pad, hi + pad)


def _heat(ax, s: Stochastic, r: np.ndarray, norm, ci: np.ndarray | None, title: str):
    xa, ya = CellAxis.of(s.mean), CellAxis.of(s.variance)
    data = np.ma.masked_invalid(np.asarray(r, dtype=float).T)  # rows = variances
    cmap = matplotlib.colormaps[CMAP]
    mesh = ax.pcolormesh(xa.edges, ya.edges, data, cmap=cmap, norm=norm, shading="flat")
    ax.set_facecolor("0.85")  # NaN cells
    ax.grid(False)
    xa.apply(ax, "x")
    ya.apply(ax, "y")
    m, v = s.n_mean, s.n_variance
    if m <= MAX_ANNOTATED and v <= MAX_ANNOTATED:
        size = 7.5 if max(m, v) <= 8 else 6.0
        with_ci = ci is not None and m * v <= 36
        for i in range(m):
            for j in range(v):
                val = r[i, j]
                text = fmt_percent(val)
                color = _text_color(cmap(norm(val))) if np.isfinite(val) else "0.3"
                if with_ci and np.all(np.isfinite(ci[i, j])):
                    lo, hi = ci[i, j]
                    text = f"{text}\n[{fmt_percent(lo)}, {fmt_percent(hi)}]"
                ax.text(
                    xa.centres[i],
                    ya.centres[j],
                    text,
                    ha="center",
                    va="center",
                    fontsize=size if "\n" not in text else size - 1,
                    color=color,
                    linespacing=1.0,
                )
    ax.set_title(title, loc="left", fontsize="medium")
    ax.set_xlabel(s.xlabel)
    return mesh


def chaotic_index_figure(s: Stochastic) -> Figure:
    """Heat map(s) of R(μ, σ²) in percent."""
    panels = [(s.chaotic_index, s.chaotic_index_ci, s.primary)]
    if s.quad_chaotic_index is not None and s.primary != "quadrature":
        panels.append((s.quad_chaotic_index, None, "quadrature"))
    finite = np.concatenate([np.ravel(r[np.isfinite(r)]) for r, _, _ in panels])
    vmax = float(finite.max()) if finite.size else 0.0
    vmax = max(vmax, 1.0)
    norm = mcolors.PowerNorm(gamma=0.5, vmin=0.0, vmax=vmax)
    width = 7.0 if len(panels) == 1 else 11.5
    with style():
        fig = new_figure((width, 5.4))
        axes = list(fig.subplots(1, len(panels), squeeze=False, sharey=True)[0])
        mesh = None
        for ax, (r, ci, name) in zip(axes, panels, strict=True):
            title = f"R ({name}"
            if name == "Monte Carlo" and s.samples:
                title += f", N = {s.samples}"
            if ci is not None and s.n_mean * s.n_variance <= 36 and s.n_mean <= MAX_ANNOTATED:
                conf = f"{s.confidence:.0%} " if s.confidence is not None else ""
                title += f"; {conf}Clopper-Pearson interval"
            mesh = _heat(ax, s, r, norm, ci, title + ")")
        axes[0].set_ylabel("variance σ²")
        for ax in axes[1:]:
            ax.tick_params(labelleft=False)
        cbar = fig.colorbar(mesh, ax=axes, shrink=0.95, pad=0.02)
        cbar.set_label("R (%)")
        cbar.ax.grid(False)
        text = s.study + (f" — {s.model}" if s.model else "")
        fig.suptitle(f"chaotic index R(μ, σ²): {text}\n{s.subtitle()}")
    return fig


def lle_histograms_figure(s: Stochastic) -> Figure:
    """Histograms of the Monte Carlo LLE per (μ, σ²) (at most ``MAX_HIST`` per side)."""
    rows, cols = pick_indices(s.n_mean), pick_indices(s.n_variance)
    lle = s.sample_lle
    finite = lle[rows][:, cols]
    finite = finite[np.isfinite(finite)]
    if finite.size:
        lo, hi = float(finite.min()), float(finite.max())
    else:
        lo, hi = s.threshold - 1.0, s.threshold + 1.0
    lo, hi = min(lo, s.threshold), max(hi, s.threshold)
    if hi <= lo:
        pad = max(abs(lo), 1e-3) * 0.1
        lo, hi = lo - pad, hi + pad
    pad = 0.03 * (hi - lo)
    lo, hi = lo - pad, hi + pad
    edges = np.linspace(lo, hi, 31)
    # one edge on the threshold, so that every bar is entirely on one side
    k = int(np.argmin(np.abs(edges - s.threshold)))
    if 0 < k < edges.size - 1:
        edges[k] = s.threshold
    nr, nc = rows.size, cols.size
    with style():
        fig = new_figure((max(6.0, 1.45 * nc + 1.3), max(4.0, 1.2 * nr + 1.6)))
        axes = fig.subplots(nr, nc, sharex=True, squeeze=False)
        for a, i in enumerate(rows):
            for b, j in enumerate(cols):
                ax = axes[a, b]
                ax.grid(False)
                x = lle[i, j]
                x = x[np.isfinite(x)]
                counts, _ = np.histogram(x, bins=edges)
                left = edges[:-1]
                colors = np.where(left >= s.threshold, ABOVE_COLOR, BELOW_COLOR)
                ax.bar(left, counts, width=np.diff(edges), align="edge", color=colors, lw=0)
                ax.axvline(s.threshold, color="black", lw=0.8, ls="--")
                ax.tick_params(labelleft=False, left=False, labelsize=6.5)
                r = _cell_r(s, i, j, x)
                e = s.lle_mean[i, j] if s.lle_mean is not None else np.nan
                if not np.isfinite(e) and x.size:
                    e = float(np.mean(x))
                title = f"R = {fmt_percent(r)}%, E[LLE] = {fmt_lle(e)}"
                if a == 0:
                    title = f"σ² = {fmt_value(s.variance[j])}\n{title}"
                ax.set_title(title, fontsize=6.5, pad=2)
                if b == 0:
                    ax.set_ylabel(f"μ = {fmt_value(s.mean[i])}", fontsize=7.5)
                if x.size == 0:
                    ax.text(
                        0.5,
                        0.5,
                        "no samples",
                        transform=ax.transAxes,
                        ha="center",
                        va="center",
                        fontsize=6.5,
                        color="0.4",
                    )
        axes[-1, 0].set_xlim(lo, hi)
        for ax in axes[-1]:
            ax.tick_params(axis="x", labelrotation=45)
            ax.set_xlabel(with_units(LLE_LABEL, s.lle_units), fontsize=7.5, labelpad=1)
        text = s.study + (f" — {s.model}" if s.model else "")
        sub = ""
        if nr < s.n_mean or nc < s.n_variance:
            sub = f" ({nr} of {s.n_mean} means × {nc} of {s.n_variance} variances)"
        fig.suptitle(f"LLE of the Monte Carlo samples of {s.symbol}: {text}{sub}\n{s.subtitle()}")
        handles = [
            Patch(facecolor=BELOW_COLOR, label=f"LLE ≤ {fmt_value(s.threshold)}"),
            Patch(facecolor=ABOVE_COLOR, label=f"LLE > {fmt_value(s.threshold)} (chaotic)"),
            Line2D([], [], color="black", lw=0.8, ls="--", label="threshold"),
        ]
        fig.legend(handles=handles, loc="outside lower center", ncols=3, frameon=False)
    return fig


def fmt_lle(x: float) -> str:
    x = float(x)
    if not math.isfinite(x):
        return "–"
    if abs(x) >= 1e-3 or x == 0:
        return f"{x:.3g}"
    mant, exp = f"{x:.1e}".split("e")
    return f"{mant}e{int(exp)}"


def _cell_r(s: Stochastic, i: int, j: int, x: np.ndarray) -> float:
    if s.chaotic_index is not None and s.primary == "Monte Carlo":
        r = float(s.chaotic_index[i, j])
        if np.isfinite(r):
            return r
    return float(100.0 * np.mean(x > s.threshold)) if x.size else float("nan")


# --------------------------------------------------------------------------- kinds


def render_critical_variance(store: h5py.File, out_dir: Path, fmt: str) -> list[Path]:
    """Write ``critical_variance.<fmt>``; [] without an LLE map or critical variances."""
    s = read_stochastic(store)
    if s is None or not (s.has_map or s.has_critical):
        return []
    fig = critical_variance_figure(s, read_sweep(store))
    return [save_figure(fig, out_dir, "critical_variance", fmt)]


def render_chaotic_index(store: h5py.File, out_dir: Path, fmt: str) -> list[Path]:
    """Write ``chaotic_index.<fmt>``; [] without an R(μ, σ²) grid."""
    s = read_stochastic(store)
    if s is None or not s.has_index:
        return []
    return [save_figure(chaotic_index_figure(s), out_dir, "chaotic_index", fmt)]


def render_lle_histograms(store: h5py.File, out_dir: Path, fmt: str) -> list[Path]:
    """Write ``lle_histograms.<fmt>``; [] without Monte Carlo samples."""
    s = read_stochastic(store)
    if s is None or s.sample_lle is None or s.n_mean == 0 or s.n_variance == 0:
        return []
    return [save_figure(lle_histograms_figure(s), out_dir, "lle_histograms", fmt)]
