"""The only writer of HDF5 stores, built so that no interruption can break a store.

Life of a store ``results/<study>.h5``
--------------------------------------
1. **Create.** Every group and dataset of the layout is created at its final size, filled
   (NaN, 0), in ``<store>.partial.tmp``, which is closed and then renamed to
   ``<store>.partial``: the partial store either does not exist or is a complete HDF5 file.
2. **Run.** Results are written *in place*: the HDF5 metadata never changes again. Each row
   is written with ``os.pwrite`` at the byte offset of its dataset's contiguous storage
   (read once from the file), the row's ``done`` flag last. A process killed at any moment
   leaves a file that opens, whose ``done`` flags mark exactly the rows that are whole; a
   ``--resume`` recomputes the rest. Results of the stochastic part go to an append-only
   :class:`~gearsweep.store.journal.Journal` beside the store.
3. **Finish.** The partial file is copied to ``<store>.finishing``; the copy gets the
   stochastic group and the final root attributes through h5py, is flushed to disk and
   renamed to ``<store>``; then the partial file and its journal are removed. A kill during
   this step leaves the partial store and journal as they were.

Disk space for the rows is allocated (and written) at creation, so a full disk shows up
there, before any computing, or at the final copy; either gives :class:`StoreWriteError` and
never a store that looks complete.
"""

from __future__ import annotations

import datetime as _dt
import errno
import json
import os
import platform
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from gearsweep.store.journal import Journal
from gearsweep.store.layout import (
    CONDITIONS,
    EVENTS,
    KEPT_POINT,
    MAP,
    ROOT,
    RUN,
    STOCHASTIC,
    SWEEP_LINE,
    AttrSpec,
    DatasetSpec,
    GroupSpec,
)
from gearsweep.store.paths import finishing_path, journal_path, partial_path, tmp_path
from gearsweep.store.read import StoreError, code_tables, row_group_names


class StoreWriteError(StoreError):
    """The store cannot be written (full disk, unwritable folder, I/O error)."""


def _io_error(action: str, path: Path, exc: OSError) -> StoreWriteError:
    why = "the disk is full" if exc.errno == errno.ENOSPC else (exc.strerror or str(exc))
    return StoreWriteError(f"{path}: cannot {action}: {why}")


@dataclass
class GroupInit:
    """One group to create: its spec, path, dimension sizes, unit placeholders, attributes
    and the contents of its static datasets (coordinates)."""

    spec: GroupSpec
    path: str
    sizes: dict[str, int]
    units: dict[str, str] = field(default_factory=dict)
    attrs: dict[str, Any] = field(default_factory=dict)
    static: dict[str, Any] = field(default_factory=dict)


# ------------------------------------------------------------------------------ h5py helpers


def _set_attr(obj: h5py.HLObject, spec: AttrSpec, value: Any) -> None:
    if spec.kind == "json":
        obj.attrs[spec.name] = json.dumps(value)
    elif spec.kind == "floats":
        obj.attrs[spec.name] = np.asarray(value, dtype=float)
    elif spec.kind == "bool":
        obj.attrs[spec.name] = bool(value)
    elif spec.kind == "int":
        obj.attrs[spec.name] = int(value)
    elif spec.kind == "float":
        obj.attrs[spec.name] = float(value)
    else:
        obj.attrs[spec.name] = str(value)


def _create_dataset(group: h5py.Group, spec: DatasetSpec, data: np.ndarray, units: dict) -> None:
    ds = group.create_dataset(spec.path, data=data)
    ds.attrs["units"] = spec.units.format_map(_Units(units))
    ds.attrs["description"] = spec.description
    if spec.codes is not None:
        ds.attrs[f"{spec.codes}_codes"] = code_tables()[spec.codes]


def _attach_scales(group: h5py.Group, spec: GroupSpec, present: set[str]) -> None:
    """Make the scale datasets HDF5 dimension scales and attach them to every axis of that
    name, so that xarray (h5netcdf) shows named dimensions and coordinates."""
    scales = {d.dims[0]: d.path for d in spec.datasets if d.scale and d.path in present}
    for name, path in scales.items():
        group[path].make_scale(name)
    for d in spec.datasets:
        if d.path not in present or d.scale:
            continue
        for axis, dim in enumerate(d.dims):
            if dim in scales:
                group[d.path].dims[axis].attach_scale(group[scales[dim]])


