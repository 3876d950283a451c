"""Shared helpers for the figure kinds: style, store reading, labels, chaotic spans, saving.

Everything here reads stores only (h5py in read mode, opened by the caller) and draws on
``matplotlib.figure.Figure`` objects directly, so no pyplot global state is touched.
"""

from __future__ import annotations

import json
import re
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import matplotlib
import numpy as np
from matplotlib import colors as mcolors
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

FORMATS = ("png", "pdf", "svg")
DPI = 200
FIGSIZE = (7.0, 6.0)

DIRECTION_ORDER = ("independent", "forward", "backward")
DIRECTION_COLORS = {
    "independent": "#1f4e8c",
    "forward": "#1f77b4",
    "backward": "#ff7f0e",
}
_EXTRA_COLORS = ("#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf")
CHAOS_COLOR = "#e3d5f2"
CHAOS_LABEL = "chaotic"
FAILED_COLOR = "#d62728"
DEFAULT_CHAOTIC_CODE = 3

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


# --------------------------------------------------------------------------- pure helpers


def chaotic_spans(values: np.ndarray, is_chaotic: np.ndarray) -> list[tuple[float, float]]:
    """Parameter intervals covered by contiguous runs of chaotic points.

    ``values`` may be in any order (a backward sweep is decreasing); the points are sorted by
    value first and NaN values are dropped.  Each run of consecutive chaotic points
    ``v_first .. v_last`` becomes ``[v_first - dv_left/2, v_last + dv_right/2]`` where
    ``dv_left`` / ``dv_right`` are the spacings to the neighbouring (non-chaotic) points; a run
    touching either end of the grid is clipped to the value range there.
    """
    v = np.asarray(values, dtype=float).ravel()
    c = np.asarray(is_chaotic, dtype=bool).ravel()
    if v.shape != c.shape:
        raise ValueError(f"values and is_chaotic differ in length: {v.size} != {c.size}")
    keep = np.isfinite(v)
    v, c = v[keep], c[keep]
    order = np.argsort(v, kind="stable")
    v, c = v[order], c[order]
    n = v.size
    spans: list[tuple[float, float]] = []
    i = 0
    while i < n:
        if not c[i]:
            i += 1
            continue
        j = i
        while j + 1 < n and c[j + 1]:
            j += 1
        lo = v[i] - 0.5 * (v[i] - v[i - 1]) if i > 0 else v[i]
        hi = v[j] + 0.5 * (v[j + 1] - v[j]) if j < n - 1 else v[j]
        spans.append((float(lo), float(hi)))
        i = j + 1
    return spans


def check_format(fmt: str) -> str:
    """Normalise an output format name ("PNG", ".pdf" ...) or raise ValueError."""
    norm = str(fmt).strip().lower().lstrip(".")
    if norm not in FORMATS:
        raise ValueError(f"unknown figure format {fmt!r}; choose one of {', '.join(FORMATS)}")
    return norm


def safe_filename(name: str) -> str:
    """A name usable as a file name component (observable names go into file names)."""
    cleaned = re.sub(r"[^A-Za-z0-9_.-]+", "_", str(name)).strip("._")
    return cleaned or "observable"


def humanize(name: str) -> str:
    return str(name).replace("_", " ").strip()


def with_symbol(name: str, symbol: str | None) -> str:
    """'backlash' + 'b' -> 'backlash b'; no duplication when the symbol is the name."""
    text = humanize(name)
    if symbol and str(symbol).strip() and str(symbol).strip() != str(name).strip():
        return f"{text} {str(symbol).strip()}"
    return text


def with_units(label: str, units: str | None) -> str:
    if units is None or str(units).strip().lower() in _NO_UNITS:
        return label
    return f"{label} [{str(units).strip()}]"


def lighten(color: str, amount: float = 0.75) -> tuple[float, float, float]:
    """Blend ``color`` towards white by ``amount`` (0 = unchanged, 1 = white)."""
    r, g, b = mcolors.to_rgb(color)
    return (r + (1 - r) * amount, g + (1 - g) * amount, b + (1 - b) * amount)


# --------------------------------------------------------------------------- attribute reading


def attr_str(obj: h5py.HLObject, name: str, default: str | None = None) -> str | None:
    if name not in obj.attrs:
        return default
    value = obj.attrs[name]
    if isinstance(value, bytes):
        return value.decode("utf-8", errors="replace")
    if isinstance(value, np.ndarray) and value.shape == ():
        value = value[()]
        if isinstance(value, bytes):
            return value.decode("utf-8", errors="replace")
    return str(value)


def attr_json(obj: h5py.HLObject, name: str, default=None):
    text = attr_str(obj, name)
    if text is None:
        return default
    try:
        return json.loads(text)
    except (TypeError, ValueError):
        return default


