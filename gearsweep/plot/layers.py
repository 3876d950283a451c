"""The shared layers of every figure, each defined once.

A figure module (:mod:`~gearsweep.plot.bifurcation`, :mod:`~gearsweep.plot.rms`, …) composes
these and draws only what is its own. The layers:

* **style and files**: :func:`style` (the rc settings), :func:`new_figure` (a
  ``matplotlib.figure.Figure``, never pyplot), :func:`save_figure` (png, pdf or svg, with a
  creator and no dates in the metadata, so equal figures give equal files);
* **text**: labels with symbols and units (:func:`with_symbol`, :func:`with_units`,
  :func:`state_symbol`), number formats (:func:`fmt_value`, :func:`fmt_percent`,
  :func:`fmt_lle`), titles (:func:`figure_title`, :func:`stochastic_title`) stating the one
  definition of chaos (:data:`CHAOS_DEFINITION`);
* **sweep lines**: :class:`Sweep`, the store's sweep lines in display order with a colour
  each, whose rows not yet computed (``done`` False) are never drawn, shaded or counted;
* **drawing**: chaos shading (:func:`chaotic_spans`, :func:`sweep_chaos`, :func:`map_chaos`,
  :func:`shade`), failed-point markers (:func:`mark_failed`), Poincaré dots
  (:func:`poincare_dots`, size from the grid density), row lines (:func:`plot_rows`), legend
  placement (:func:`figure_legend`, :func:`line_handles`) and the x range
  (:func:`set_xrange`).

Chaos is what :func:`gearsweep.analysis.classify.is_chaotic` says of the stored motion codes
(no period found and LLE above ``analysis.classify.lle_zero_tolerance``); no layer applies a
threshold of its own.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterable, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib import colors as mcolors
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from gearsweep.records import EventTable, StochasticRecord
from gearsweep.store import LineData, StoreReader

FORMATS = ("png", "pdf", "svg")
DPI = 200
#: (width, height) in inches of a sweep figure
FIGSIZE = (7.0, 6.0)

LINE_ORDER = ("independent", "forward", "backward")
LINE_COLORS = {"independent": "#1f4e8c", "forward": "#1f77b4", "backward": "#ff7f0e"}
_EXTRA_COLORS = ("#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf")
#: colour of each case of a study with several (``sweep.cases``); its backward line is the
#: case colour lightened by :data:`BACKWARD_LIGHTEN` and dashed
#: (blue, vermilion, dark grey, teal, magenta, brown, olive: apart from each other and, past the
#: first two, from the motion-class colours)
CASE_COLORS = ("#1f77b4", "#d95f02", "#3d3d3d", "#1b9e77", "#e7298a", "#8c564b", "#808000")
BACKWARD_LIGHTEN = 0.45
CHAOS_COLOR = "#e3d5f2"
CHAOS_LABEL = "chaotic"
FAILED_COLOR = "#d62728"
#: the one definition of chaos (analysis.classify), as titles and legends state it
CHAOS_RULE = "no period and LLE > tolerance"
CHAOS_DEFINITION = f"chaotic: {CHAOS_RULE}"
LLE_LABEL = r"$\lambda_1$ (LLE)"
METHOD_NAMES = {
    "monte_carlo": "Monte Carlo",
    "quadrature": "quadrature",
    "both": "Monte Carlo + quadrature",
}
#: at most this many characters in a line of a title
TITLE_WIDTH = 70

STYLE = {
    "font.size": 9,
    "axes.labelsize": 10,
    "axes.titlesize": 10,
    "figure.titlesize": 11,
    "legend.fontsize": 8.5,
    "xtick.labelsize": 8.5,
    "ytick.labelsize": 8.5,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.5,
    "axes.linewidth": 0.8,
    "lines.linewidth": 1.0,
    "pdf.fonttype": 42,
    "svg.hashsalt": "gearsweep",
}

_NO_UNITS = {"", "1", "-", "none", "dimensionless", "nondimensional"}
_FAILED_MARK = {"ls": "none", "marker": "x", "ms": 4.5, "mew": 1.1, "color": FAILED_COLOR}
_DIVERGED_MARK = {"ls": "none", "marker": "^", "ms": 4.5, "mew": 0, "color": "#111111"}
_GREEK = (
    "alpha beta gamma delta epsilon zeta eta theta iota kappa lambda mu nu xi omicron pi rho "
    "sigma tau upsilon phi chi psi omega"
).split()
_GREEK_SYMBOLS = dict(zip(_GREEK, "αβγδεζηθικλμνξοπρστυφχψω", strict=True))
_GREEK_NAMES = {letter: name for name, letter in _GREEK_SYMBOLS.items()} | {"ς": "sigma"}
_DERIVATIVES = (("_ddot", "''"), ("_dot", "'"))


# ------------------------------------------------------------------------------ style, files


@contextmanager
def style():
    """The rc settings of every figure (drawing and saving)."""
    with matplotlib.rc_context(STYLE):
        yield


def new_figure(figsize: tuple[float, float] = FIGSIZE) -> Figure:
    """A constrained-layout figure of ``figsize`` inches at :data:`DPI` (no pyplot)."""
    return Figure(figsize=figsize, dpi=DPI, layout="constrained")


def check_format(fmt: str) -> str:
    """Normalise an output format name ("PNG", ".pdf" …) or raise ValueError."""
    norm = str(fmt).strip().lower().lstrip(".")
    if norm not in FORMATS:
        raise ValueError(f"unknown figure format {fmt!r}; choose one of {', '.join(FORMATS)}")
    return norm


def save_figure(fig: Figure, out_dir: Path, stem: str, fmt: str) -> Path:
    """Write ``fig`` to ``out_dir/stem.fmt`` (creating ``out_dir``) and return the path.

    The metadata names gearsweep and its version and holds no date, so that the same figure
    gives the same file.
    """
    from gearsweep import __version__

    fmt = check_format(fmt)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / f"{stem}.{fmt}"
    creator = f"gearsweep {__version__}"
    metadata = {
        "png": {"Software": creator},
        "pdf": {"Creator": creator, "CreationDate": None},
        "svg": {"Creator": creator, "Date": None},
    }[fmt]
    with style():
        fig.savefig(path, format=fmt, dpi=DPI, metadata=metadata)
    return path


# ------------------------------------------------------------------------------ text


def safe_filename(name: str) -> str:
    """A name usable in a file name (observable names and line paths go into file names);
    Greek letters become their names: 'ζ = 0.05/forward' -> 'zeta_0.05_forward'."""
    text = "".join(
        f" {_GREEK_NAMES[ch.lower()]} " if ch.lower() in _GREEK_NAMES else ch for ch in str(name)
    )
    cleaned = re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("._")
    return cleaned or "observable"


def humanize(name: str) -> str:
    """'mesh_displacement' -> 'mesh displacement'."""
    return str(name).replace("_", " ").strip()


def with_symbol(name: str, symbol: str | None) -> str:
    """'backlash' + 'b' -> 'backlash b'; the name alone when the symbol is empty or the name."""
    text = humanize(name)
    sym = str(symbol or "").strip()
    return f"{text} {sym}" if sym and sym != str(name).strip() else text


def has_units(units: str | None) -> bool:
    """Whether ``units`` names a unit ('-', '', 'dimensionless' … do not)."""
    return units is not None and str(units).strip().lower() not in _NO_UNITS


def with_units(label: str, units: str | None) -> str:
    """'λ' + 'b_c' -> 'λ [b_c]'; the label alone for a dimensionless quantity."""
    return f"{label} [{str(units).strip()}]" if has_units(units) else label


def with_value_unit(text: str, units: str | None) -> str:
    """'T = 6.28' + 'τ' -> 'T = 6.28 τ' (a value, not an axis label)."""
    return f"{text} {str(units).strip()}" if has_units(units) else text


def state_symbol(name: str) -> str:
    """The symbol of a state component from its stored name: a Greek letter's name becomes
    the letter and a ``_dot`` (``_ddot``) suffix a prime (two): 'lambda_dot' -> "λ'".
    Other names are humanized ('x' -> 'x', 'gear_angle' -> 'gear angle')."""
    base, primes = str(name).strip(), ""
    for suffix, mark in _DERIVATIVES:
        if base.endswith(suffix) and len(base) > len(suffix):
            base, primes = base[: -len(suffix)], mark
            break
    letter = _GREEK_SYMBOLS.get(base.lower())
    if letter is None:
        return humanize(name)
    return (letter.upper() if base[:1].isupper() else letter) + primes


def variance_unit(unit: str | None) -> str:
    """Unit of a variance of a quantity in ``unit`` ('-' stays '-')."""
    return f"({str(unit).strip()})²" if has_units(unit) else "-"


def fmt_value(x: float) -> str:
    """Compact tick or title text of a grid value (3 significant digits, no trailing zeros)."""
    x = float(x)
    if not math.isfinite(x):
        return "–"
    if x == 0:
        return "0"
    if abs(x) < 1e-3 or abs(x) >= 1e4:
        mant, exp = f"{x:.2e}".split("e")
        return f"{mant.rstrip('0').rstrip('.')}e{int(exp)}"
    return f"{x:.3g}"


def fmt_percent(r: float) -> str:
    """A percentage in a heat-map cell or title: '<0.01', '0.50', '8.0', '46', '100'."""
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
    return f"{r:.1f}" if r >= 1 else f"{r:.2f}"


def fmt_lle(x: float) -> str:
    """A Lyapunov exponent: 3 significant digits, a mantissa and exponent below 1e-3."""
    x = float(x)
    if not math.isfinite(x):
        return "–"
    if abs(x) >= 1e-3 or x == 0:
        return f"{x:.3g}"
    mant, exp = f"{x:.1e}".split("e")
    return f"{mant}e{int(exp)}"


def plural(n: int, word: str) -> str:
    return f"{n} {word}{'s' if n != 1 else ''}"


def wrap_parts(parts: Iterable[str], width: int = TITLE_WIDTH) -> str:
    """Join ``parts`` with ' · ', breaking lines before ``width`` characters."""
    lines, line = [], ""
    for part in parts:
        if line and len(line) + len(part) + 3 > width:
            lines.append(line)
            line = part
        else:
            line = f"{line} · {part}" if line else part
    return "\n".join([*lines, line])


def figure_title(study: str, model: str, notes: Sequence[str] = ()) -> str:
    """'study — model (notes)'."""
    text = f"{study} — {model}" if model else study
    return f"{text} ({', '.join(notes)})" if notes else text


def study_model(reader: StoreReader) -> tuple[str, str]:
    """(study, model) names of a store, for titles."""
    header = reader.header()
    return header.study or Path(header.path).stem, header.model


def render_stochastic(reader: StoreReader, out_dir: Path, fmt: str, stem: str, fits, figure):
    """The ``render`` of a stochastic figure kind: ``figure(record, study, model)`` saved as
    ``<stem>.<fmt>`` when ``fits(record)``; [] when the store has no stochastic study."""
    rec = reader.stochastic()
    if rec is None or not fits(rec):
        return []
    return [save_figure(figure(rec, *study_model(reader)), out_dir, stem, fmt)]


# ------------------------------------------------------------------------------ stochastic text


def parameter_text(rec: StochasticRecord) -> str:
    """'backlash b': the random parameter with its symbol."""
    return with_symbol(rec.parameter, rec.parameter_symbol)


def mean_label(rec: StochasticRecord) -> str:
    """'μ (mean backlash b)' with the parameter's unit: the x axis of the stochastic figures."""
    return with_units(f"μ (mean {parameter_text(rec)})", rec.parameter_unit)