class _Units(dict):
    """Unit placeholders; one not given (an analysis not computed) reads '-'."""

    def __missing__(self, key: str) -> str:
        return "-"


def _create_group(f: h5py.File, init: GroupInit) -> None:
    """Create one group; a dimension missing from ``init.sizes`` has length 0 (the analysis
    it belongs to was not computed, e.g. no spectra)."""
    group = f.require_group(init.path) if init.path else f
    for spec in init.spec.attrs:
        if spec.name in init.attrs:
            _set_attr(group, spec, init.attrs[spec.name])
    for spec in init.spec.datasets:
        shape = tuple(init.sizes.get(d, 0) for d in spec.dims)
        if spec.role == "static":
            source = init.static.get(spec.path, spec.value)
            if source is None or 0 in shape:
                data = np.empty(shape, dtype=spec.dtype)
            else:
                data = np.asarray(source, dtype=spec.dtype).reshape(shape)
        else:
            data = np.full(shape, spec.fill, dtype=spec.dtype)
        _create_dataset(group, spec, data, init.units)
    _attach_scales(group, init.spec, {d.path for d in init.spec.datasets})


# ------------------------------------------------------------------------------ row writing


@dataclass(frozen=True)
class _Slot:
    """Where one dataset's data lives in the file."""

    offset: int
    row_nbytes: int
    dtype: np.dtype
    row_shape: tuple[int, ...]
    fill: Any


def _fit(value: Any, shape: tuple[int, ...], dtype: np.dtype, fill: Any) -> bytes:
    """``value`` as the bytes of one row of ``shape``: strings encoded and cut, ragged leading
    axes (fewer Poincaré samples than rows) padded with ``fill``."""
    if dtype.kind == "S":
        raw = (value or "").encode("utf-8")[: dtype.itemsize]
        return np.asarray(raw.decode("utf-8", "ignore").encode("utf-8"), dtype=dtype).tobytes()
    arr = np.asarray(value, dtype=dtype)
    if arr.shape != shape:
        out = np.full(shape, fill, dtype=dtype)
        if arr.ndim == len(shape) and arr.ndim > 0:
            n = min(arr.shape[0], shape[0])
            out[:n] = arr[:n].reshape((n, *shape[1:]))
        else:
            out[...] = arr.reshape(shape)
        arr = out
    return np.ascontiguousarray(arr).tobytes()


def _get(record: Any, source: str) -> Any:
    for part in source.split("."):
        record = getattr(record, part)
    return record


