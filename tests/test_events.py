"""Bifurcation events along a sweep line (gearsweep.analysis.events, gearsweep.runner.events):
the candidates between neighbours, the bisection's side test, hysteresis, and a study whose
located events are checked by computing the bracket ends again."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from gearsweep.analysis import events as ev
from gearsweep.analysis.classify import CHAOTIC, PERIODIC, QUASI_PERIODIC
from gearsweep.config import load_study
from gearsweep.models import get_model
from gearsweep.runner.run import run_study
from gearsweep.runner.tasks import compute_point
from gearsweep.store import open_store
from gearsweep.tables import event_table, format_table

NAMES = ["drive_side_contact", "back_side_contact"]


def _att(period=1, chaotic=False, points=(0.0,), rng=((-1.0, 1.0), (0.5, 2.0)), motion=None):
    if motion is None:
        motion = CHAOTIC if chaotic else (PERIODIC if period > 0 else QUASI_PERIODIC)
    return ev.Attractor(
        True, chaotic, period, np.asarray(points, float), np.asarray(rng, float), motion
    )


def test_hausdorff_of_point_sets():
    assert ev.hausdorff(np.array([0.0, 1.0]), np.array([0.0, 1.0, 1.0])) == 0.0
    assert ev.hausdorff(np.array([0.0]), np.array([0.0, 3.0])) == 3.0
    assert ev.hausdorff(np.array([0.0, 1.0]), np.array([0.25])) == 0.75
    assert math.isnan(ev.hausdorff(np.array([]), np.array([1.0])))


def test_period_doubling_in_ascending_order_on_both_directions():
    p1, p2 = _att(1, points=[0.5]), _att(2, points=[0.45, 0.55])
    fwd = ev.candidates([p1, p2], NAMES, True, 0.1, 1.0)
    assert [c.kind for c in fwd] == [ev.PERIOD_DOUBLING] and fwd[0].detail == "P1 → P2"
    # the backward line runs from P2 down to P1: the same doubling, read upwards
    bwd = ev.candidates([p2, p1], NAMES, False, 0.1, 1.0)
    assert bwd[0].detail == "P1 → P2" and (bwd[0].first, bwd[0].second) == (0, 1)
    inv = ev.candidates([p2, p1], NAMES, True, 0.1, 1.0)
    assert inv[0].detail == "P2 → P1 (inverse)"
    # P1 → P3 is no doubling
    assert ev.candidates([p1, _att(3, points=[0.4, 0.5, 0.6])], NAMES, True, 0.5, 1.0) == []


def test_jump_needs_the_threshold_and_regular_neighbours():
    a, b = _att(1, points=[0.0]), _att(1, points=[0.3])
    assert [c.kind for c in ev.candidates([a, b], NAMES, True, 0.2, 1.0)] == [ev.JUMP]
    assert ev.candidates([a, b], NAMES, True, 0.4, 1.0) == []
    chaos = _att(0, chaotic=True, points=np.linspace(-1, 1, 50))
    kinds = [c.kind for c in ev.candidates([a, chaos], NAMES, True, 0.01, 1.0)]
    assert kinds == [ev.CHAOS_ONSET]  # no jump into or out of chaos, the onset instead
    kinds = [c.kind for c in ev.candidates([chaos, a], NAMES, False, 0.01, 1.0)]
    assert kinds == [ev.CHAOS_ONSET]  # backward: ascending order is a → chaos


def test_grazing_of_each_extreme_with_its_surface():
    """The back flank g1 = x + b: its least value goes below zero (the orbit starts crossing
    it, i.e. touches the back flank) between the neighbours."""
    before = _att(1, rng=((-0.2, 0.9), (0.3, 1.5)))
    after = _att(1, rng=((-0.4, 0.9), (-0.1, 1.5)))
    found = ev.candidates([before, after], NAMES, True, 0.1, 1.0)
    assert [(c.kind, c.surface, c.extreme) for c in found] == [(ev.GRAZING, 1, 0)]
    assert found[0].detail == "back_side_contact: starts crossing"
    back = ev.candidates([after, before], NAMES, False, 0.1, 1.0)
    assert back[0].detail == "back_side_contact: starts crossing"  # ascending order again
    # both extremes through zero at once: the orbit moved across, no grazing
    across = _att(1, rng=((-0.2, 0.9), (-2.0, -1.0)))
    assert ev.candidates([before, across], NAMES, True, 10.0, 1.0) == []


def test_same_side_per_kind():
    p1, p2 = _att(1, points=[0.5]), _att(2, points=[0.4, 0.6])
    c = ev.Candidate(ev.PERIOD_DOUBLING, 0, 1, "")
    assert ev.same_side(c, p1, p2, _att(1, points=[0.51]))
    assert not ev.same_side(c, p1, p2, _att(4, points=[0.4, 0.45, 0.55, 0.6]))
    c = ev.Candidate(ev.CHAOS_ONSET, 0, 1, "")
    assert ev.same_side(c, p1, _att(0, True), _att(7))
    assert not ev.same_side(c, p1, _att(0, True), _att(0, True))
    c = ev.Candidate(ev.GRAZING, 0, 1, "", surface=1, extreme=0)
    lo = _att(1, rng=((-1, 1), (0.2, 1)))
    hi = _att(1, rng=((-1, 1), (-0.2, 1)))
    assert ev.same_side(c, lo, hi, _att(1, rng=((-1, 1), (0.01, 1))))
    assert not ev.same_side(c, lo, hi, _att(1, rng=((-1, 1), (-0.01, 1))))
    c = ev.Candidate(ev.JUMP, 0, 1, "")
    a, b = _att(1, points=[0.0]), _att(1, points=[1.0])
    assert ev.same_side(c, a, b, _att(1, points=[0.2]))
    assert not ev.same_side(c, a, b, _att(1, points=[0.8]))


def test_hysteresis_runs_of_different_attractors():
    v = np.linspace(0.0, 1.0, 11)
    low, high = _att(1, points=[0.0]), _att(1, points=[1.0])
    fwd = [low] * 8 + [high] * 3
    bwd = [low] * 4 + [high] * 7
    out = ev.hysteresis(v, fwd, bwd, 0.2, 1.0, "both")
    assert len(out) == 1
    e = out[0]
    assert e.kind == ev.HYSTERESIS
    # grid points 0.4 … 0.7 disagree; the loop reaches half a spacing beyond them
    assert e.lower == pytest.approx(0.35) and e.upper == pytest.approx(0.75)
    assert "4 points" in e.detail
    assert ev.hysteresis(v, fwd, fwd, 0.2, 1.0, "both") == []


# ----------------------------------------------------------------- located events of a study

BEVEL = get_model("straight_bevel_7dof")


def _bevel_study(tmp_path, direction="independent", values=(0.86, 0.98, 7), tol=2e-3):
    doc = {
        "study": "bevel_events",
        "model": {
            "name": "straight_bevel_7dof",
            "params": {"coefficients": "seed_literal", "omega": 0.9},
        },
        "solver": {
            "method": "rk4",
            "steps_per_period": 128,
            "transient_periods": 300,
            "periods": 300,
        },
        "analysis": {
            "poincare": {"observables": ["mesh_displacement"], "max_points": 64},
            "lyapunov": {"exponents": 1},
            "events": {"enabled": True, "tolerance": tol},
        },
        "sweep": {
            "parameter": "omega",
            "values": {"start": values[0], "stop": values[1], "num": values[2]},
            "direction": direction,
        },
    }
    path = tmp_path / "bevel_events.yaml"
    path.write_text(yaml.safe_dump(doc, allow_unicode=True))
    return path


def _attractor_at(study, omega):
    params, solver = study.settings_at({"omega": omega})
    record, _, _ = compute_point(BEVEL, study, params, solver, None)
    return ev.Attractor.of_record(record)


def _touches(att: ev.Attractor, surface: int) -> bool:
    lo, hi = att.switch_range[surface]
    return bool(lo < 0.0 < hi)


def test_events_of_a_study_are_located_stored_and_listed(tmp_path):
    """Seed-literal bevel pair from rest, ω ∈ [0.76, 0.90]: the orbit starts to lose drive-side
    contact (a grazing of g0 = x_n − b near 0.81) and turns chaotic near 0.88. Both are found,
    stored under /events and located: computing the final bracket's ends again gives the two
    sides of each event, and the bracket is within the tolerance."""
    cfg = _bevel_study(tmp_path, values=(0.76, 0.90, 8))
    study = load_study(cfg)
    report = run_study(study, tmp_path / "out.h5", jobs=1, quiet=True)
    assert report.exit_code == 0
    with open_store(report.store) as r:
        table = r.events()
        lines = r.lines()
    assert table is not None and table.parameter == "omega"
    kinds = {e.kind for e in table.events}
    assert ev.GRAZING in kinds and ev.CHAOS_ONSET in kinds, table.events
    names = BEVEL.switch_name_list()
    checked = 0
    for e in table.events:
        assert e.located and 0 < e.upper - e.lower <= 2e-3 + 1e-12, e
        assert lines[0].values[0] <= e.lower < e.upper <= lines[0].values[-1]
        lo, hi = _attractor_at(study, e.lower), _attractor_at(study, e.upper)
        if e.kind == ev.GRAZING:
            i = names.index(e.surface)
            assert _touches(lo, i) != _touches(hi, i), e
            assert ("starts" in e.detail) == _touches(hi, i)
            checked += 1
        elif e.kind == ev.CHAOS_ONSET:
            assert not lo.chaotic and hi.chaotic, e
            checked += 1
    assert checked >= 2
    contact = [e for e in table.events if e.surface == "drive_side_contact"]
    assert contact and 0.79 < contact[0].value < 0.83, contact
    text = format_table(event_table(table))
    assert "grazing" in text and "chaos onset" in text and "drive_side_contact" in text


def test_events_are_drawn_on_the_bifurcation_diagram(tmp_path):
    from gearsweep.plot import bifurcation
    from gearsweep.plot.layers import Sweep

    cfg = _bevel_study(tmp_path, direction="both", values=(0.78, 0.90, 5), tol=5e-3)
    report = run_study(load_study(cfg), tmp_path / "out.h5", jobs=1, quiet=True)
    with open_store(report.store) as r:
        sweep = Sweep.read(r)
        n_events = len([e for e in r.events().events if e.kind in bifurcation.EVENT_MARKS])
    fig = bifurcation.figure(sweep)
    ax = fig.axes[0]
    marks = [
        ln for ln in ax.lines if ln.get_marker() in {m for m, _ in bifurcation.EVENT_MARKS.values()}
    ]
    assert n_events > 0 and len(marks) == n_events
    labels = {t.get_text() for t in fig.legends[0].get_texts()}
    assert labels & {"grazing", "chaos onset"}


def test_no_grazing_between_chaotic_neighbours():
    """A chaotic orbit's extremes wander: their sign changes inside chaos are no grazing (into
    chaos they are: the regular side's extreme is sharp)."""
    a = _att(0, chaotic=True, rng=((-0.2, 0.9), (0.3, 1.5)))
    b = _att(0, chaotic=True, rng=((-0.4, 0.9), (-0.1, 1.5)))
    assert ev.candidates([a, b], NAMES, True, 0.1, 1.0) == []
    regular = _att(1, rng=((-0.2, 0.9), (0.3, 1.5)))
    kinds = [c.kind for c in ev.candidates([regular, b], NAMES, True, 10.0, 1.0)]
    assert kinds == [ev.CHAOS_ONSET, ev.GRAZING]