def variance_label(rec: StochasticRecord) -> str:
    return with_units("variance σ²", variance_unit(rec.parameter_unit))


def stochastic_subtitle(rec: StochasticRecord) -> str:
    """What was computed: distribution, method(s), draws, chaos and the σc² criterion (the
    confidence of intervals is named where they are drawn)."""
    method = METHOD_NAMES.get(rec.method, humanize(rec.method))
    parts = [f"{humanize(rec.distribution)} {parameter_text(rec)}", method]
    if rec.monte_carlo is not None and rec.samples:
        parts.append(f"N = {rec.samples}")
    parts.append(CHAOS_DEFINITION)
    if rec.criterion:
        parts.append(f"σc²: {humanize(rec.criterion)}")
    return wrap_parts(parts)


def stochastic_title(
    rec: StochasticRecord, study: str, model: str, head: str = "", tail: str = ""
) -> str:
    """'<head>study — model<tail>' over the :func:`stochastic_subtitle`."""
    return f"{head}{figure_title(study, model)}{tail}\n{stochastic_subtitle(rec)}"


# ------------------------------------------------------------------------------ sweep lines


def line_color(name: str, rank: int) -> str:
    """Colour of sweep line ``name`` (independent, forward, backward; others in turn)."""
    return LINE_COLORS.get(name) or _EXTRA_COLORS[rank % len(_EXTRA_COLORS)]


