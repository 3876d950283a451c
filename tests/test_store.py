"""The store package: the layout as data, its documentation, the writer's crash safety, the
journal, the output lock, the schema policy and the typed readers."""

from __future__ import annotations

import dataclasses
import errno
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from gearsweep import records
from gearsweep.store import (
    GroupInit,
    Journal,
    KeptPoint,
    LineData,
    OutputBusy,
    OutputLock,
    StoreError,
    StoreHeader,
    StoreWriteError,
    StoreWriter,
    layout,
    open_store,
    partial_path,
)
from gearsweep.store import docs as store_docs

ROOT_DIR = Path(__file__).resolve().parents[1]


# ------------------------------------------------------------------------------ layout


def _fields(cls) -> set[str]:
    return {f.name for f in dataclasses.fields(cls)}


@pytest.mark.parametrize("spec", layout.GROUPS, ids=lambda s: s.path or "root")
def test_scales_name_their_own_dimension(spec):
    for d in spec.datasets:
        if d.scale:
            assert d.dims == (d.path,), d.path
        for dim in d.dims:  # a dimension that has a scale in the group is named after it
            scales = [s for s in spec.datasets if s.scale and s.dims[0] == dim]
            assert len(scales) <= 1


def test_row_sources_are_record_attributes():
    for spec in layout.SWEEP_LINE.rows:
        assert spec.source in _fields(records.PointRecord), spec.path
    for spec in layout.KEPT_POINT.rows:
        head, _, tail = spec.source.partition(".")
        if tail:
            assert head == "point" and tail in _fields(records.PointRecord), spec.path
        else:
            assert hasattr(records.HistoryRecord, head) or head in _fields(records.HistoryRecord), (
                spec.path
            )


def test_stochastic_sources_cover_the_record():
    """Every dataset and attribute of /stochastic names a field of StochasticRecord (or of
    its nested records), and every field is stored (the reader can rebuild the record)."""
    nested = {
        "monte_carlo": records.MonteCarloRecord,
        "quadrature": records.QuadratureRecord,
        "primary": records.MonteCarloRecord,
        "lle_map": records.LLEMapRecord,
        "curve": records.CriticalCurveRecord,
    }
    seen: dict[str, set[str]] = {k: set() for k in nested} | {"": set()}
    for spec in layout.STOCHASTIC.datasets:
        if spec.source is None:
            continue
        owner, _, attr = spec.source.partition(".")
        if attr:
            assert attr in _fields(nested[owner]), spec.source
            seen[owner].add(attr)
        else:
            assert owner in _fields(records.StochasticRecord), spec.source
            seen[""].add(owner)
    for spec in layout.STOCHASTIC.attrs:
        assert spec.source in _fields(records.StochasticRecord) or spec.source == "primary_method"
        seen[""].add(spec.source)
    mc = seen["monte_carlo"] | seen["primary"]
    assert mc == _fields(records.MonteCarloRecord)
    quad = seen["quadrature"] | (seen["primary"] & _fields(records.QuadratureRecord))
    assert quad == _fields(records.QuadratureRecord)
    assert seen["lle_map"] == _fields(records.LLEMapRecord)
    assert seen["curve"] == _fields(records.CriticalCurveRecord)
    top = _fields(records.StochasticRecord) - {"monte_carlo", "quadrature", "lle_map", "curve"}
    assert top <= seen[""]


def test_reader_records_match_the_layout():
    line = {d.path for d in layout.SWEEP_LINE.datasets} | {a.name for a in layout.SWEEP_LINE.attrs}
    assert _fields(LineData) == line | {"name"}
    point = {d.path for d in layout.KEPT_POINT.datasets} | {a.name for a in layout.KEPT_POINT.attrs}
    assert _fields(KeptPoint) == point | {"index"}
    root = {a.name for a in layout.ROOT.attrs}
    assert _fields(StoreHeader) == root | {"path", "partial", "journal_records"}


def test_store_doc_is_generated_from_the_layout():
    text = (ROOT_DIR / "docs" / "store.md").read_text(encoding="utf-8")
    assert store_docs.generated_part(text) == store_docs.store_reference(), (
        "docs/store.md differs from gearsweep/store/layout.py; regenerate it with "
        "`.venv/bin/python -m gearsweep.store.docs`"
    )


# ------------------------------------------------------------------------------ a store


