"""Typed readers of stores: the only way plots, tables and the command line see a store.

:func:`open_store` opens a finished store, or the ``.partial`` store of an unfinished run
(named directly, or found beside the final name), checks the schema version, and returns a
:class:`StoreReader` whose methods return typed records: :class:`StoreHeader`,
:class:`LineData` per sweep line, :class:`KeptPoint` per ``points:`` entry and a
:class:`~gearsweep.records.StochasticRecord`. Fields are named after the layout's datasets and
attributes (:mod:`gearsweep.store.layout`); a test checks that the two agree.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from gearsweep import __version__
from gearsweep.analysis.classify import MOTION_NAMES, is_chaotic
from gearsweep.records import (
    CriticalCurveRecord,
    Event,
    EventTable,
    LLEMapRecord,
    MonteCarloRecord,
    QuadratureRecord,
    StochasticRecord,
)
from gearsweep.solvers.status import MESSAGES, RUNAWAY, is_failure
from gearsweep.store.journal import count_records
from gearsweep.store.layout import (
    EVENTS,
    KEPT_POINT,
    MAP,
    ROOT,
    RUN,
    SCHEMA_VERSION,
    STOCHASTIC,
    SWEEP_LINE,
    AttrSpec,
    DatasetSpec,
)
from gearsweep.store.paths import journal_path, partial_path

#: schema versions this gearsweep reads (older ones are refused with what to do)
READABLE_SCHEMAS = (SCHEMA_VERSION,)


class StoreError(Exception):
    """A store that cannot be read or written (the message says why and what to do)."""


def code_tables() -> dict[str, str]:
    """The code tables stored beside code datasets (JSON: code -> name or message)."""
    return {
        "motion": json.dumps({str(k): v for k, v in MOTION_NAMES.items()}),
        "status": json.dumps({str(k): v for k, v in MESSAGES.items()}),
    }


# ------------------------------------------------------------------------------ records


@dataclass
class StoreHeader:
    """Root attributes (see the layout's ``ROOT``), plus where the store is and whether it is
    the partial store of an unfinished run."""

    path: Path
    partial: bool
    gearsweep_version: str
    schema_version: int
    study: str
    model: str
    model_title: str
    config_yaml: str
    created: str
    elapsed_s: float
    command: str
    complete: bool
    versions: dict
    derived_params: dict
    model_params: dict
    physical_params: dict
    jobs: int
    jobs_used: int
    backend: str
    start_method: str
    resumes: int
    journal_records: int = 0


@dataclass
class LineData:
    """One sweep line ``/sweep/<name>``: every dataset of the layout's ``SWEEP_LINE`` (rows in
    sweep order) and its attributes. Rows not yet computed (``done`` False) hold fill values."""

    name: str
    values: np.ndarray
    sample: np.ndarray
    observable: list[str]
    exponent: np.ndarray
    state: list[str]
    switch: list[str]
    extreme: list[str]
    poincare: np.ndarray
    lyapunov: np.ndarray
    rms: np.ndarray
    motion: np.ndarray
    period: np.ndarray
    status: np.ndarray
    status_message: list[str]
    final_state: np.ndarray
    n_events: np.ndarray
    forcing_period: np.ndarray
    steps_per_period: np.ndarray
    compute_s: np.ndarray
    switch_range: np.ndarray
    spectral: list[str]
    frequency: np.ndarray
    peak: np.ndarray
    zero_one: np.ndarray
    spectrum: np.ndarray
    peak_to_peak: np.ndarray
    dominant_order: np.ndarray
    dominant_amplitude: np.ndarray
    done: np.ndarray
    parameter: str
    parameter_symbol: str
    parameter_unit: str
    direction: str
    case: str
    case_index: int
    case_overrides: dict
    observable_symbols: list[str]
    observable_units: list[str]
    spectral_symbols: list[str]
    spectral_units: list[str]
    spectrum_window: str
    spectrum_periods: int
    zero_one_test: bool
    state_units: list[str]
    time_unit: str
    lle_unit: str

    @property
    def label(self) -> str:
        """'forward', or 'ζ = 0.06, forward' for a line of a case."""
        return f"{self.case}, {self.direction}" if self.case else self.direction

    @property
    def has_spectra(self) -> bool:
        return self.spectrum.ndim == 3 and self.spectrum.shape[1] > 0

    @property
    def zero_one_chaotic(self) -> np.ndarray:
        """(n,) rows the 0–1 test calls chaotic (K > 0.5; False where not computed)."""
        from gearsweep.analysis.zero_one import zero_one_verdict

        return self.done & (self.status == 0) & zero_one_verdict(self.zero_one)

    @property
    def zero_one_valid(self) -> np.ndarray:
        """(n,) computed, not failed rows with a K (all False without the 0–1 test)."""
        if not self.zero_one_test:
            return np.zeros(self.n, dtype=bool)
        return self.done & (self.status == 0) & np.isfinite(self.zero_one)

    @property
    def indicators_disagree(self) -> np.ndarray:
        """(n,) rows where the motion class (the one definition of chaos) and the 0–1 test
        (K > 0.5) disagree; only :attr:`zero_one_valid` rows count."""
        return self.zero_one_valid & (self.chaotic != self.zero_one_chaotic)

    @property
    def n(self) -> int:
        return int(self.values.shape[0])

    @property
    def order(self) -> np.ndarray:
        """Indices that sort the rows by parameter value."""
        return np.argsort(self.values, kind="stable")

    @property
    def failed(self) -> np.ndarray:
        """(n,) computed rows that failed (a non-zero status other than a diverged response)."""
        return self.done & is_failure(self.status)

    @property
    def diverged(self) -> np.ndarray:
        """(n,) computed rows whose response grew without bound (status RUNAWAY: motion class
        "diverged", a result, not a failure)."""
        return self.done & (self.status == RUNAWAY)

    @property
    def chaotic(self) -> np.ndarray:
        """(n,) computed rows classified chaotic (the one definition of chaos)."""
        return self.done & is_chaotic(self.motion)

    @property
    def lle(self) -> np.ndarray:
        """(n,) largest Lyapunov exponent, NaN where failed, pending or not computed."""
        if self.lyapunov.shape[1] == 0:
            return np.full(self.n, np.nan)
        out = self.lyapunov[:, 0].copy()
        out[~self.done | (self.status != 0)] = np.nan
        return out


@dataclass
class KeptPoint:
    """One ``points:`` entry ``/points/<index>`` (the layout's ``KEPT_POINT``)."""

    index: int
    component: list[str]
    t: np.ndarray
    state: np.ndarray
    n_samples: int
    lyapunov: np.ndarray
    motion: int
    period: int
    status: int
    status_message: str
    final_state: np.ndarray
    n_events: int
    forcing_period: float
    steps_per_period: int
    compute_s: float
    observable: list[str]
    observables: np.ndarray
    spectral: list[str]
    frequency: np.ndarray
    peak: np.ndarray
    zero_one: float
    spectrum: np.ndarray
    peak_to_peak: np.ndarray
    dominant_order: np.ndarray
    dominant_amplitude: np.ndarray
    done: bool
    params: dict
    overrides: dict
    observable_symbols: list[str]
    observable_units: list[str]
    spectral_symbols: list[str]
    spectral_units: list[str]
    spectrum_window: str
    spectrum_periods: int
    excitation_orders: list
    time_unit: str
    lle_unit: str
    state_units: list[str]

    @property
    def has_spectra(self) -> bool:
        return self.spectrum.ndim == 2 and self.spectrum.shape[0] > 0

    @property
    def lle(self) -> float:
        return float(self.lyapunov[0]) if self.lyapunov.size and self.status == 0 else np.nan

    def history(self) -> tuple[np.ndarray, np.ndarray]:
        """(t (T,), state (T, dim)) of the recorded samples."""
        n = int(self.n_samples)
        return self.t[:n], self.state[:n]


@dataclass
class MapData:
    """A two-parameter map ``/map/<name>`` (the layout's ``MAP``): every field of
    :class:`LineData` with a leading row axis, plus the rows' parameter. :meth:`row` gives
    one row as a :class:`LineData` (a sweep line of ``sweep.parameter``)."""

    name: str
    row_values: np.ndarray
    row_parameter: str
    row_parameter_symbol: str
    row_parameter_unit: str
    fields: dict

    @property
    def values(self) -> np.ndarray:
        """(n_col,) the swept values along each row, in sweep order."""
        return self.fields["values"]

    @property
    def shape(self) -> tuple[int, int]:
        return (int(self.row_values.shape[0]), int(self.values.shape[0]))

    def __getattr__(self, key: str) -> Any:
        try:
            return self.__dict__["fields"][key]
        except KeyError:
            raise AttributeError(key) from None

    def row(self, i: int) -> LineData:
        """Row ``i`` as a sweep line (named ``<name>/row<i>``)."""
        per_row = {d.path for d in SWEEP_LINE.datasets if d.role != "static"}
        n = self.shape[1]

        def one_row(v: Any) -> Any:  # strings are read as one flat list
            return v[i * n : (i + 1) * n] if isinstance(v, list) else v[i]

        values = {k: (one_row(v) if k in per_row else v) for k, v in self.fields.items()}
        return LineData(name=f"{self.name}/row{i}", **values)


# ------------------------------------------------------------------------------ decoding


def _text(value: Any) -> str:
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace")
    if isinstance(value, np.ndarray) and value.shape == ():
        return _text(value[()])
    return str(value)


def _attr(obj: h5py.HLObject, spec: AttrSpec) -> Any:
    if spec.name not in obj.attrs:
        return {"json": {}, "int": 0, "float": float("nan"), "bool": False}.get(spec.kind, "")
    value = obj.attrs[spec.name]
    if spec.kind == "json":
        return json.loads(_text(value))
    if spec.kind == "floats":
        return np.asarray(value, dtype=float)
    if spec.kind in ("int", "bool"):
        return {"int": int, "bool": bool}[spec.kind](value)
    if spec.kind == "float":
        return float(value)
    return _text(value)


def _dataset(group: h5py.Group, spec: DatasetSpec) -> Any:
    data = group[spec.path][()]
    if spec.dtype.startswith("S"):
        if np.ndim(data) == 0:
            return _text(data)
        return [_text(x) for x in np.asarray(data).ravel()]
    if spec.role == "done":
        return bool(data) if np.ndim(data) == 0 else np.asarray(data, dtype=bool)
    if np.ndim(data) == 0:
        return data.item()
    return np.asarray(data)


def _group_fields(group: h5py.Group, datasets, attrs) -> dict[str, Any]:
    out = {d.path: _dataset(group, d) for d in datasets}
    out.update({a.name: _attr(group, a) for a in attrs})
    return out


def _check_schema(f: h5py.File, path: Path) -> None:
    version = int(f.attrs.get("schema_version", -1))
    if version in READABLE_SCHEMAS:
        return
    written = _text(f.attrs.get("gearsweep_version", "?"))
    if version > SCHEMA_VERSION:
        raise StoreError(
            f"{path}: written with store schema {version} by gearsweep {written}; this "
            f"gearsweep {__version__} reads schema {SCHEMA_VERSION}: a newer gearsweep (one "
            f"that reads schema {version}) is needed"
        )
    raise StoreError(
        f"{path}: written with store schema {version} by gearsweep {written}; this gearsweep "
        f"{__version__} reads schema {SCHEMA_VERSION} only. Rerun the study with this version "
        "(its study file is kept in the store's `config_yaml` attribute), or read the store "
        f"with gearsweep {written}"
    )


# ------------------------------------------------------------------------------ reader


class StoreReader:
    """An open store (read only). Use as a context manager, or call :meth:`close`."""

    def __init__(self, path: Path, partial: bool, final: Path) -> None:
        self.path = path
        self.partial = partial
        self._final = final
        try:
            self._f = h5py.File(path, "r")
        except OSError as exc:
            raise StoreError(f"{path}: not a readable HDF5 store ({exc})") from None
        try:
            _check_schema(self._f, path)
        except StoreError:
            self._f.close()
            raise

    def __enter__(self) -> StoreReader:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        self._f.close()

    def header(self) -> StoreHeader:
        values = {a.name: _attr(self._f, a) for a in ROOT.attrs}
        if self.partial and "run" in self._f:
            run = _group_fields(self._f["run"], RUN.datasets, ())
            values["elapsed_s"], values["resumes"] = run["elapsed_s"], run["resumes"]
        journal = count_records(journal_path(self._final)) if self.partial else 0
        return StoreHeader(self.path, self.partial, **values, journal_records=journal)

    def line_names(self) -> list[str]:
        """Sweep lines, as paths under /sweep, in display order: by case, then independent,
        forward, backward, others by name."""
        return row_group_names(self._f, "sweep")

    def line(self, name: str) -> LineData:
        group = self._f[f"sweep/{name}"]
        return LineData(name=name, **_group_fields(group, SWEEP_LINE.datasets, SWEEP_LINE.attrs))

    def lines(self) -> list[LineData]:
        return [self.line(name) for name in self.line_names()]

    def map_names(self) -> list[str]:
        """Maps, as paths under /map (``forward``, ``<case>/independent``, …), in the order
        of :meth:`line_names`."""
        return row_group_names(self._f, "map")

    def map(self, name: str) -> MapData:
        group = self._f[f"map/{name}"]
        values = _group_fields(group, MAP.datasets, MAP.attrs)
        row = {k: values.pop(k) for k in list(values) if k.startswith("row_")}
        return MapData(name=name, fields=values, **row)

    def maps(self) -> list[MapData]:
        return [self.map(name) for name in self.map_names()]

    def points(self) -> list[KeptPoint]:
        group = self._f.get("points")
        if not isinstance(group, h5py.Group):
            return []
        keys = sorted(group, key=int)
        return [
            KeptPoint(
                index=int(k), **_group_fields(group[k], KEPT_POINT.datasets, KEPT_POINT.attrs)
            )
            for k in keys
        ]

    def events(self) -> EventTable | None:
        """The bifurcation events (``/events``), None if the study did not look for them."""
        group = self._f.get("events")
        if not isinstance(group, h5py.Group):
            return None
        cols = _group_fields(group, EVENTS.datasets, ())
        attrs = {a.name: _attr(group, a) for a in EVENTS.attrs}
        n = len(cols["kind"])
        events = [
            Event(
                line=cols["line"][i],
                kind=cols["kind"][i],
                detail=cols["detail"][i],
                lower=float(cols["lower"][i]),
                upper=float(cols["upper"][i]),
                evaluations=int(cols["evaluations"][i]),
                located=bool(cols["located"][i]),
                jump_size=float(cols["jump_size"][i]),
                surface=cols["surface"][i],
            )
            for i in range(n)
        ]
        return EventTable(events, **attrs)

    def stochastic(self) -> StochasticRecord | None:
        group = self._f.get("stochastic")
        if not isinstance(group, h5py.Group):
            return None
        return _stochastic_record(group)


def row_group_names(f: h5py.File, top: str) -> list[str]:
    """Paths under ``/<top>`` (sweep, map) of every group of rows (a group with a ``done``
    dataset), at any depth, in display order: by case, then independent, forward, backward,
    others by name."""
    group = f.get(top)
    if not isinstance(group, h5py.Group):
        return []
    names: list[str] = []
    group.visititems(
        lambda name, obj: (
            names.append(name) if isinstance(obj, h5py.Group) and "done" in obj else None
        )
    )
    return sorted(names, key=lambda n: _line_order(n, group[n].attrs.get("case_index", 0)))


_DIRECTIONS = {"independent": 0, "forward": 1, "backward": 2}


def _line_order(name: str, case_index: int = 0) -> tuple:
    parent, _, leaf = name.rpartition("/")
    return (int(case_index), parent, _DIRECTIONS.get(leaf, len(_DIRECTIONS)), leaf)


def _stochastic_record(group: h5py.Group) -> StochasticRecord:
    """Build the record from the datasets present, by their ``source`` paths."""
    values: dict[str, Any] = {a.source: _attr(group, a) for a in STOCHASTIC.attrs}
    primary = values.pop("primary_method")
    parts: dict[str, dict[str, Any]] = {
        k: {} for k in ("monte_carlo", "quadrature", "lle_map", "curve")
    }
    for spec in STOCHASTIC.datasets:
        if spec.source is None or spec.path not in group:
            continue
        owner, _, attr = spec.source.partition(".")
        if owner == "primary":
            owner = primary
        target = parts[owner] if attr else values
        target[attr or owner] = _dataset(group, spec)
    classes = {"monte_carlo": MonteCarloRecord, "quadrature": QuadratureRecord}
    for name, cls in classes.items():
        given = parts[name]
        wanted = {f.name for f in fields(cls)}
        values[name] = cls(**given) if wanted <= set(given) else None
    values["lle_map"] = LLEMapRecord(**parts["lle_map"])
    values["curve"] = CriticalCurveRecord(**parts["curve"])
    return StochasticRecord(**values)


def open_store(path: str | Path) -> StoreReader:
    """Open a store for reading: ``path`` itself, or the ``.partial`` store of its unfinished
    run when only that exists. StoreError (with what to do) when neither can be read."""
    path = Path(path)
    if path.name.endswith(".partial") and path.exists():
        return StoreReader(path, True, path.with_name(path.name.removesuffix(".partial")))
    if path.exists():
        if path.is_dir():
            raise StoreError(f"{path}: is a directory, not a store")
        return StoreReader(path, False, path)
    partial = partial_path(path)
    if partial.exists():
        return StoreReader(partial, True, path)
    raise StoreError(f"{path}: no such store (and no unfinished run {partial.name} beside it)")