def line_direction(line: LineData) -> str:
    """'forward', 'backward', 'independent' (the stored direction, else the name's leaf)."""
    return str(line.direction or "").strip() or line.name.rpartition("/")[2]


def line_colors(lines: Sequence[LineData]) -> tuple[list[str], list[str]]:
    """(colour, line style) of each line, in the order given.

    One case (or none): by direction (:data:`LINE_COLORS`: forward blue, backward orange), all
    solid. Several cases: one :data:`CASE_COLORS` colour per case, its backward line lighter
    and dashed, so that cases and directions stay apart in an overlay.
    """
    cases: list[str] = []
    for ln in lines:
        if ln.case not in cases:
            cases.append(ln.case)
    if len(cases) < 2:
        colors = [line_color(line_direction(ln), i) for i, ln in enumerate(lines)]
        return colors, ["-"] * len(colors)
    colors, styles = [], []
    for ln in lines:
        base = CASE_COLORS[cases.index(ln.case) % len(CASE_COLORS)]
        backward = line_direction(ln) == "backward"
        colors.append(mcolors.to_hex(lighten(base, BACKWARD_LIGHTEN)) if backward else base)
        styles.append("--" if backward else "-")
    return colors, styles


def line_sort_key(line: LineData) -> tuple:
    """Display order: by case (``case_index``), then independent, forward, backward, others
    by name."""
    rank = {name: i for i, name in enumerate(LINE_ORDER)}
    return (int(line.case_index), rank.get(line_direction(line), len(rank)), line.name)