def study_name(store: h5py.File, store_path: Path | None = None) -> str:
    """The study name (root attribute ``study``), falling back to the store's file stem."""
    name = attr_str(store, "study")
    if name:
        name = Path(name.strip()).name
    if not name:
        name = Path(store_path).stem if store_path is not None else "study"
    return name


def check_schema(store: h5py.File, supported: int, store_path: Path | str = "") -> None:
    """Refuse stores written by a newer schema than this gearsweep reads."""
    if "schema_version" not in store.attrs:
        return
    try:
        version = int(store.attrs["schema_version"])
    except (TypeError, ValueError):
        return
    if version > supported:
        raise ValueError(
            f"store {store_path} has schema version {version}; this gearsweep reads schema "
            f"versions up to {supported}: a newer gearsweep (schema {version}) is needed"
        )


# --------------------------------------------------------------------------- sweep reading


def _read(group: h5py.Group, name: str) -> np.ndarray | None:
    ds = group.get(name)
    if not isinstance(ds, h5py.Dataset):
        return None
    return ds[()]


@dataclass
class Direction:
    """One ``/sweep/<direction>`` group, read into memory except the (large) Poincaré set."""

    name: str
    color: str
    values: np.ndarray
    poincare: h5py.Dataset | None = None
    lyapunov: np.ndarray | None = None
    rms: np.ndarray | None = None
    motion: np.ndarray | None = None
    status: np.ndarray | None = None
    chaotic_code: int | None = DEFAULT_CHAOTIC_CODE
    lyapunov_units: str | None = None

    @property
    def n(self) -> int:
        return int(self.values.shape[0])

    @property
    def order(self) -> np.ndarray:
        """Indices that sort the points by parameter value (for line plots)."""
        return np.argsort(self.values, kind="stable")

    @property
    def failed(self) -> np.ndarray:
        if self.status is None:
            return np.zeros(self.n, dtype=bool)
        return np.asarray(self.status).ravel()[: self.n] != 0

    @property
    def chaotic(self) -> np.ndarray:
        if self.motion is None or self.chaotic_code is None:
            return np.zeros(self.n, dtype=bool)
        return np.asarray(self.motion).ravel()[: self.n] == self.chaotic_code

    @property
    def n_lyapunov(self) -> int:
        if self.lyapunov is None or self.lyapunov.ndim != 2:
            return 0
        return int(self.lyapunov.shape[1])

    @property
    def n_poincare_obs(self) -> int:
        if self.poincare is None or self.poincare.ndim != 3 or self.poincare.shape[1] == 0:
            return 0
        return int(self.poincare.shape[2])

    @property
    def n_rms_obs(self) -> int:
        if self.rms is None or self.rms.ndim != 2:
            return 0
        return int(self.rms.shape[1])

    def poincare_samples(self, index: int) -> tuple[np.ndarray, np.ndarray]:
        """(parameter, sample) pairs of observable ``index``; NaN padding and failed points
        removed."""
        y = np.asarray(self.poincare[:, :, index], dtype=float)
        x = np.broadcast_to(self.values[:, None], y.shape)
        keep = np.isfinite(y) & np.isfinite(x) & ~self.failed[:, None]
        return x[keep], y[keep]

    def line(self, data: np.ndarray, column: int) -> tuple[np.ndarray, np.ndarray]:
        """(values, data[:, column]) sorted by value, NaN at failed points (gaps in lines)."""
        o = self.order
        y = np.asarray(data[:, column], dtype=float).copy()
        y[self.failed] = np.nan
        return self.values[o], y[o]


@dataclass
class Sweep:
    study: str
    model: str
    parameter: str
    parameter_label: str
    parameter_units: str | None
    observables: list[str]
    observable_labels: list[str]
    directions: list[Direction] = field(default_factory=list)

    @property
    def xlabel(self) -> str:
        return with_units(with_symbol(self.parameter, self.parameter_label), self.parameter_units)

    @property
    def n_failed(self) -> int:
        return int(sum(d.failed.sum() for d in self.directions))

    @property
    def value_range(self) -> tuple[float, float] | None:
        vals = np.concatenate([d.values for d in self.directions]) if self.directions else []
        vals = np.asarray(vals, dtype=float)
        vals = vals[np.isfinite(vals)]
        if vals.size == 0:
            return None
        return float(vals.min()), float(vals.max())

    def observable_name(self, index: int) -> str:
        if index < len(self.observables):
            return str(self.observables[index])
        return f"observable_{index}"

    def observable_label(self, index: int) -> str:
        """'mesh displacement λ' from name + symbol (the symbol alone when there's no name)."""
        name = self.observable_name(index)
        symbol = self.observable_labels[index] if index < len(self.observable_labels) else None
        return with_symbol(name, symbol)

    def observable_symbol(self, index: int) -> str:
        if index < len(self.observable_labels) and str(self.observable_labels[index]).strip():
            return str(self.observable_labels[index]).strip()
        return humanize(self.observable_name(index))

    def title(self) -> str:
        text = self.study
        if self.model:
            text = f"{text} — {self.model}"
        nf = self.n_failed
        if nf:
            text = f"{text} ({nf} failed point{'s' if nf != 1 else ''})"
        return text