class StoreWriter:
    """Writes one study's store; see the module docstring for the protocol.

    Use :meth:`create` for a new run and :meth:`reopen` to resume; then :meth:`write_point`,
    :meth:`write_history`, :attr:`journal` for stochastic tasks, and :meth:`finish` (or
    :meth:`close` when interrupted).
    """

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self.partial = partial_path(self.path)
        self.journal = Journal(journal_path(self.path))
        self._fd = os.open(self.partial, os.O_RDWR)
        self._slots: dict[str, dict[str, _Slot]] = {}
        with h5py.File(self.partial, "r") as f:
            self.config_yaml = str(f.attrs["config_yaml"])
            #: every group of rows: "sweep/forward", "sweep/<case>/backward", "map/forward"…
            self.row_groups = _row_groups(f)
            self.n_points = len(f.get("points", {}))
            for path, spec in self.row_groups.items():
                self._map_slots(f, path, spec)
            for key in f.get("points", {}):
                self._map_slots(f, f"points/{key}", KEPT_POINT)
            self._map_slots(f, "run", RUN)
            self._elapsed0 = float(f["run/elapsed_s"][()])
            self.resumes = int(f["run/resumes"][()])
        self._mark = time.perf_counter()

    def _map_slots(self, f: h5py.File, path: str, spec: GroupSpec) -> None:
        slots = {}
        for d in spec.datasets:
            if d.role == "static":
                continue
            ds = f[f"{path}/{d.path}"]
            offset = ds.id.get_offset()
            row_shape = ds.shape[spec.row_axes :]
            nbytes = int(np.prod(row_shape, dtype=np.int64)) * ds.dtype.itemsize
            slots[d.path] = _Slot(
                -1 if offset is None else int(offset), nbytes, ds.dtype, row_shape, d.fill
            )
        self._slots[path] = slots

    # -- creating and reopening ------------------------------------------------------------

    @classmethod
    def create(
        cls, path: str | Path, header: dict[str, Any], groups: list[GroupInit]
    ) -> StoreWriter:
        """Create ``<path>.partial`` with every group of ``groups`` (and the root attributes
        ``header``), atomically; returns a writer on it."""
        path = Path(path)
        tmp = tmp_path(path)
        root = GroupInit(ROOT, "", {}, attrs={**header, "complete": False, "resumes": 0})
        run = GroupInit(RUN, "run", {})
        try:
            with h5py.File(tmp, "w", track_order=True) as f:
                for init in (root, run, *groups):
                    _create_group(f, init)
            _fsync(tmp)
            os.replace(tmp, partial_path(path))
        except OSError as exc:
            tmp.unlink(missing_ok=True)
            raise _io_error("create the store", tmp, exc) from None
        return cls(path)

    @classmethod
    def reopen(cls, path: str | Path, config_yaml: str) -> StoreWriter:
        """A writer on an existing ``<path>.partial`` written for the same study file."""
        writer = cls(Path(path))
        if writer.config_yaml != config_yaml:
            writer.close()
            raise StoreError(
                f"{writer.partial}: this interrupted run was written for a different study "
                "file (or other --set values); rerun with --overwrite to start again"
            )
        writer.resumes += 1
        writer._write("run", None, {"resumes": writer.resumes})
        writer.journal.load()
        return writer

    # -- rows ------------------------------------------------------------------------------

    def _write(self, group: str, index: int | None, values: dict[str, Any]) -> None:
        slots = self._slots[group]
        try:
            for name, value in values.items():
                slot = slots[name]
                if slot.offset < 0:  # a dataset without elements (e.g. no exponents)
                    continue
                data = _fit(value, slot.row_shape, slot.dtype, slot.fill)
                where = slot.offset + (0 if index is None else index * slot.row_nbytes)
                os.pwrite(self._fd, data, where)
        except OSError as exc:
            raise _io_error("write the store", self.partial, exc) from None

    def _write_record(self, group: str, spec: GroupSpec, index: int | None, record: Any) -> None:
        self._write(group, index, {d.path: _get(record, d.source) for d in spec.rows})
        self._write(group, index, {"done": 1})

    def write_point(self, line: str, index: int, record: Any) -> None:
        """Row ``index`` of ``/sweep/<line>`` from a :class:`~gearsweep.records.PointRecord`."""
        self.write_row(f"sweep/{line}", index, record)

    def write_row(self, group: str, index: int, record: Any) -> None:
        """Row ``index`` (flat, row-major over the row axes: ``row · n_values + column`` in a
        map) of the row group ``group`` (``sweep/<line>``, ``map/<line>``) from a
        :class:`~gearsweep.records.PointRecord`."""
        self._write_record(group, self.row_groups[group], index, record)

    def write_history(self, record: Any) -> None:
        """``/points/<i>`` from a :class:`~gearsweep.records.HistoryRecord`."""
        self._write_record(f"points/{record.index}", KEPT_POINT, None, record)

    def _read(self, group: str, name: str, index: int | None = None) -> np.ndarray:
        slot = self._slots[group][name]
        rows = 1 if index is not None else None
        if index is None:
            with h5py.File(self.partial, "r") as f:
                return f[f"{group}/{name}"][()]
        raw = os.pread(self._fd, slot.row_nbytes * rows, slot.offset + index * slot.row_nbytes)
        return np.frombuffer(raw, dtype=slot.dtype).reshape(slot.row_shape).copy()

    def column(self, group: str, name: str) -> np.ndarray:
        """All rows of dataset ``name`` of the row group ``group`` as written so far."""
        return self._read(group, name)

    def row(self, group: str, name: str, index: int) -> np.ndarray:
        """Row ``index`` (flat) of dataset ``name`` of the row group ``group`` as written."""
        return self._read(group, name, index)

    def done(self, group: str) -> np.ndarray:
        """(n_rows,) bool, flat: rows of the row group ``group`` already written."""
        return self._read(group, "done").astype(bool).ravel()

    def history_done(self, index: int) -> bool:
        return bool(self._read(f"points/{index}", "done"))

    def final_state(self, group: str, index: int) -> np.ndarray:
        return self.row(group, "final_state", index)

    def checkpoint_elapsed(self) -> None:
        """Add the wall time since the last checkpoint to the run's total (kept in
        ``/run/elapsed_s`` until the end, so that resumed runs add up)."""
        now = time.perf_counter()
        self._elapsed0 += now - self._mark
        self._mark = now
        self._write("run", None, {"elapsed_s": self._elapsed0})

    # -- the end ---------------------------------------------------------------------------

    def finish(self, attrs: dict[str, Any], stochastic: Any = None, events: Any = None) -> Path:
        """Write the final attributes and the stochastic group into a copy of the partial
        store and move the copy into place (see the module docstring). Returns the path."""
        finishing = finishing_path(self.path)
        self.checkpoint_elapsed()
        try:
            shutil.copyfile(self.partial, finishing)
            with h5py.File(finishing, "r+") as f:
                f.attrs["complete"] = True
                f.attrs["elapsed_s"] = self._elapsed0
                f.attrs["resumes"] = self.resumes
                for spec in ROOT.attrs:
                    if spec.name in attrs:
                        _set_attr(f, spec, attrs[spec.name])
                if stochastic is not None:
                    write_stochastic(f, stochastic)
                if events is not None:
                    write_events(f, events)
            _fsync(finishing)
            os.replace(finishing, self.path)
        except OSError as exc:
            finishing.unlink(missing_ok=True)
            raise _io_error("write the finished store", finishing, exc) from None
        self.close()
        self.partial.unlink(missing_ok=True)
        self.journal.remove()
        return self.path

    def close(self) -> None:
        """Leave the partial store as it is (an interrupted run)."""
        self.journal.close()
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1