@dataclass
class Sweep:
    """The sweep lines of a store in display order (by case, then independent, forward,
    backward), with a colour and line style each (:func:`line_colors`), and the study and
    model names for titles."""

    lines: list[LineData]
    study: str = ""
    model: str = ""
    events: EventTable | None = None
    colors: list[str] = field(init=False)
    styles: list[str] = field(init=False)

    def __post_init__(self) -> None:
        self.lines = sorted(self.lines, key=line_sort_key)
        self.colors, self.styles = line_colors(self.lines)

    @classmethod
    def read(cls, reader: StoreReader) -> Sweep | None:
        """The store's sweep lines, or None when it has none."""
        lines = [ln for ln in reader.lines() if ln.n > 0]
        return cls(lines, *study_model(reader), reader.events()) if lines else None

    @property
    def first(self) -> LineData:
        return self.lines[0]

    @property
    def xlabel(self) -> str:
        """'backlash b' with the parameter's unit."""
        ln = self.first
        return with_units(with_symbol(ln.parameter, ln.parameter_symbol), ln.parameter_unit)

    @property
    def n_failed(self) -> int:
        return int(sum(ln.failed.sum() for ln in self.lines))

    @property
    def n_diverged(self) -> int:
        return int(sum(ln.diverged.sum() for ln in self.lines))

    @property
    def n_pending(self) -> int:
        return int(sum((~ln.done).sum() for ln in self.lines))

    @property
    def n_rows(self) -> int:
        return int(sum(ln.n for ln in self.lines))

    @property
    def n_poincare(self) -> int:
        """Observables with Poincaré samples."""
        return max((ln.poincare.shape[2] for ln in self.lines if ln.poincare.shape[1]), default=0)

    @property
    def n_rms(self) -> int:
        return max((ln.rms.shape[1] for ln in self.lines), default=0)

    @property
    def has_lyapunov(self) -> bool:
        return any(ln.lyapunov.shape[1] > 0 for ln in self.lines)

    def observable_name(self, index: int) -> str:
        names = self.first.observable
        return str(names[index]) if index < len(names) else f"observable_{index}"

    def observable_symbol(self, index: int) -> str:
        """'λ', or the humanized name when the observable has no symbol."""
        symbols = self.first.observable_symbols
        sym = str(symbols[index]).strip() if index < len(symbols) else ""
        return sym or humanize(self.observable_name(index))

    def observable_unit(self, index: int) -> str:
        units = self.first.observable_units
        return str(units[index]) if index < len(units) else "-"

    def observable_label(self, index: int, units: bool = True) -> str:
        """'mesh displacement λ [b_c]' (name, symbol and unit)."""
        symbols = self.first.observable_symbols
        label = with_symbol(
            self.observable_name(index), symbols[index] if index < len(symbols) else ""
        )
        return with_units(label, self.observable_unit(index)) if units else label

    def lle_label(self) -> str:
        return with_units(LLE_LABEL, self.first.lle_unit)

    def title(self) -> str:
        """'study — model (n failed points, m diverged points, k of n points pending)'."""
        notes = []
        if self.n_failed:
            notes.append(f"{plural(self.n_failed, 'failed point')}")
        if self.n_diverged:
            notes.append(f"{plural(self.n_diverged, 'diverged point')}")
        if self.n_pending:
            notes.append(f"{self.n_pending} of {plural(self.n_rows, 'point')} pending")
        return figure_title(self.study, self.model, notes)

    def values(self) -> np.ndarray:
        """Every swept value of every line (the grid, computed or not)."""
        return np.concatenate([ln.values for ln in self.lines])


