"""Property-based mutations of valid studies: a study resolves or is refused, nothing else.

Starting from fully populated valid studies, random keys are deleted, added and renamed,
values are replaced by random YAML-able values of other types (huge, negative, NaN, nested
garbage), random ``--set`` overrides are applied and the file text is damaged. Every outcome
must be a :class:`Study` or a :class:`ConfigError`; never another exception. A study that
resolves must round-trip through :func:`dump_study` exactly.
"""

from __future__ import annotations

import copy
import math
import tempfile
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gearsweep.config import ConfigError, Study, dump_study, load_study, resolve_study, resources

BASE_TEXT = """\
study: fuzz
model:
  name: sbg_mesh
  params: {zeta: 0.05, d3: 1.0, force_harmonics: [[2.0, 0.0]], omega_force: null, backlash: 0.9}
solver: {steps_per_period: 64, transient_periods: 10, periods: 20, initial_state: [1.0, 0.0]}
analysis:
  poincare: {observables: [mesh_displacement, mesh_velocity], max_points: 20}
  lyapunov: {exponents: 2}
  rms: true
  classify: {period_tolerance: 1.0e-6, max_period: 8, lle_zero_tolerance: 0.002}
sweep: {parameter: backlash, values: {start: 0.0, stop: 2.0, num: 5}, direction: both}
stochastic:
  parameter: backlash
  distribution: truncated_normal
  mean: [0.5, 0.9]
  variance: {start: 0.0, stop: 0.001, num: 3}
  samples: 10
  seed: 3
  method: both
  critical_variance: {criterion: any_chaotic, confidence: 0.9, r_tolerance: 1.0e-6,
                      means: [0.4, 0.8]}
  quadrature:
    grid_points: 11
    range: [0.0, 2.5]
    tolerance: 1.0e-6
    refine_tolerance: 1.0e-4
    verification: {draws: 8, rounds: 2, lle_tolerance: 0.005}
points: [{backlash: 0.9}, {backlash: 1.9, omega: 1.5}]
run: {jobs: 2, backend: loky, scheduler: null, batch_size: 4}
"""
BASE = yaml.safe_load(BASE_TEXT)
SOLVER_SWEEP = {**BASE, "sweep": {"parameter": "solver.periods", "values": [10, 20.0]}}

KNOWN_WORDS = [
    "study", "model", "solver", "sweep", "stochastic", "points", "run", "name", "params",
    "backlash", "omega", "d3", "periods", "values", "start", "stop", "num", "threshold",
    "mean", "variance", "observables", "mesh_velocity", "solver.periods", "rk4", "both",
    "quadrature", "verification", "draws", "1e3", "..", ".hidden", "yes", "null", "~",
]  # fmt: skip

NUMBERS = st.one_of(
    st.integers(),
    st.integers(min_value=-(2**80), max_value=2**80),
    st.floats(),
    st.sampled_from(
        [0, 1, -1, 2, 3, 1e9, 1e30, -1e30, 2**63, 10**400, 1e-300, math.nan, math.inf, -0.0]
    ),
)
SCALARS = st.one_of(
    st.none(),
    st.booleans(),
    NUMBERS,
    st.text(max_size=10),
    st.sampled_from(KNOWN_WORDS),
)
VALUES = st.recursive(
    SCALARS,
    lambda children: st.one_of(
        st.lists(children, max_size=4),
        st.dictionaries(st.one_of(st.text(max_size=8), st.sampled_from(KNOWN_WORDS)), children,
                        max_size=4),
    ),
    max_leaves=12,
)  # fmt: skip


@pytest.fixture(autouse=True)
def fixed_memory(monkeypatch):
    monkeypatch.setattr(resources, "physical_memory", lambda: 16 * 1024**3)