def code_named_chaotic(codes: dict) -> int | None:
    """The code that a ``motion_codes`` mapping names "chaotic", or None."""
    for code, name in codes.items():
        if str(name).strip().lower() in ("chaotic", "chaos"):
            try:
                return int(code)
            except (TypeError, ValueError):
                continue
    return None


def _chaotic_code(group: h5py.Group) -> int | None:
    ds = group.get("motion")
    if not isinstance(ds, h5py.Dataset):
        return None
    codes = attr_json(ds, "motion_codes")
    if not isinstance(codes, dict):
        return DEFAULT_CHAOTIC_CODE
    return code_named_chaotic(codes)


def _model_name(store: h5py.File) -> str:
    model = attr_str(store, "model", "") or ""
    # the writer may store a JSON object ({"name": ..., "params": ...}) rather than a name
    try:
        parsed = json.loads(model)
    except ValueError:
        return model
    if isinstance(parsed, dict) and "name" in parsed:
        return str(parsed["name"])
    return model if not isinstance(parsed, str) else parsed


def read_sweep(store: h5py.File) -> Sweep | None:
    """The ``/sweep`` group as a :class:`Sweep`, or None when the store holds no sweep."""
    group = store.get("sweep")
    if not isinstance(group, h5py.Group):
        return None
    names = [k for k in group if isinstance(group[k], h5py.Group) and "values" in group[k]]
    names.sort(key=lambda k: (DIRECTION_ORDER.index(k) if k in DIRECTION_ORDER else 99, k))
    if not names:
        return None

    parameter = attr_str(group, "parameter") or "parameter"
    label = attr_str(group, "parameter_label") or parameter
    observables = attr_json(group, "observables", []) or []
    obs_labels = attr_json(group, "observable_labels", []) or []
    if not isinstance(observables, list):
        observables = []
    if not isinstance(obs_labels, list):
        obs_labels = []

    directions: list[Direction] = []
    units = None
    extra = iter(_EXTRA_COLORS * 10)
    for name in names:
        g = group[name]
        values = np.asarray(g["values"][()], dtype=float).ravel()
        if values.size == 0:
            continue
        if units is None:
            units = attr_str(g["values"], "units")
        poincare = g.get("poincare")
        lyap = _read(g, "lyapunov")
        if lyap is not None:
            lyap = np.asarray(lyap, dtype=float)
            if lyap.ndim == 1:
                lyap = lyap[:, None]
        rms = _read(g, "rms")
        if rms is not None:
            rms = np.asarray(rms, dtype=float)
            if rms.ndim == 1:
                rms = rms[:, None]
        directions.append(
            Direction(
                name=name,
                color=DIRECTION_COLORS.get(name) or next(extra),
                values=values,
                poincare=poincare if isinstance(poincare, h5py.Dataset) else None,
                lyapunov=lyap,
                rms=rms,
                motion=_read(g, "motion"),
                status=_read(g, "status"),
                chaotic_code=_chaotic_code(g),
                lyapunov_units=attr_str(g["lyapunov"], "units") if "lyapunov" in g else None,
            )
        )
    if not directions:
        return None
    return Sweep(
        study=study_name(store, Path(store.filename)),
        model=_model_name(store),
        parameter=parameter,
        parameter_label=label,
        parameter_units=units,
        observables=[str(o) for o in observables],
        observable_labels=[str(o) for o in obs_labels],
        directions=directions,
    )


# --------------------------------------------------------------------------- drawing helpers


@contextmanager
def style():
    with matplotlib.rc_context(STYLE):
        yield


def _intersect(a: list[tuple[float, float]], b: list[tuple[float, float]]):
    """Intersection of two sorted lists of disjoint intervals (positive-length pieces only)."""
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
    """``a`` minus ``b`` for sorted lists of disjoint intervals (positive-length pieces only)."""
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