def poincare_points(line: LineData, index: int) -> tuple[np.ndarray, np.ndarray]:
    """(parameter, sample) pairs of observable ``index`` at the computed, not failed rows."""
    y = np.asarray(line.poincare[:, :, index], dtype=float)
    x = np.broadcast_to(line.values[:, None], y.shape)
    shown = line.done & (line.status == 0)
    keep = np.isfinite(y) & np.isfinite(x) & shown[:, None]
    return x[keep], y[keep]


def row_series(line: LineData, data: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(values, data) sorted by value, NaN at failed, diverged and pending rows (gaps in
    lines)."""
    o = line.order
    y = np.asarray(data, dtype=float).copy()
    y[~line.done | (line.status != 0)] = np.nan
    return line.values[o], y[o]


def line_style(n: int) -> dict:
    """Line plot keywords: dots on the points only while they stay distinguishable."""
    return {"marker": "." if n <= 120 else None, "ms": 3, "lw": 1.0}


def plot_rows(ax, sweep: Sweep, data: Callable[[LineData], np.ndarray | None]) -> None:
    """One line per sweep line of ``data(line)`` ((n,) per row, None: nothing) vs the value."""
    for line, color, ls in zip(sweep.lines, sweep.colors, sweep.styles, strict=True):
        y = data(line)
        if y is None:
            continue
        x, y = row_series(line, y)
        ax.plot(x, y, ls=ls, color=color, alpha=0.9, zorder=3, **line_style(line.n))


def dot_size(sweep: Sweep) -> float:
    """Marker size (points) of Poincaré dots from the grid density and samples per column."""
    n = max((ln.n for ln in sweep.lines), default=1)
    column_pt = 6.2 * 72 / max(n, 1)  # width of one parameter column, points
    ms = float(np.clip(0.6 * column_pt, 0.4, 2.0))
    per_column = max((ln.poincare.shape[1] for ln in sweep.lines), default=0)
    return min(ms, 0.6) if per_column > 200 else ms


#: quantiles of the data that bound the axis of :func:`robust_ylim`
ROBUST_QUANTILES = (0.002, 0.998)
#: the axis is cut to the robust range only when the full range is this many times wider
ROBUST_FACTOR = 10.0


def robust_ylim(axes, data) -> int:
    """Cut the y range of ``axes`` (one axis or a list sharing a scale) to the bulk of
    ``data`` when a few values lie far outside it (e.g. a response growing towards
    divergence near a point that diverged): to the 0.2–99.8 % quantiles, padded, when the full
    range is more than ten times wider. A grey note in the first axis says how many values lie
    beyond and how far. Returns the number of values beyond (0: nothing changed)."""
    axes = list(axes) if isinstance(axes, list | tuple) else [axes]
    y = np.asarray(data, dtype=float).ravel()
    y = y[np.isfinite(y)]
    if y.size < 20:
        return 0
    lo, hi = np.quantile(y, ROBUST_QUANTILES)
    full = float(y.max() - y.min())
    span = max(float(hi - lo), 1e-12 * max(1.0, abs(float(hi))))
    if full <= ROBUST_FACTOR * span:
        return 0
    pad = 0.08 * span
    lo, hi = lo - pad, hi + pad
    beyond = int(((y < lo) | (y > hi)).sum())
    for ax in axes:
        ax.set_ylim(lo, hi)
    far = y[np.argmax(np.abs(y - 0.5 * (lo + hi)))]
    axes[0].text(
        0.995,
        0.97,
        f"{beyond} value{'s' if beyond != 1 else ''} beyond the axis (to {far:.3g})",
        transform=axes[0].transAxes,
        ha="right",
        va="top",
        fontsize="x-small",
        color="0.35",
        zorder=6,
    )
    return beyond


def sweep_poincare_values(lines: list[LineData], index: int) -> np.ndarray:
    """Every Poincaré sample of observable ``index`` the sweep figures draw of ``lines``."""
    parts = [
        poincare_points(line, index)[1]
        for line in lines
        if line.poincare.shape[1] and index < line.poincare.shape[2]
    ]
    return np.concatenate(parts) if parts else np.empty(0)


def poincare_dots(ax, sweep: Sweep, index: int, scale: float = 1.0) -> None:
    """The Poincaré samples of observable ``index`` vs the parameter, one colour per line;
    later lines smaller on top, so that coinciding attractors stay visible."""
    size = scale * dot_size(sweep)
    multi = len(sweep.lines) > 1
    for rank, (line, color) in enumerate(zip(sweep.lines, sweep.colors, strict=True)):
        if line.poincare.shape[1] == 0 or index >= line.poincare.shape[2]:
            continue
        x, y = poincare_points(line, index)
        ms = size if rank == 0 or not multi else 0.55 * size
        ax.plot(
            x,
            y,
            ls="none",
            marker="o",
            ms=ms,
            mew=0,
            color=color,
            alpha=0.8,
            rasterized=True,
            zorder=2,
        )


def line_handles(sweep: Sweep) -> list:
    """Legend entries of the sweep lines, labelled with :attr:`LineData.label` (case and
    direction); none for a lone line."""
    if len(sweep.lines) < 2:
        return []
    return [
        Line2D([], [], color=color, ls=ls, marker="o", ms=4, lw=1.2, label=line.label)
        for line, color, ls in zip(sweep.lines, sweep.colors, sweep.styles, strict=True)
    ]


# ------------------------------------------------------------------------------ chaos shading


def chaotic_spans(values: np.ndarray, is_chaotic: np.ndarray) -> list[tuple[float, float]]:
    """Parameter intervals covered by contiguous runs of chaotic points.

    ``values`` may be in any order (a backward sweep is decreasing); the points are sorted by
    value first and NaN values are dropped. Each run of consecutive chaotic points
    ``v_first .. v_last`` becomes ``[v_first - dv_left/2, v_last + dv_right/2]`` where
    ``dv_left`` / ``dv_right`` are the spacings to the neighbouring (non-chaotic) points; a run
    touching either end of the grid is clipped to the value range there (the edges of
    :func:`gearsweep.analysis.stochastic.chaotic_intervals`).
    """
    v = np.asarray(values, dtype=float).ravel()
    c = np.asarray(is_chaotic, dtype=bool).ravel()
    if v.shape != c.shape:
        raise ValueError(f"values and is_chaotic differ in length: {v.size} != {c.size}")
    keep = np.isfinite(v)
    order = np.argsort(v[keep], kind="stable")
    v, c = v[keep][order], c[keep][order]
    edges = np.diff(np.concatenate([[0], c.astype(np.int8), [0]]))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    n = v.size
    spans = []
    for i, j in zip(starts, stops, strict=True):
        lo = v[i] - 0.5 * (v[i] - v[i - 1]) if i > 0 else v[i]
        hi = v[j] + 0.5 * (v[j + 1] - v[j]) if j < n - 1 else v[j]
        spans.append((float(lo), float(hi)))
    return spans


def _intersect(a: list[tuple[float, float]], b: list[tuple[float, float]]):
    """Intersection of two sorted lists of disjoint intervals (positive-length pieces)."""
    out, i, j = [], 0, 0
    while i < len(a) and j < len(b):
        lo, hi = max(a[i][0], b[j][0]), min(a[i][1], b[j][1])
        if hi > lo:
            out.append((lo, hi))
        if a[i][1] < b[j][1]:
            i += 1
        else:
            j += 1
    return out


def _subtract(a: list[tuple[float, float]], b: list[tuple[float, float]]):
    """``a`` minus ``b`` for sorted lists of disjoint intervals (positive-length pieces)."""
    out = []
    for lo, hi in a:
        cur = lo
        for blo, bhi in b:
            if bhi <= cur or blo >= hi:
                continue
            if blo > cur:
                out.append((cur, blo))
            cur = max(cur, bhi)
        if hi > cur:
            out.append((cur, hi))
    return out


def lighten(color: str, amount: float = 0.75) -> tuple[float, float, float]:
    """Blend ``color`` towards white by ``amount`` (0 = unchanged, 1 = white)."""
    r, g, b = mcolors.to_rgb(color)
    return (r + (1 - r) * amount, g + (1 - g) * amount, b + (1 - b) * amount)


@dataclass(frozen=True)
class ChaosLayer:
    """Shaded parameter intervals with their colour and legend label."""

    color: tuple[float, float, float]
    spans: list[tuple[float, float]]
    label: str


def _union(parts: Iterable[list[tuple[float, float]]]) -> list[tuple[float, float]]:
    """Union of lists of intervals, as a sorted list of disjoint intervals."""
    spans = sorted(span for part in parts for span in part)
    out: list[tuple[float, float]] = []
    for lo, hi in spans:
        if out and lo <= out[-1][1]:
            out[-1] = (out[-1][0], max(out[-1][1], hi))
        else:
            out.append((lo, hi))
    return out


def chaos_layers(named: Sequence[tuple[str, str, list[tuple[float, float]]]]) -> list[ChaosLayer]:
    """Shading of the chaotic intervals of several lines, ``(name, colour, spans)`` each.

    Intervals chaotic in every line get the chaos colour and the label "chaotic"; with two
    lines, intervals chaotic in one line only get a light tint of its colour and
    "chaotic (<line> only)"; with more lines (cases overlaid), intervals chaotic in some but
    not all lines get one paler chaos tint, "chaotic (some lines)", and the common intervals
    "chaotic (every line)".
    """
    if not any(spans for _, _, spans in named):
        return []
    chaos = mcolors.to_rgb(CHAOS_COLOR)
    if len({tuple(spans) for _, _, spans in named}) == 1:
        return [ChaosLayer(chaos, named[0][2], CHAOS_LABEL)]
    common = named[0][2]
    for _, _, spans in named[1:]:
        common = _intersect(common, spans)
    if len(named) > 2:
        some = _subtract(_union(spans for _, _, spans in named), common)
        layers = [ChaosLayer(chaos, common, f"{CHAOS_LABEL} (every line)")] if common else []
        if some:
            layers.append(
                ChaosLayer(lighten(CHAOS_COLOR, 0.6), some, f"{CHAOS_LABEL} (some lines)")
            )
        return layers
    layers = [ChaosLayer(chaos, common, CHAOS_LABEL)] if common else []
    for name, color, spans in named:
        only = _subtract(spans, common)
        if only:
            layers.append(ChaosLayer(lighten(color, 0.72), only, f"{CHAOS_LABEL} ({name} only)"))
    return layers


def sweep_chaos(sweep: Sweep) -> list[ChaosLayer]:
    """Chaos layers of the sweep lines, from their computed rows only."""
    named = [
        (ln.label, color, chaotic_spans(ln.values[ln.done], ln.chaotic[ln.done]))
        for ln, color in zip(sweep.lines, sweep.colors, strict=True)
    ]
    return chaos_layers(named)


def map_chaos(values: np.ndarray, chaotic: np.ndarray) -> list[ChaosLayer]:
    """The chaos layer of one set of points (e.g. an LLE map)."""
    return chaos_layers([("map", CHAOS_COLOR, chaotic_spans(values, chaotic))])


def shade(axes: Iterable, layers: Sequence[ChaosLayer]) -> list:
    """Shade ``layers`` on every axis; returns their legend handles."""
    axes = list(axes)
    for layer in layers:
        for ax in axes:
            for lo, hi in layer.spans:
                if hi > lo:
                    ax.axvspan(lo, hi, color=layer.color, lw=0, zorder=0)
                else:  # a one-point grid: a thin line
                    ax.axvline(lo, color=layer.color, lw=2.0, zorder=0)
    return [Patch(facecolor=ly.color, edgecolor="none", label=ly.label) for ly in layers]


# ------------------------------------------------------------------------------ markers, axes


def cell_edges(values: np.ndarray) -> np.ndarray:
    """(n + 1,) edges of cells centred on the sorted ``values`` (midpoints between values,
    half a spacing beyond either end; a lone value gets a cell of 2 % of its size)."""
    v = np.sort(np.asarray(values, dtype=float).ravel())
    if v.size == 0:
        return np.empty(0)
    if v.size == 1:
        half = max(abs(float(v[0])) * 0.01, 1e-12)
        return np.array([v[0] - half, v[0] + half])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])


def _mark_rows(ax, xs: np.ndarray, height: float, mark: dict, label: str) -> list:
    """Markers at the parameter values ``xs`` at ``height`` (axes fraction) of ``ax``; the
    legend handle 'label (n)', or [] when there are none."""
    ax.plot(
        xs,
        np.full(xs.shape, height),
        transform=ax.get_xaxis_transform(),
        clip_on=False,
        zorder=5,
        **mark,
    )
    return [Line2D([], [], label=f"{label} ({xs.size})", **mark)]


def _finite(xs: np.ndarray) -> np.ndarray:
    xs = np.asarray(xs, dtype=float).ravel()
    return xs[np.isfinite(xs)]


def mark_failed(ax, xs: np.ndarray) -> list:
    """Red crosses at the bottom of ``ax`` (room made below the data) at the parameter values
    ``xs`` of failed points; returns the legend handle 'failed (n)'."""
    xs = _finite(xs)
    if xs.size == 0:
        return []
    lo, hi = ax.get_ylim()
    ax.set_ylim(lo - 0.07 * (hi - lo), hi)
    return _mark_rows(ax, xs, 0.035, _FAILED_MARK, "failed")


def mark_diverged(ax, xs: np.ndarray) -> list:
    """Black triangles at the top of ``ax`` at the parameter values ``xs`` of points whose
    response grew without bound; returns the legend handle 'diverged (n)'."""
    xs = _finite(xs)
    return _mark_rows(ax, xs, 0.97, _DIVERGED_MARK, "diverged") if xs.size else []


def failed_values(sweep: Sweep) -> np.ndarray:
    """Parameter values of the failed rows of every line."""
    return np.concatenate([ln.values[ln.failed] for ln in sweep.lines])


def diverged_values(sweep: Sweep) -> np.ndarray:
    """Parameter values of the diverged rows (unbounded response) of every line."""
    return np.concatenate([ln.values[ln.diverged] for ln in sweep.lines])


def set_xrange(ax, *arrays: np.ndarray | None) -> None:
    """x limits over the finite values of ``arrays``, 1 % padding either side."""
    parts = [np.ravel(np.asarray(a, dtype=float)) for a in arrays if a is not None]
    vals = np.concatenate(parts) if parts else np.empty(0)
    vals = vals[np.isfinite(vals)]
    if vals.size and vals.max() > vals.min():
        lo, hi = float(vals.min()), float(vals.max())
        pad = 0.01 * (hi - lo)
        ax.set_xlim(lo - pad, hi + pad)


def legend_columns(fig: Figure, labels: Sequence[str], ncols: int) -> int:
    """At most ``ncols`` legend columns, fewer where the legend would be wider than the
    figure. The width is estimated as matplotlib lays the entries out (column by column, each
    column as wide as its longest label): 0.55 em per character, 1.6 em of handle, 0.8 em of
    padding and 1.4 em between columns, at the legend font size of :data:`STYLE`. The rows are
    filled evenly (6 entries that do not fit in one row: 2 rows of 3)."""
    em = float(STYLE["legend.fontsize"]) / 72.0  # inches
    lengths = [len(str(t)) for t in labels]
    for n in range(max(min(ncols, len(lengths)), 1), 1, -1):
        rows = -(-len(lengths) // n)
        columns = [lengths[k : k + rows] for k in range(0, len(lengths), rows)]
        width = sum(em * (0.55 * max(c) + 1.6 + 0.8 + 1.4) for c in columns)
        if width <= 0.96 * fig.get_figwidth():
            return -(-len(lengths) // rows)  # rows filled evenly
    return 1


def figure_legend(fig: Figure, handles: list, ncols: int | None = None) -> None:
    """The legend below the axes (two rows beyond five entries; more rows where the columns
    would not fit the figure's width, :func:`legend_columns`)."""
    if not handles:
        return
    if ncols is None:
        ncols = len(handles) if len(handles) <= 5 else -(-len(handles) // 2)
        ncols = legend_columns(fig, [h.get_label() for h in handles], ncols)
    fig.legend(
        handles=handles,
        loc="outside lower center",
        ncols=ncols,
        frameon=False,
        handlelength=1.6,
        columnspacing=1.4,
    )


def no_data_text(ax, text: str, **kw) -> None:
    """A grey note in the middle of an axis with nothing to show."""
    kw = {"ha": "center", "va": "center", "color": "0.4", **kw}
    ax.text(0.5, 0.5, text, transform=ax.transAxes, **kw)


def pick_indices(n: int, cap: int) -> np.ndarray:
    """At most ``cap`` evenly spaced indices of ``range(n)``, first and last included."""
    if n <= 0:
        return np.empty(0, dtype=int)
    if n <= cap:
        return np.arange(n)
    return np.unique(np.round(np.linspace(0, n - 1, cap)).astype(int))


def finish_sweep(fig: Figure, bottom, sweep: Sweep, handles: list) -> None:
    """The common end of a figure vs the swept parameter: failed markers on the ``bottom``
    axis, its x label and range (the whole grid), the title and the legend."""
    handles = handles + mark_failed(bottom, failed_values(sweep))
    handles = handles + mark_diverged(bottom, diverged_values(sweep))
    bottom.set_xlabel(sweep.xlabel)
    set_xrange(bottom, sweep.values())
    fig.suptitle(sweep.title())
    figure_legend(fig, handles)