UNITS = {
    "parameter_unit": "-",
    "observable_units": "-, -",
    "state_units": "-, -",
    "time_unit": "τ",
    "lle_unit": "1/τ",
}
HEADER = {
    "gearsweep_version": "test",
    "schema_version": layout.SCHEMA_VERSION,
    "study": "unit",
    "model": "m",
    "model_title": "a test model",
    "config_yaml": "study: unit\n",
    "created": "now",
    "elapsed_s": 0.0,
    "command": "pytest",
    "versions": {},
    "derived_params": {},
    "model_params": {},
    "physical_params": {},
    "jobs": 1,
    "jobs_used": 1,
    "backend": "loky",
    "start_method": "",
}
N, SAMPLES, K = 6, 5, 1


def _line_group(name: str = "forward") -> GroupInit:
    attrs = {
        "parameter": "backlash",
        "parameter_symbol": "b",
        "parameter_unit": "-",
        "direction": name,
        "observable_symbols": ["λ", "λ'"],
        "observable_units": ["-", "-"],
        "state_units": ["-", "-"],
        "time_unit": "τ",
        "lle_unit": "1/τ",
    }
    static = {
        "values": np.linspace(0.0, 1.0, N),
        "sample": np.arange(SAMPLES),
        "observable": [b"x", b"v"],
        "exponent": [1],
        "state": [b"x", b"v"],
    }
    sizes = {"values": N, "sample": SAMPLES, "observable": 2, "exponent": K, "state": 2}
    return GroupInit(layout.SWEEP_LINE, f"sweep/{name}", sizes, UNITS, attrs, static)


def _record(i: int, status: int = 0) -> records.PointRecord:
    return records.PointRecord(
        status=status,
        status_message="" if status == 0 else "failed é" * 40,
        lyapunov=np.array([-0.01 * i]),
        poincare=np.full((min(i, SAMPLES), 2), float(i)),
        rms=np.array([i, 2.0 * i]),
        final_state=np.array([i, -i], float),
        n_events=i,
        motion=1,
        period=i % 3,
        forcing_period=2 * np.pi,
        steps_per_period=64,
        compute_s=0.5,
    )


def _new_store(tmp_path: Path) -> StoreWriter:
    return StoreWriter.create(tmp_path / "s.h5", HEADER, [_line_group()])


def test_rows_round_trip_and_pending_rows(tmp_path):
    w = _new_store(tmp_path)
    w.write_point("forward", 2, _record(2))
    w.write_point("forward", 4, _record(4, status=3))
    with open_store(tmp_path / "s.h5") as r:  # the final name finds the partial store
        h = r.header()
        assert h.partial and not h.complete and h.study == "unit"
        line = r.line("forward")
    assert list(line.done) == [False, False, True, False, True, False]
    assert list(line.failed) == [False, False, False, False, True, False]
    np.testing.assert_array_equal(line.poincare[2, :2], 2.0)
    assert np.all(np.isnan(line.poincare[2, 2:]))  # padded to max_points
    assert line.status_message[4].startswith("failed é") and len(line.status_message[4]) < 256
    assert np.isnan(line.lle[0]) and line.lle[2] == -0.02 and np.isnan(line.lle[4])
    np.testing.assert_array_equal(w.final_state("sweep/forward", 2), [2.0, -2.0])
    path = w.finish({"jobs_used": 2})
    assert path.exists() and not partial_path(path).exists()
    with open_store(path) as r:
        h = r.header()
        assert h.complete and not h.partial and h.jobs_used == 2
        assert r.line("forward").observable == ["x", "v"]


def test_stochastic_record_round_trips(tmp_path):
    sto = _stochastic_record()
    w = _new_store(tmp_path)
    path = w.finish({}, stochastic=sto)
    with open_store(path) as r:
        back = r.stochastic()
    for name in ("monte_carlo", "quadrature", "lle_map", "curve"):
        a, b = getattr(sto, name), getattr(back, name)
        for f in dataclasses.fields(a):
            np.testing.assert_array_equal(getattr(a, f.name), getattr(b, f.name), err_msg=f.name)
    assert back.primary_method == "monte_carlo" and back.calls_by_phase == {"grid": 3}


