"""Several cases in one study (``sweep.cases``), two-parameter maps (``sweep.map``) and the
per-point analyses (spectra, the 0–1 test): config rules, store layout, and the numbers
checked against runs that compute the same points another way."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
from analysis_stores import MODEL

import gearsweep.runner.interrupt as interrupt
from gearsweep.analysis.signals import spectrum_orders
from gearsweep.analysis.spectral import amplitude_spectrum
from gearsweep.config import ConfigError, dump_study, resolve_study
from gearsweep.config.solver import Solver
from gearsweep.runner import run_study
from gearsweep.runner.sweep import SweepDriver
from gearsweep.runner.tasks import history_stride
from gearsweep.store import open_store, partial_path
from gearsweep.tables import store_tables

SOLVER = {"steps_per_period": 64, "transient_periods": 100, "periods": 200}
BASE = {"study": "cm", "model": MODEL, "solver": SOLVER}
#: datasets that legitimately differ between runs (wall times)
TIMINGS = {"compute_s"}


def study(sweep=None, analysis=None, points=None, **top):
    raw = copy.deepcopy(BASE)
    raw.update(top)
    if sweep is not None:
        raw["sweep"] = sweep
    if analysis is not None:
        raw["analysis"] = analysis
    if points is not None:
        raw["points"] = points
    return resolve_study(raw)


def run(s, path, jobs=1, **kw):
    report = run_study(s, path, jobs=jobs, quiet=True, auto_jobs=False, **kw)
    assert report.exit_code == 0
    return report.store


def same_rows(a, b, err=""):
    """Every dataset of two LineData equal (timings aside)."""
    for field in a.__dataclass_fields__:
        if field in TIMINGS or field in ("name", "case", "case_index", "case_overrides"):
            continue
        x, y = getattr(a, field), getattr(b, field)
        if isinstance(x, np.ndarray):
            np.testing.assert_array_equal(x, y, err_msg=f"{err}{field}")
        else:
            assert x == y, f"{err}{field}"


SWEEP = {"parameter": "backlash", "values": [1.2, 1.6, 1.9, 1.95], "direction": "both"}
CASES = [{"name": "ζ = 0.05", "zeta": 0.05}, {"name": "ζ = 0.03", "zeta": 0.03}]


# ------------------------------------------------------------------------------ config


@pytest.mark.parametrize(
    "cases, words",
    [
        ([], "non-empty list"),
        ([{"zeta": 0.05}], "name"),
        ([{"name": "a", "zeta": 0.05}, {"name": "a", "zeta": 0.06}], "twice"),
        ([{"name": "a/b", "zeta": 0.05}], "without `/`"),
        ([{"name": "forward", "zeta": 0.05}], "direction"),
        ([{"name": "a", "backlash": 0.5}], "swept"),
        ([{"name": "a", "zeat": 0.05}], "zeta"),
        ([{"name": "a", "zeta": -1.0}], "sweep.cases[0].zeta"),
    ],
)
def test_bad_cases_name_the_key(cases, words):
    with pytest.raises(ConfigError, match="sweep.cases") as err:
        study({**SWEEP, "cases": cases})
    assert words in str(err.value)


def test_bad_map_names_the_key():
    with pytest.raises(ConfigError, match="sweep.map.parameter"):
        study({**SWEEP, "map": {"parameter": "backlash", "values": [1.0]}})
    with pytest.raises(ConfigError, match="sweep.map.values"):
        study({**SWEEP, "map": {"parameter": "omega", "values": [-1.0]}})
    with pytest.raises(ConfigError, match="swept"):
        study(
            {
                **SWEEP,
                "map": {"parameter": "omega", "values": [1.0]},
                "cases": [{"name": "a", "omega": 1.1}],
            }
        )


def test_cases_and_map_dump_and_read_back():
    s = study({**SWEEP, "cases": CASES, "map": {"parameter": "omega", "values": [0.9, 1.1]}})
    import yaml

    assert resolve_study(yaml.safe_load(dump_study(s))) == s
    assert [c.name for c in s.sweep.cases] == ["ζ = 0.05", "ζ = 0.03"]


def test_history_stride_divides_the_steps_per_period():
    for n, periods in ((256, 2000), (100, 3000), (97, 5000), (64, 10)):
        solver = Solver(steps_per_period=n, periods=periods)
        s = history_stride(solver)
        assert n % s == 0 and periods * n // s <= max(50_000, periods)


# ------------------------------------------------------------------------------ cases


def test_each_case_equals_its_own_study(tmp_path):
    """A case's lines are bitwise the lines of a study with the case's overrides in
    model.params; groups /sweep/<case>/<direction> with their attributes."""
    both = run(study({**SWEEP, "cases": CASES}), tmp_path / "cases.h5")
    with open_store(both) as r:
        names = r.line_names()
        lines = {ln.name: ln for ln in r.lines()}
        tables = store_tables(r.lines(), None)
    assert names == [
        "ζ = 0.05/forward",
        "ζ = 0.05/backward",
        "ζ = 0.03/forward",
        "ζ = 0.03/backward",
    ]
    for case in CASES:
        raw = copy.deepcopy(BASE)
        raw["model"]["params"]["zeta"] = case["zeta"]
        single = run(resolve_study({**raw, "sweep": SWEEP}), tmp_path / f"{case['zeta']}.h5")
        with open_store(single) as r:
            for ln in r.lines():
                got = lines[f"{case['name']}/{ln.name}"]
                assert got.case == case["name"] and got.case_overrides == {"zeta": case["zeta"]}
                same_rows(got, ln, f"{case['name']}/{ln.name}: ")
    (intervals,) = [t for t in tables if t.name == "intervals"]
    assert {row[0] for row in intervals.rows} == {
        f"{c['name']}, {d}" for c in CASES for d in ("forward", "backward")
    }


# ------------------------------------------------------------------------------ maps

MAP_SWEEP = {
    "parameter": "backlash",
    "values": [1.0, 1.5, 1.8, 1.9, 2.0],
    "direction": "forward",
    "map": {"parameter": "omega", "values": [0.9, 1.0, 1.1]},
}


def test_map_rows_are_continuation_lines(tmp_path):
    """Row i of a forward map is bitwise the forward sweep at omega = row value."""
    path = run(study(MAP_SWEEP), tmp_path / "map.h5", jobs=2)
    with open_store(path) as r:
        (m,) = r.maps()
        assert r.lines() == []
    assert m.name == "forward" and m.shape == (3, 5)
    assert m.lyapunov.shape == (3, 5, 1) and m.row_parameter == "omega"
    np.testing.assert_array_equal(m.row_values, [0.9, 1.0, 1.1])
    for i, w in enumerate(m.row_values):
        raw = copy.deepcopy(BASE)
        raw["model"]["params"]["omega"] = float(w)
        sweep = {k: v for k, v in MAP_SWEEP.items() if k != "map"}
        single = run(resolve_study({**raw, "sweep": sweep}), tmp_path / f"w{i}.h5")
        with open_store(single) as r:
            (ln,) = r.lines()
        same_rows(m.row(i), ln, f"row {i}: ")


def test_independent_map_cells_do_not_depend_on_the_workers(tmp_path):
    s = study({**MAP_SWEEP, "direction": "independent"}, run={"batch_size": 2})
    a = run(s, tmp_path / "a.h5", jobs=1)
    b = run(s, tmp_path / "b.h5", jobs=2)
    with open_store(a) as ra, open_store(b) as rb:
        (ma,), (mb,) = ra.maps(), rb.maps()
    for key in ("lyapunov", "motion", "period", "poincare", "final_state", "status"):
        np.testing.assert_array_equal(ma.fields[key], mb.fields[key], err_msg=key)
    assert ma.done.all()
    # a cell at omega = 1 equals the independent sweep of the study's own parameters
    single = run(
        study({k: v for k, v in MAP_SWEEP.items() if k != "map"} | {"direction": "independent"}),
        tmp_path / "one.h5",
    )
    with open_store(single) as r:
        (ln,) = r.lines()
    np.testing.assert_array_equal(ma.lyapunov[1], ln.lyapunov)


def test_interrupted_map_resumes_to_the_same_numbers(tmp_path, monkeypatch):
    s = study(MAP_SWEEP, run={"batch_size": 2})
    full = run(s, tmp_path / "full.h5", jobs=2)
    out = tmp_path / "res.h5"
    seen = [0]
    original = SweepDriver.on_result

    def on_result(self, task, result):
        got = original(self, task, result)
        seen[0] += 1
        if seen[0] >= 3:
            interrupt._handler(2, None)
        return got

    monkeypatch.setattr(SweepDriver, "on_result", on_result)
    first = run_study(s, out, jobs=2, quiet=True, auto_jobs=False)
    monkeypatch.undo()
    assert first.interrupted and partial_path(out).exists()
    with open_store(out) as r:
        (m,) = r.maps()
        assert 0 < int(m.done.sum()) < 15
    run(s, out, jobs=2, resume=True)
    with open_store(full) as ra, open_store(out) as rb:
        (ma,), (mb,) = ra.maps(), rb.maps()
    for key in ("lyapunov", "motion", "poincare", "final_state", "done"):
        np.testing.assert_array_equal(ma.fields[key], mb.fields[key], err_msg=key)


# ------------------------------------------------------------------------------ analyses


def test_spectra_and_zero_one_of_points_and_sweep(tmp_path):
    """The kept point's spectrum is the FFT of its own stored history; the sweep point at the
    same parameters (every step) has the same dominant orders; the 0–1 test separates the
    periodic b = 0.9 from the chaotic b = 1.95 (d3 = 1 study)."""
    s = study(
        {"parameter": "backlash", "values": [0.9, 1.95]},
        {"zero_one": True, "spectrum": {"sweep": True, "periods": 32, "max_harmonic": 3}},
        [{"backlash": 0.9}, {"backlash": 1.95}],
        solver={"steps_per_period": 128, "transient_periods": 300, "periods": 1000},
    )
    path = run(s, tmp_path / "spec.h5")
    with open_store(path) as r:
        (line,) = r.lines()
        points = r.points()
    orders = spectrum_orders(32, 3.0)
    np.testing.assert_allclose(line.frequency, orders)
    for p in points:
        n = p.steps_per_period // history_stride(s.solver_for(p.params))
        x = p.observables[: 32 * n, 0]
        _, amp = amplitude_spectrum(x - x.mean(), n, "hann")
        np.testing.assert_allclose(p.spectrum[0, 1:], amp[1 : orders.size], rtol=1e-12)
        assert p.spectrum[0, 0] == pytest.approx(abs(x.mean()), rel=1e-12)
        assert p.peak_to_peak[0] == pytest.approx(np.ptp(x), rel=1e-12)
    periodic, chaotic = points
    assert periodic.dominant_order[0, 0] == 1.0 and periodic.motion == 1
    np.testing.assert_array_equal(line.dominant_order[0, 0], periodic.dominant_order[0])
    # the same motion sampled every step vs every 4th step (aliasing of harmonics above the
    # kept history's Nyquist order 16 only)
    top = float(np.max(periodic.spectrum[0]))
    np.testing.assert_allclose(line.spectrum[0, 0], periodic.spectrum[0], atol=2e-5 * top)
    assert periodic.zero_one < 0.1 and line.zero_one[0] < 0.1
    assert chaotic.zero_one > 0.9 and line.zero_one[1] > 0.9
    assert line.zero_one_chaotic.tolist() == [False, True]
    assert math.isclose(line.zero_one[1], chaotic.zero_one, rel_tol=1e-12)


def test_spectra_are_off_for_sweeps_by_default(tmp_path):
    path = run(study({"parameter": "backlash", "values": [0.9]}), tmp_path / "off.h5")
    with open_store(path) as r:
        (line,) = r.lines()
    assert line.spectrum.shape == (1, 0, spectrum_orders(64, 4.0).size)
    assert not line.has_spectra and not line.zero_one_test and np.isnan(line.zero_one[0])


def test_step_rule_checks_every_map_row_and_case():
    """A fixed step must be stable at every point: map rows and cases change the model's
    fastest frequency relative to the forcing period."""
    sweep = {"parameter": "backlash", "values": [1.0, 1.5]}
    solver = {**SOLVER, "steps_per_period": 16}
    ok = study(sweep, solver=solver)
    assert ok.solver.steps_per_period == 16
    with pytest.raises(ConfigError, match="at omega = 0.1") as err:
        study({**sweep, "map": {"parameter": "omega", "values": [0.1, 1.0]}}, solver=solver)
    assert "solver.steps_per_period" in str(err.value)
    with pytest.raises(ConfigError, match="in case 'slow'"):
        study({**sweep, "cases": [{"name": "slow", "omega": 0.1}]}, solver=solver)