def _row_groups(f: h5py.File) -> dict[str, GroupSpec]:
    """{path: spec} of every group of rows under /sweep (sweep lines) and /map (maps)."""
    return {
        f"{top}/{name}": spec
        for top, spec in (("sweep", SWEEP_LINE), ("map", MAP))
        for name in row_group_names(f, top)
    }


def write_stochastic(f: h5py.File, record: Any) -> None:
    """``/stochastic`` from a :class:`~gearsweep.records.StochasticRecord`, by the layout."""
    if "stochastic" in f:
        del f["stochastic"]
    group = f.create_group("stochastic")
    units = {"parameter_unit": record.parameter_unit, "lle_unit": record.lle_unit}
    for spec in STOCHASTIC.attrs:
        _set_attr(group, spec, _get(record, spec.source))
    present = set()
    for spec in STOCHASTIC.datasets:
        if spec.when is not None and not CONDITIONS[spec.when](record):
            continue
        value = spec.value if spec.source is None else _get(record, spec.source)
        _create_dataset(group, spec, np.asarray(value, dtype=spec.dtype), units)
        present.add(spec.path)
    _attach_scales(group, STOCHASTIC, present)


def write_events(f: h5py.File, record: Any) -> None:
    """``/events`` from an :class:`~gearsweep.analysis.events.EventTable` with the attributes
    ``parameter``, ``parameter_unit``, ``tolerance``, ``jump_fraction`` set on it."""
    if "events" in f:
        del f["events"]
    group = f.create_group("events")
    for spec in EVENTS.attrs:
        _set_attr(group, spec, getattr(record, spec.name))
    units = {"parameter_unit": record.parameter_unit}
    for spec in EVENTS.datasets:
        column = [getattr(e, spec.source) for e in record.events]
        if spec.dtype.startswith("S"):
            data = np.array(
                [str(v).encode("utf-8")[: int(spec.dtype[1:])] for v in column], dtype=spec.dtype
            )
        else:
            data = np.asarray(column, dtype=spec.dtype)
        _create_dataset(group, spec, data, units)


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def library_versions() -> dict[str, str]:
    """Versions of Python and the numerical libraries, recorded in every store."""
    import numba
    import scipy

    return {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "numba": numba.__version__,
        "h5py": h5py.__version__,
    }


def utc_now() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
