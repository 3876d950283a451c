"""Result stores: the layout (defined once, as data), the only writer, and typed readers.

This package is the only part of gearsweep that imports h5py. Writing: :class:`StoreWriter`
(see :mod:`gearsweep.store.writer` for why no interruption can break a store) with
:class:`OutputLock` around a run. Reading: :func:`open_store` returns a :class:`StoreReader`
whose methods give :class:`StoreHeader`, :class:`LineData`, :class:`KeptPoint` and
:class:`~gearsweep.records.StochasticRecord`. The layout is in :mod:`gearsweep.store.layout`
and documented in ``docs/store.md`` (generated from it).
"""

from gearsweep.store.journal import Journal
from gearsweep.store.layout import SCHEMA_VERSION
from gearsweep.store.lock import OutputBusy, OutputLock
from gearsweep.store.paths import finishing_path, journal_path, lock_path, partial_path, tmp_path
from gearsweep.store.read import (
    KeptPoint,
    LineData,
    StoreError,
    StoreHeader,
    StoreReader,
    open_store,
)
from gearsweep.store.writer import (
    GroupInit,
    StoreWriteError,
    StoreWriter,
    library_versions,
    utc_now,
)

__all__ = [
    "SCHEMA_VERSION",
    "GroupInit",
    "Journal",
    "KeptPoint",
    "LineData",
    "OutputBusy",
    "OutputLock",
    "StoreError",
    "StoreHeader",
    "StoreReader",
    "StoreWriteError",
    "StoreWriter",
    "finishing_path",
    "journal_path",
    "library_versions",
    "lock_path",
    "open_store",
    "partial_path",
    "tmp_path",
    "utc_now",
]