def _stochastic_record(quadrature_only: bool = False) -> records.StochasticRecord:
    m, v, n, c = 2, 3, 4, 5
    rng = np.random.default_rng(0)

    def grid(*shape):
        return rng.random(shape)

    stats = {
        "chaotic_index": grid(m, v),
        "chaotic_index_ci": grid(m, v, 2),
        "lle_mean": grid(m, v),
        "lle_mean_ci": grid(m, v, 2),
        "lle_std": grid(m, v),
        "lle_std_ci": grid(m, v, 2),
        "critical_variance": grid(m),
        "critical_variance_ci": grid(m, 2),
    }
    mc = records.MonteCarloRecord(
        **stats,
        n_valid=np.full((m, v), n),
        critical_variance_band=grid(m, 2),
        sample_values=grid(m, v, n),
        sample_lle=grid(m, v, n),
        sample_motion=np.ones((m, v, n), np.int8),
        sample_status=np.zeros((m, v, n), np.int32),
    )
    quad = records.QuadratureRecord(
        **{k: s + 1 for k, s in stats.items()},
        map_chaotic_index=grid(m, v),
        map_lle_mean=grid(m, v),
        map_lle_std=grid(m, v),
        uncovered_mass=grid(m, v),
        invalid_mass=grid(m, v),
        ess=grid(m, v),
        verification_rounds=np.ones(m, np.int32),
        disagreements=np.zeros(m, np.int64),
        verification_values=grid(c),
        verification_lle=grid(c),
        verification_motion=np.ones(c, np.int8),
        verification_period=np.ones(c, np.int32),
        verification_status=np.zeros(c, np.int32),
        verification_mean_index=np.zeros(c, np.int32),
        verification_round=np.ones(c, np.int32),
        verification_disagree=np.zeros(c, np.uint8),
    )
    return records.StochasticRecord(
        parameter="backlash",
        parameter_symbol="b",
        parameter_unit="-",
        lle_unit="1/τ",
        distribution="normal",
        method="quadrature" if quadrature_only else "both",
        criterion="any_chaotic",
        confidence=0.95,
        r_tolerance=1e-6,
        samples=n,
        seed=1,
        map_range=np.array([0.0, 2.0]),
        kernel_calls=3,
        calls_by_phase={"grid": 3},
        mean=np.arange(m, dtype=float),
        variance=np.arange(v, dtype=float),
        lle_map=records.LLEMapRecord(
            grid(c), grid(c), np.ones(c, np.int8), np.ones(c, np.int32), np.zeros(c, np.int32)
        ),
        critical_values=grid(2),
        curve=records.CriticalCurveRecord(
            grid(c), grid(c), grid(c), grid(c, 2), grid(c, 2), grid(c, 2)
        ),
        monte_carlo=None if quadrature_only else mc,
        quadrature=quad,
    )


def test_quadrature_only_record_at_the_spec_paths(tmp_path):
    sto = _stochastic_record(quadrature_only=True)
    sto.curve.variance_monte_carlo = None
    path = _new_store(tmp_path).finish({}, stochastic=sto)
    with open_store(path) as r:
        back = r.stochastic()
    assert back.monte_carlo is None and back.primary_method == "quadrature"
    np.testing.assert_array_equal(back.quadrature.chaotic_index, sto.quadrature.chaotic_index)


def test_xarray_sees_named_dimensions(tmp_path):
    xr = pytest.importorskip("xarray")
    pytest.importorskip("h5netcdf")
    path = _new_store(tmp_path).finish({})
    ds = xr.open_dataset(path, engine="h5netcdf", group="sweep/forward")
    assert ds["poincare"].dims == ("values", "sample", "observable")
    assert ds["lyapunov"].dims == ("values", "exponent")
    np.testing.assert_array_equal(ds["values"].values, np.linspace(0, 1, N))
    ds.close()


def test_full_disk_is_a_clear_error(tmp_path, monkeypatch):
    w = _new_store(tmp_path)

    def full(*args):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "pwrite", full)
    with pytest.raises(StoreWriteError, match="the disk is full"):
        w.write_point("forward", 0, _record(0))
    monkeypatch.undo()
    w.close()
    with open_store(tmp_path / "s.h5") as r:  # the partial store still opens, nothing done
        assert not r.line("forward").done.any() and not r.header().complete


# ------------------------------------------------------------------------------ crash safety