def _paths(node: Any, path: tuple = ()) -> list[tuple]:
    """Every key path inside ``node`` (mapping keys and list indices)."""
    found = [path]
    if isinstance(node, dict):
        for k, v in node.items():
            found += _paths(v, path + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            found += _paths(v, path + (i,))
    return found


def _parent(raw: Any, path: tuple) -> Any:
    for seg in path[:-1]:
        raw = raw[seg]
    return raw


def _mutate(data: st.DataObject, raw: dict) -> None:
    """One random mutation of ``raw`` in place."""
    paths = [p for p in _paths(raw) if p]
    path = data.draw(st.sampled_from(paths))
    parent = _parent(raw, path)
    op = data.draw(st.sampled_from(["delete", "replace", "add", "rename"]))
    if op == "delete":
        del parent[path[-1]]
    elif op == "replace":
        parent[path[-1]] = data.draw(VALUES)
    elif op == "add" and isinstance(parent, dict):
        key = data.draw(st.one_of(st.sampled_from(KNOWN_WORDS), st.text(max_size=8)))
        parent[key] = data.draw(VALUES)
    elif op == "rename" and isinstance(parent, dict):
        key = data.draw(st.one_of(st.sampled_from(KNOWN_WORDS), st.text(max_size=8)))
        parent[key] = parent.pop(path[-1])


def _check_outcome(outcome: Study | ConfigError) -> None:
    if isinstance(outcome, ConfigError):
        message = str(outcome)
        assert message and "\n" not in message
        return
    assert isinstance(outcome, Study)
    dumped = dump_study(outcome)
    assert resolve_study(yaml.safe_load(dumped), outcome.source) == outcome


def _resolve(raw: Any) -> Study | ConfigError:
    try:
        return resolve_study(raw, "fuzz.yaml")
    except ConfigError as exc:
        return exc


FUZZ = settings(
    max_examples=150,
    database=None,  # write no example database into the source tree
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)


def test_bases_are_valid():
    for base in (BASE, SOLVER_SWEEP):
        _check_outcome(resolve_study(copy.deepcopy(base)))


@FUZZ
@given(data=st.data(), base=st.sampled_from([BASE, SOLVER_SWEEP]), n=st.integers(1, 3))
def test_mutated_study_resolves_or_is_refused(data, base, n):
    raw = copy.deepcopy(base)
    for _ in range(n):
        _mutate(data, raw)
    _check_outcome(_resolve(raw))


@FUZZ
@given(value=VALUES)
def test_garbage_top_level(value):
    _check_outcome(_resolve(value))


def _override_strategy() -> st.SearchStrategy[str]:
    paths = [
        ".".join(str(s) if isinstance(s, str) else f"[{s}]" for s in p).replace(".[", "[")
        for p in _paths(BASE)
        if p
    ]
    key = st.one_of(st.sampled_from(paths), st.text(max_size=20))
    value = st.one_of(
        VALUES.map(lambda v: yaml.safe_dump(v, default_flow_style=True).strip()),
        st.text(max_size=20),
    )
    return st.one_of(st.builds(lambda k, v: f"{k}={v}", key, value), st.text(max_size=30))


@FUZZ
@given(overrides=st.lists(_override_strategy(), min_size=1, max_size=3))
def test_random_overrides(overrides):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "fuzz.yaml"
        path.write_text(BASE_TEXT, encoding="utf-8")
        try:
            outcome: Study | ConfigError = load_study(path, overrides)
        except ConfigError as exc:
            outcome = exc
        _check_outcome(outcome)


@FUZZ
@given(data=st.data())
def test_damaged_file_text(data):
    text = BASE_TEXT
    for _ in range(data.draw(st.integers(1, 4))):
        i = data.draw(st.integers(0, len(text)))
        j = data.draw(st.integers(i, min(len(text), i + 6)))
        text = text[:i] + data.draw(st.text(max_size=4)) + text[j:]
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "fuzz.yaml"
        path.write_text(text, encoding="utf-8")
        try:
            outcome: Study | ConfigError = load_study(path)
        except ConfigError as exc:
            outcome = exc
        _check_outcome(outcome)