def chaos_layers(sweep: Sweep) -> list[tuple[tuple, list[tuple[float, float]], str]]:
    """(colour, spans, legend label) layers of chaotic shading.

    Ranges chaotic in every direction get the light chaos colour and the label "chaotic";
    ranges chaotic in only some directions get a light tint of each such direction's colour
    and "chaotic (<direction> only)".
    """
    per_dir = [(d, chaotic_spans(d.values, d.chaotic)) for d in sweep.directions]
    if not any(s for _, s in per_dir):
        return []
    if len({tuple(s) for _, s in per_dir}) == 1:
        return [(mcolors.to_rgb(CHAOS_COLOR), per_dir[0][1], CHAOS_LABEL)]
    common = per_dir[0][1]
    for _, s in per_dir[1:]:
        common = _intersect(common, s)
    layers = []
    if common:
        layers.append((mcolors.to_rgb(CHAOS_COLOR), common, CHAOS_LABEL))
    for d, s in per_dir:
        only = _subtract(s, common)
        if only:
            layers.append((lighten(d.color, 0.72), only, f"{CHAOS_LABEL} ({d.name} only)"))
    return layers


def shade_chaos(axes, sweep: Sweep) -> list:
    """Shade the chaotic parameter ranges (see :func:`chaos_layers`) on every axis; returns
    the legend handles."""
    handles = []
    for color, spans, label in chaos_layers(sweep):
        for ax in axes:
            for lo, hi in spans:
                if hi > lo:
                    ax.axvspan(lo, hi, color=color, lw=0, zorder=0)
                else:  # a one-point grid: a thin line
                    ax.axvline(lo, color=color, lw=2.0, zorder=0)
        handles.append(Patch(facecolor=color, edgecolor="none", label=label))
    return handles


def line_style(n: int) -> dict:
    """Line plot keywords: dots on the points only while they stay distinguishable."""
    return {"marker": "." if n <= 120 else None, "ms": 3, "lw": 1.0}


def dot_size(sweep: Sweep) -> float:
    """Marker size (points) of the Poincaré dots, from the grid density and samples/column."""
    n = max((d.n for d in sweep.directions), default=1)
    col_pt = 6.2 * 72 / max(n, 1)  # width of one parameter column in points
    ms = float(np.clip(0.6 * col_pt, 0.4, 2.0))
    per_col = max(
        (d.poincare.shape[1] for d in sweep.directions if d.poincare is not None), default=0
    )
    if per_col > 200:
        ms = min(ms, 0.6)
    return ms


def mark_failed(ax, sweep: Sweep) -> list:
    """Small red crosses at the bottom of ``ax`` at the failed parameter values."""
    xs = [d.values[d.failed] for d in sweep.directions]
    xs = np.concatenate(xs) if xs else np.empty(0)
    xs = xs[np.isfinite(xs)]
    if xs.size == 0:
        return []
    # room below the data for the crosses
    lo, hi = ax.get_ylim()
    ax.set_ylim(lo - 0.07 * (hi - lo), hi)
    ax.plot(
        xs,
        np.full(xs.shape, 0.035),
        transform=ax.get_xaxis_transform(),
        ls="none",
        marker="x",
        ms=4.5,
        mew=1.1,
        color=FAILED_COLOR,
        clip_on=False,
        zorder=5,
    )
    n = sweep.n_failed
    return [
        Line2D(
            [],
            [],
            ls="none",
            marker="x",
            ms=4.5,
            mew=1.1,
            color=FAILED_COLOR,
            label=f"failed ({n})",
        )
    ]


def direction_handles(sweep: Sweep, marker: str = "o") -> list:
    """Legend entries for the sweep directions (none for a lone independent sweep)."""
    if len(sweep.directions) < 2:
        return []
    return [
        Line2D([], [], color=d.color, marker=marker, ms=4, lw=1.2, label=d.name)
        for d in sweep.directions
    ]


def set_xrange(ax, sweep: Sweep) -> None:
    rng = sweep.value_range
    if rng is None:
        return
    lo, hi = rng
    if hi > lo:
        pad = 0.01 * (hi - lo)
        ax.set_xlim(lo - pad, hi + pad)


def finish(fig: Figure, sweep: Sweep, handles: list) -> None:
    fig.suptitle(sweep.title())
    if handles:
        fig.legend(
            handles=handles,
            loc="outside lower center",
            ncols=len(handles) if len(handles) <= 5 else -(-len(handles) // 2),
            frameon=False,
            handlelength=1.6,
            columnspacing=1.4,
        )


def new_figure(figsize=FIGSIZE) -> Figure:
    return Figure(figsize=figsize, dpi=DPI, layout="constrained")


def save_figure(fig: Figure, out_dir: Path, stem: str, fmt: str) -> Path:
    """Write ``fig`` to ``out_dir/stem.fmt`` (creating ``out_dir``) and return the path."""
    fmt = check_format(fmt)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / f"{stem}.{fmt}"
    from gearsweep import __version__

    creator = f"gearsweep {__version__}"
    metadata = {
        "png": {"Software": creator},
        "pdf": {"Creator": creator, "CreationDate": None},
        "svg": {"Creator": creator, "Date": None},
    }[fmt]
    with style():
        fig.savefig(path, format=fmt, dpi=DPI, metadata=metadata)
    return path