WRITER_SCRIPT = textwrap.dedent("""
    import sys, numpy as np
    sys.path.insert(0, {tests!r})
    from test_store import _new_store, _record
    from pathlib import Path
    w = _new_store(Path(sys.argv[1]))
    print("ready", flush=True)
    i = 0
    while True:
        w.write_point("forward", i % 6, _record(i % 6))
        i += 1
""")


def test_store_survives_sigkill_at_any_moment(tmp_path):
    """A writer killed while it writes rows as fast as it can leaves a store that opens,
    whose done rows are whole."""
    script = tmp_path / "writer.py"
    script.write_text(WRITER_SCRIPT.format(tests=str(Path(__file__).parent)))
    rng = np.random.default_rng(1)
    for k in range(4):
        d = tmp_path / f"k{k}"
        d.mkdir()
        proc = subprocess.Popen([sys.executable, str(script), str(d)], stdout=subprocess.PIPE)
        assert proc.stdout.readline().strip() == b"ready"
        time.sleep(rng.uniform(0.01, 0.3))
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        with open_store(d / "s.h5") as r:
            line = r.line("forward")
        for i in np.flatnonzero(line.done):
            np.testing.assert_array_equal(line.final_state[i], [i, -i])
            np.testing.assert_array_equal(line.rms[i], [i, 2.0 * i])


# ------------------------------------------------------------------------------ journal


def test_journal_keeps_whole_records_and_cuts_a_torn_tail(tmp_path):
    path = tmp_path / "j"
    j = Journal(path)
    for i in range(5):
        j.append(f"task-{i}", {"values": np.arange(i)})
    j.close()
    size = path.stat().st_size
    with open(path, "r+b") as fh:
        fh.truncate(size - 7)  # a record torn by a kill
    j2 = Journal(path)
    assert j2.load() == 4 and "task-3" in j2 and "task-4" not in j2
    np.testing.assert_array_equal(j2.get("task-3")["values"], np.arange(3))
    j2.append("task-4", 4)
    j2.close()
    j3 = Journal(path)
    assert j3.load() == 5 and j3.get("task-4") == 4


def test_journal_stops_at_a_corrupt_record(tmp_path):
    path = tmp_path / "j"
    j = Journal(path)
    j.append("a", 1)
    j.append("b", 2)
    j.close()
    data = bytearray(path.read_bytes())
    data[-3] ^= 0xFF  # flip a byte of the last payload
    path.write_bytes(bytes(data))
    j2 = Journal(path)
    assert j2.load() == 1 and "b" not in j2


# ------------------------------------------------------------------------------ lock


def test_lock_refuses_a_second_holder_and_dies_with_its_process(tmp_path):
    store = tmp_path / "s.h5"
    with OutputLock(store):
        with pytest.raises(OutputBusy, match="another run"):
            OutputLock(store).acquire()
    OutputLock(store).acquire()  # free again
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            textwrap.dedent(f"""
            import time
            from gearsweep.store import OutputLock
            OutputLock({str(tmp_path / "k.h5")!r}).acquire()
            print('held', flush=True)
            time.sleep(60)
        """),
        ],
        stdout=subprocess.PIPE,
    )
    assert holder.stdout.readline().strip() == b"held"
    with pytest.raises(OutputBusy):
        OutputLock(tmp_path / "k.h5").acquire()
    holder.kill()
    holder.wait()
    OutputLock(tmp_path / "k.h5").acquire()  # SIGKILL released it


# ------------------------------------------------------------------------------ schema


@pytest.mark.parametrize(
    "version, needs", [(1, f"reads schema {layout.SCHEMA_VERSION} only"), (99, "newer gearsweep")]
)
def test_other_schema_versions_are_refused_with_what_to_do(tmp_path, version, needs):
    path = _new_store(tmp_path).finish({})
    import h5py  # the test may: only gearsweep's own modules keep h5py to the store package

    with h5py.File(path, "r+") as f:
        f.attrs["schema_version"] = version
    with pytest.raises(StoreError, match=needs) as info:
        open_store(path)
    assert f"schema {version}" in str(info.value)


def test_missing_and_foreign_files(tmp_path):
    with pytest.raises(StoreError, match="no such store"):
        open_store(tmp_path / "none.h5")
    (tmp_path / "text.h5").write_text("not hdf5")
    with pytest.raises(StoreError, match="not a readable HDF5 store"):
        open_store(tmp_path / "text.h5")
