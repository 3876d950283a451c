"""``critical_variance``: σc²(μ) under the deterministic LLE map of a stochastic study.

Top: the LLE map (``map/lle`` vs ``map/values``, the refined quadrature grid) with the LLE = 0
line, its chaotic ranges shaded and the critical values as thin vertical lines; above it a
small bifurcation strip when the store also holds sweep lines. Bottom (shared x), the
headline axis: the critical variance σc²(μ) of ``critical_curve`` on a log axis. Under the
batch criterion it holds, on one axis, the Monte Carlo estimate with the 10–90 % band of its
replicate batches (shaded), the quadrature curve of the same definition, each method's σc²
at the grid means as markers, and along its foot the stable intervals of the deterministic
map (green bars; chaotic ranges shaded grey across every panel); its title line states the
definition (N, c). Open triangles mark the means where σc² was not reached (top) or is zero
(bottom).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from gearsweep.analysis.classify import is_chaotic
from gearsweep.plot.layers import (
    FIGSIZE,
    LLE_LABEL,
    Sweep,
    figure_legend,
    map_chaos,
    mark_failed,
    mean_label,
    new_figure,
    no_data_text,
    parameter_text,
    poincare_dots,
    poincare_points,
    save_figure,
    set_xrange,
    shade,
    stochastic_title,
    study_model,
    style,
    sweep_chaos,
    with_units,
)
from gearsweep.records import StochasticRecord
from gearsweep.solvers.status import OK
from gearsweep.store import StoreReader

SIGMA_C2 = r"$\sigma_c^2$"
MC_COLOR = "#1f77b4"
STABLE_COLOR = "#2ca02c"
QUAD_COLOR = "#ff7f0e"
MAP_COLOR = "#1f4e8c"
CRITICAL_COLOR = "0.3"
MAX_CRITICAL_LABELS = 10
PANEL_RATIOS = {"strip": 0.8, "map": 1.3, "critical": 1.6}


# ------------------------------------------------------------------------------ what is there


def has_map(rec: StochasticRecord) -> bool:
    return rec.lle_map.values.size > 0


def curves(rec: StochasticRecord) -> list[tuple[np.ndarray, str, str, str]]:
    """(σc² on the curve's means, colour, marker, method) of each method with a curve."""
    out = []
    for y, color, marker, name in (
        (rec.curve.variance_monte_carlo, MC_COLOR, "o", "Monte Carlo"),
        (rec.curve.variance_quadrature, QUAD_COLOR, "s", "quadrature"),
    ):
        if y is not None and rec.curve.mean.size and np.size(y) == rec.curve.mean.size:
            out.append((np.asarray(y, dtype=float), color, marker, name))
    return out


def grid_sets(rec: StochasticRecord) -> list[tuple[np.ndarray, str]]:
    """(σc² per grid mean (m,), colour) of each method that ran, Monte Carlo first."""
    out = []
    for part, color in ((rec.monte_carlo, MC_COLOR), (rec.quadrature, QUAD_COLOR)):
        if part is not None and np.size(part.critical_variance) == rec.mean.size > 0:
            out.append((np.asarray(part.critical_variance, dtype=float), color))
    return out


def has_critical(rec: StochasticRecord) -> bool:
    return bool(curves(rec) or grid_sets(rec))


# ------------------------------------------------------------------------------ panels


def _strip(ax, sweep: Sweep) -> None:
    """A compact bifurcation strip: Poincaré samples of the first observable."""
    poincare_dots(ax, sweep, 0, scale=0.8)
    ax.set_ylabel(sweep.observable_symbol(0))
    title = f"bifurcation diagram ({sweep.observable_label(0, units=False)})"
    ax.set_title(title, loc="left", fontsize="small")


def _fit_strip_y(ax, sweep: Sweep, xlim) -> None:
    """The strip's vertical range from the samples inside the x range."""
    ys = []
    for line in sweep.lines:
        if line.poincare.shape[1]:
            x, y = poincare_points(line, 0)
            ys.append(y[(x >= xlim[0]) & (x <= xlim[1])])
    y = np.concatenate(ys) if ys else np.empty(0)
    if y.size:
        lo, hi = float(y.min()), float(y.max())
        pad = 0.06 * (hi - lo) if hi > lo else max(abs(lo), 1.0) * 0.05
        ax.set_ylim(lo - pad, hi + pad)


def _lle_map(ax, rec: StochasticRecord) -> list:
    """The deterministic LLE map; returns legend handles."""
    m = rec.lle_map
    x, failed = m.values, m.status != OK
    y = np.where(failed, np.nan, m.lle)
    # dots on every map point (the refined grid is dense near the critical values)
    ax.plot(x, y, "-", color=MAP_COLOR, marker=".", ms=3 if x.size <= 120 else 1.6, zorder=3)
    ax.axhline(0.0, color="0.25", lw=0.8, ls="-", zorder=2)
    ax.set_ylabel(with_units(LLE_LABEL, rec.lle_unit))
    ax.set_title(f"deterministic LLE vs {parameter_text(rec)}", loc="left", fontsize="small")
    handles = [Line2D([], [], color=MAP_COLOR, marker=".", ms=4, label="LLE map")]
    return handles + mark_failed(ax, x[failed])


def _critical_lines(axes, rec: StochasticRecord) -> list:
    """The critical values as vertical lines on every panel, labelled on top of the first."""
    values = np.sort(rec.critical_values[np.isfinite(rec.critical_values)])
    if values.size == 0:
        return []
    for ax in axes:
        for x in values:
            ax.axvline(x, color=CRITICAL_COLOR, lw=0.6, ls="--", alpha=0.8, zorder=1)
    if values.size <= MAX_CRITICAL_LABELS:
        top = axes[0].secondary_xaxis("top")
        top.set_xticks(values, [f"{x:.4g}" for x in values])
        top.tick_params(axis="x", labelsize=6.5, length=2, pad=1, colors=CRITICAL_COLOR)
        lo, hi = _x_extent(rec)
        if values.size > 4 or np.diff(values).min(initial=np.inf) < 0.05 * (hi - lo):
            top.tick_params(axis="x", labelrotation=45)  # labels that would overlap
    label = f"critical value{'s' if values.size != 1 else ''} ({values.size})"
    return [Line2D([], [], color=CRITICAL_COLOR, lw=0.8, ls="--", label=label)]


def _x_extent(rec: StochasticRecord) -> tuple[float, float]:
    """Range of the parameter values of the figure (map, curve and grid means)."""
    x = np.concatenate([rec.lle_map.values, rec.curve.mean, rec.mean])
    x = x[np.isfinite(x)]
    return (float(x.min()), float(x.max())) if x.size else (0.0, 1.0)


def _positive(y: np.ndarray | None) -> np.ndarray:
    if y is None:
        return np.empty(0)
    y = np.asarray(y, dtype=float)
    return y[np.isfinite(y) & (y > 0)]


def _draw_curves(ax, rec: StochasticRecord) -> tuple[list, list]:
    """σc²(μ) curves and the grid means' markers; (legend handles, plotted values)."""
    handles, drawn = [], []
    band = rec.curve.variance_monte_carlo_band
    if band is not None and np.size(band) == 2 * rec.curve.mean.size and rec.curve.mean.size:
        b = np.where(np.isfinite(band) & (band > 0), band, np.nan)
        ok = np.isfinite(b).all(axis=1)
        if ok.any():
            ax.fill_between(
                rec.curve.mean,
                b[:, 0],
                b[:, 1],
                where=ok,
                color=MC_COLOR,
                alpha=0.18,
                lw=0,
                zorder=2,
            )
            handles.append(
                Patch(facecolor=MC_COLOR, alpha=0.25, label="Monte Carlo 10–90 % of batches")
            )
            drawn.append(b[ok].ravel())
    for y, color, marker, name in curves(rec):
        yy = np.where(np.isfinite(y) & (y > 0), y, np.nan)
        if np.isfinite(yy).any():
            ax.plot(rec.curve.mean, yy, "-", color=color, marker=marker, ms=2.5, lw=1.1, zorder=3)
            handles.append(
                Line2D([], [], color=color, marker=marker, ms=3, label=f"{SIGMA_C2} {name}")
            )
            drawn.append(yy)
    marker = {"ls": "none", "marker": "D", "mec": "black", "mew": 0.7}
    grid_band = getattr(rec.monte_carlo, "critical_variance_band", None)
    if grid_band is not None and np.size(grid_band) == 2 * rec.mean.size > 0:
        ok = np.isfinite(grid_band).all(axis=1) & (grid_band[:, 0] > 0)
        if ok.any():
            ax.vlines(
                rec.mean[ok],
                grid_band[ok, 0],
                grid_band[ok, 1],
                color=MC_COLOR,
                lw=2.2,
                alpha=0.55,
                zorder=3,
            )
            drawn.append(grid_band[ok].ravel())
    for y, color in grid_sets(rec):
        ok = np.isfinite(y) & (y > 0)
        if ok.any():
            ax.plot(rec.mean[ok], y[ok], ms=5, mfc=color, zorder=4, **marker)
            drawn.append(y[ok])
    if any(_positive(y).size for y, _ in grid_sets(rec)):
        label = f"{SIGMA_C2} at the grid means"
        handles.append(Line2D([], [], ms=4.5, mfc="0.6", label=label, **marker))
    return handles, drawn


def _set_ylim(ax, rec: StochasticRecord, drawn: list) -> None:
    """y range: the plotted values, else the variance grid, else a decade around 1e-2."""
    pos = np.concatenate([_positive(a) for a in drawn]) if drawn else np.empty(0)
    if pos.size == 0:
        pos = _positive(rec.variance)
        if pos.size == 0:
            pos = np.array([1e-3, 1e-1])
        no_data_text(ax, f"{SIGMA_C2} not reached on the variance grid", color="0.35")
    lo, hi = float(pos.min()), float(pos.max())
    vpos = _positive(rec.variance)
    if vpos.size:
        hi = max(hi, float(vpos.max()))
    if hi <= lo:
        lo, hi = lo / 3, hi * 3
    ax.set_ylim(lo / 2.0, hi * 2.0)


def _limit_markers(ax, rec: StochasticRecord) -> list:
    """Open triangles at the means where σc² was not reached (top) or is zero (bottom)."""
    handles = []
    for which, mk, y_axis, label in (
        (lambda y: ~np.isfinite(y), "^", 0.965, "not reached within the map and valid range"),
        (lambda y: np.isfinite(y) & (y <= 0), "v", 0.035, f"{SIGMA_C2} = 0"),
    ):
        any_drawn = False
        for k, (y, color) in enumerate(grid_sets(rec)):
            x = rec.mean[which(y)]
            x = x[np.isfinite(x)]
            if x.size == 0:
                continue
            # a second method's markers just inside the first's, so both stay visible
            y_at = y_axis + (0.055 * k if y_axis < 0.5 else -0.055 * k)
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
    return handles


def stable_spans(rec: StochasticRecord) -> list[tuple[float, float]]:
    """Maximal intervals of the map's computed, non-chaotic points, as (from, to) between
    the midpoints to their chaotic neighbours (the map's ends where they reach them)."""
    m = rec.lle_map
    if m.values.size == 0:
        return []
    x = m.values
    stable = (~is_chaotic(m.motion)) & (m.status == OK)
    out, start = [], None
    for i in range(x.size):
        if stable[i] and start is None:
            start = x[0] if i == 0 else 0.5 * (x[i - 1] + x[i])
        if start is not None and (i == x.size - 1 or not stable[i + 1]):
            stop = x[-1] if i == x.size - 1 else 0.5 * (x[i] + x[i + 1])
            out.append((float(start), float(stop)))
            start = None
    return out


def _stable_bars(ax, rec: StochasticRecord) -> list:
    """The map's stable intervals as bars along the foot of the σc² axis."""
    spans = [(a, b - a) for a, b in stable_spans(rec) if b > a]
    if not spans:
        return []
    ax.broken_barh(
        spans, (0.0, 0.025), transform=ax.get_xaxis_transform(), color=STABLE_COLOR, zorder=4
    )
    return [Patch(facecolor=STABLE_COLOR, label="stable intervals of the map")]


def _critical_panel(ax, rec: StochasticRecord) -> list:
    """σc²(μ) on a log axis; returns legend handles."""
    ax.set_yscale("log")
    handles, drawn = _draw_curves(ax, rec)
    _set_ylim(ax, rec, drawn)
    handles += _limit_markers(ax, rec)
    handles += _stable_bars(ax, rec)
    ax.set_ylabel(f"critical variance {SIGMA_C2}")
    ax.set_title(rec.definition(), loc="left", fontsize="small")
    return handles


# ------------------------------------------------------------------------------ figure


def figure(
    rec: StochasticRecord, sweep: Sweep | None = None, study: str = "", model: str = ""
) -> Figure:
    """σc²(μ) under the LLE map, and a bifurcation strip when ``sweep`` has samples.

    Parameters
    ----------
    rec : the store's stochastic study
    sweep : the store's sweep lines, or None
    study, model : names for the title
    """
    strip = sweep is not None and sweep.n_poincare > 0
    kinds = (["strip"] if strip else []) + (["map"] if has_map(rec) else [])
    kinds += ["critical"] if has_critical(rec) else []
    height = FIGSIZE[1] + (1.2 if strip else 0.0) - (2.0 if len(kinds) == 1 else 0.0)
    with style():
        fig = new_figure((FIGSIZE[0], height))
        ratios = [PANEL_RATIOS[k] for k in kinds]
        grid = fig.subplots(len(kinds), 1, sharex=True, squeeze=False, height_ratios=ratios)
        axes = list(grid[:, 0])
        panel = dict(zip(kinds, axes, strict=True))
        m = rec.lle_map
        if has_map(rec):
            layers = map_chaos(m.values, is_chaotic(m.motion) & (m.status == OK))
        else:
            layers = sweep_chaos(sweep) if sweep is not None else []
        handles = shade(axes, layers)
        if strip:
            _strip(panel["strip"], sweep)
        if "map" in panel:
            handles = _lle_map(panel["map"], rec) + handles
        handles += _critical_lines(axes, rec)
        if "critical" in panel:
            handles += _critical_panel(panel["critical"], rec)
        for ax in axes[:-1]:
            ax.tick_params(labelbottom=False)
        bottom = axes[-1]
        value = with_units(parameter_text(rec), rec.parameter_unit)
        bottom.set_xlabel(mean_label(rec) if "critical" in panel else value)
        set_xrange(bottom, _x_extent(rec))
        if strip:
            _fit_strip_y(panel["strip"], sweep, bottom.get_xlim())
        fig.suptitle(stochastic_title(rec, study, model))
        figure_legend(fig, handles)
    return fig


def render(reader: StoreReader, out_dir: Path, fmt: str) -> list[Path]:
    """Write ``critical_variance.<fmt>``; [] without an LLE map or critical variances."""
    rec = reader.stochastic()
    if rec is None or not (has_map(rec) or has_critical(rec)):
        return []
    fig = figure(rec, Sweep.read(reader), *study_model(reader))
    return [save_figure(fig, out_dir, "critical_variance", fmt)]
