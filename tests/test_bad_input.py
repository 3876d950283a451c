"""Bad study files and ``--set`` overrides: one table, checked through the API and the CLI.

For every case, :func:`load_study` raises a :class:`ConfigError` that is one paragraph naming
the file, the key path and the offending value; and ``gearsweep validate`` exits with code 2,
prints no traceback and writes nothing.
"""

from __future__ import annotations

import textwrap
from dataclasses import dataclass
from pathlib import Path

import pytest
from click.testing import CliRunner

from gearsweep.cli import main
from gearsweep.config import ConfigError, load_study, resources

HEAD = "study: bad\nmodel:\n  name: sbg_mesh\n"
STOCHASTIC = "stochastic:\n  mean: [0.9]\n  variance: [0.0]\n"


@dataclass(frozen=True)
class Case:
    """One bad input: the file text, the overrides, the key path and the value as shown.

    ``exact``: the error's ``key_path`` is ``path`` and the message shows it in backticks
    (False for YAML and override syntax errors, which have no key path of their own).
    """

    id: str
    text: str
    path: str
    shown: str
    also: tuple[str, ...] = ()
    overrides: tuple[str, ...] = ()
    exact: bool = True


def case(id: str, text: str, path: str, shown: str, *also: str, **kw) -> Case:
    return Case(id, textwrap.dedent(text), path, shown, also, **kw)


def params(line: str) -> str:
    return HEAD + "  params:\n    " + line + "\n"


def sub(section: str) -> str:
    return HEAD + textwrap.dedent(section)


def sto(line: str) -> str:
    return HEAD + STOCHASTIC + "  " + line + "\n"


SWEEP = "sweep: {parameter: backlash, values: %s}\n"

CASES = [
    # top level, study name, model
    case("missing-study", "model: {name: sbg_mesh}\n", "study", "missing required key"),
    case("missing-model", "study: bad\n", "model", "missing required key", "sbg_mesh"),
    case("study-a-list", "study: [a, b]\nmodel: {name: sbg_mesh}\n", "study", "[a, b]"),
    case("study-dotdot", "study: '..'\nmodel: {name: sbg_mesh}\n", "study", "'..'"),
    case("study-hidden", "study: .hidden\nmodel: {name: sbg_mesh}\n", "study", "'.hidden'"),
    case("study-slash", "study: a/b\nmodel: {name: sbg_mesh}\n", "study", "'a/b'"),
    case("study-too-long", f"study: {'x' * 101}\nmodel: {{name: sbg_mesh}}\n", "study", "'xxx"),
    case("model-a-string", "study: bad\nmodel: sbg_mesh\n", "model", "'sbg_mesh'", "sbg_mesh, "),
    case("model-unknown", "study: bad\nmodel: {name: spur_gear}\n", "model.name", "'spur_gear'"),
    case("model-params-list", HEAD + "  params: [1, 2]\n", "model.params", "[1, 2]"),
    case(
        "unknown-top-level",
        HEAD + "solvr: {periods: 10}\n",
        "solvr",
        "{periods: 10}",
        "Did you mean `solver`?",
        "Valid keys at the top level:",
    ),
    case(
        "unknown-nested",
        sub("solver: {step_per_period: 256}\n"),
        "solver.step_per_period",
        "256",
        "Did you mean `steps_per_period`?",
        "Valid keys under `solver`:",
    ),
    case(
        "unknown-param",
        params("backlsh: 0.5"),
        "model.params.backlsh",
        "0.5",
        "Did you mean `backlash`?",
    ),
    case("duplicate-yaml-key", HEAD + "study: again\n", "'study'", "line 4", exact=False),
    # numbers
    case("param-a-string", params("zeta: high"), "model.params.zeta", "'high'"),
    case("param-nan", params("backlash: .nan"), "model.params.backlash", "nan", "finite"),
    case("param-inf", params("omega: .inf"), "model.params.omega", "inf", "finite"),
    case("param-bool", params("backlash: true"), "model.params.backlash", "true"),
    case("param-huge-int", params("force_mean: " + "9" * 400), "model.params.force_mean", "999"),
    case("omega-zero", params("omega: 0"), "model.params.omega", "0", "must be > 0"),
    case(
        "d3-and-angles",
        HEAD + "  params: {d3: 0.8, spiral_angle_deg: 30}\n",
        "model.params",
        "{d3: 0.8, spiral_angle_deg: 30}",
        "give either `d3`",
    ),
    case(
        "harmonics-one-pair",
        params("stiffness_harmonics: [0.2, 0.0]"),
        "model.params.stiffness_harmonics",
        "[0.2, 0.0]",
        "[[amplitude, phase_rad]]",
    ),
    case(
        "harmonics-strings",
        params("force_harmonics: [[a, 0]]"),
        "model.params.force_harmonics",
        "[[a, 0]]",
    ),
    case(
        "harmonics-triple",
        params("error_harmonics: [[0.1, 0, 1]]"),
        "model.params.error_harmonics",
        "[[0.1, 0, 1]]",
    ),
    case("harmonics-null", params("error_harmonics: null"), "model.params.error_harmonics", "null"),
    # solver
    case("solver-a-number", sub("solver: 5\n"), "solver", "5", "must be a mapping"),
    case("steps-1", sub("solver: {steps_per_period: 1}\n"), "solver.steps_per_period", "1"),
    case("periods-0", sub("solver: {periods: 0}\n"), "solver.periods", "0", ">= 1"),
    case("periods-fraction", sub("solver: {periods: 10.5}\n"), "solver.periods", "10.5"),
    case("periods-1e30", sub("solver: {periods: 1e30}\n"), "solver.periods", "1e+30", "limit"),
    case("periods-string", sub("solver: {periods: many}\n"), "solver.periods", "'many'"),
    case("solver-method", sub("solver: {method: euler}\n"), "solver.method", "'euler'", "rk4"),
    case(
        "initial-state-length",
        sub("solver: {initial_state: [0.1, 0, 0]}\n"),
        "solver.initial_state",
        "[0.1, 0, 0]",
        "exactly 2",
    ),
    case(
        "initial-state-nan",
        sub("solver: {initial_state: [0.1, .nan]}\n"),
        "solver.initial_state[1]",
        "nan",
    ),
    # analysis
    case(
        "exponents-above-dim",
        sub("analysis: {lyapunov: {exponents: 3}}\n"),
        "analysis.lyapunov.exponents",
        "3",
        "from 0 to 2",
    ),
    case(
        "observable-unknown",
        sub("analysis: {poincare: {observables: [mesh_velo]}}\n"),
        "analysis.poincare.observables[0]",
        "'mesh_velo'",
        "Did you mean `mesh_velocity`?",
    ),
    case(
        "observable-twice",
        sub("analysis: {poincare: {observables: [mesh_velocity, mesh_velocity]}}\n"),
        "analysis.poincare.observables[1]",
        "'mesh_velocity'",
        "listed twice",
    ),
    case(
        "max-points-1e9",
        sub("analysis: {poincare: {max_points: 1e9}}\n"),
        "analysis.poincare.max_points",
        "1000000000.0",
    ),
    case(
        "max-points-memory",
        sub(
            "solver: {periods: 1000000}\n"
            "analysis: {poincare: {max_points: 1000000}}\n"
            "sweep: {parameter: backlash, values: {start: 0, stop: 2, num: 500000}, "
            "direction: both}\n"
        ),
        "analysis.poincare.max_points",
        "1000000",
        "of memory",
        "Poincaré samples per point fit",
    ),
    case("rms-not-bool", sub("analysis: {rms: 1}\n"), "analysis.rms", "1", "true or false"),
    # sweep
    case("sweep-values-empty", sub(SWEEP % "[]"), "sweep.values", "[]", "must not be empty"),
    case("sweep-num-0", sub(SWEEP % "{start: 0, stop: 1, num: 0}"), "sweep.values.num", "0"),
    case(
        "sweep-num-1e9",
        sub(SWEEP % "{start: 0, stop: 1, num: 1e9}"),
        "sweep.values.num",
        "1000000000.0",
        "limit",
    ),
    case(
        "sweep-memory",
        sub(
            "solver: {periods: 1000000}\n"
            "analysis: {poincare: {max_points: 1000000}}\n" + SWEEP % "{start: 0, stop: 2, "
            "num: 100000000}"
        ),
        "sweep.values.num",
        "100000000",
        "of memory",
        "points fit",
    ),
    case("sweep-negative", sub(SWEEP % "[0.5, -1]"), "sweep.values[1]", "-1", "backlash"),
    case("sweep-missing-num", sub(SWEEP % "{start: 0, stop: 1}"), "sweep.values.num", "missing"),
    case(
        "sweep-direction",
        sub("sweep: {parameter: backlash, values: [0.5], direction: backwards}\n"),
        "sweep.direction",
        "'backwards'",
        "Did you mean `backward`?",
    ),
    case(
        "sweep-harmonics",
        sub("sweep: {parameter: force_harmonics, values: [0.5]}\n"),
        "sweep.parameter",
        "'force_harmonics'",
        "harmonics list",
    ),
    case(
        "sweep-parameter-unknown",
        sub("sweep: {parameter: backlsh, values: [0.5]}\n"),
        "sweep.parameter",
        "'backlsh'",
        "Did you mean `backlash`?",
    ),
    case(
        "sweep-solver-fraction",
        sub("sweep: {parameter: solver.periods, values: {start: 100, stop: 200, num: 4}}\n"),
        "sweep.values",
        "{start: 100, stop: 200, num: 4}",
        "non-integer",
    ),
    # stochastic
    case(
        "variance-negative",
        HEAD + "stochastic: {mean: [0.9], variance: [0, -0.001]}\n",
        "stochastic.variance[1]",
        "-0.001",
        "variance must be a number >= 0",
    ),
    case(
        "variance-a-string",
        HEAD + "stochastic: {mean: [0.9], variance: lots}\n",
        "stochastic.variance",
        "'lots'",
    ),
    case("samples-0", sto("samples: 0"), "stochastic.samples", "0"),
    case("samples-1e9", sto("samples: 1e9"), "stochastic.samples", "1000000000.0", "limit"),
    case(
        "samples-memory",
        HEAD + "stochastic:\n  mean: {start: 0.5, stop: 1.0, num: 1000}\n"
        "  variance: {start: 0, stop: 0.01, num: 1000}\n  samples: 10000000\n",
        "stochastic.samples",
        "10000000",
        "of memory",
        "samples fit",
    ),
    case("seed-negative", sto("seed: -1"), "stochastic.seed", "-1"),
    case(
        "distribution-unknown",
        sto("distribution: gaussian"),
        "stochastic.distribution",
        "'gaussian'",
        "normal, truncated_normal, uniform",
    ),
    case(
        "stochastic-solver-parameter",
        sto("parameter: solver.periods"),
        "stochastic.parameter",
        "'solver.periods'",
    ),
    case(
        "threshold-removed",
        sto("threshold: 0.0"),
        "stochastic.threshold",
        "0.0",
        "removed",
        "`analysis.classify.lle_zero_tolerance`",
    ),
    case(
        "confidence-1.5",
        sto("critical_variance: {confidence: 1.5}"),
        "stochastic.critical_variance.confidence",
        "1.5",
        "(0, 1)",
    ),
    case(
        "verification-draws-1",
        sto("quadrature: {verification: {draws: 1}}"),
        "stochastic.quadrature.verification.draws",
        "1",
        ">= 2",
    ),
    case(
        "quadrature-range-reversed",
        sto("quadrature: {range: [2.0, 1.0]}"),
        "stochastic.quadrature.range",
        "[2.0, 1.0]",
        "low must be below high",
    ),
    # points, run
    case(
        "point-unknown-key",
        sub("points: [{backlas: 0.9}]\n"),
        "points[0].backlas",
        "0.9",
        "Did you mean `backlash`?",
    ),
    case("points-a-mapping", sub("points: {backlash: 0.9}\n"), "points", "{backlash: 0.9}"),
    case("point-negative", sub("points: [{backlash: -1}]\n"), "points[0].backlash", "-1"),
    case("run-backend", sub("run: {backend: spark}\n"), "run.backend", "'spark'", "loky, dask"),
    case("run-jobs-1e30", sub("run: {jobs: 1e30}\n"), "run.jobs", "1e+30"),
    case(
        "run-start-method",
        sub("run: {start_method: forkserver}\n"),
        "run.start_method",
        "'forkserver'",
        "auto, fork, spawn",
    ),
    # --set
    case(
        "set-bad-key-path",
        HEAD,
        "solver..periods",
        "--set solver..periods=3",
        "not a key path",
        overrides=("solver..periods=3",),
        exact=False,
    ),
    case(
        "set-no-equals",
        HEAD,
        "solver.periods",
        "KEY.PATH=VALUE",
        overrides=("solver.periods",),
        exact=False,
    ),
    case(
        "set-bad-yaml",
        HEAD,
        "solver.periods",
        "[1, 2",
        "not valid YAML",
        overrides=("solver.periods=[1, 2",),
        exact=False,
    ),
    case(
        "set-bad-value",
        HEAD,
        "solver.periods",
        "'abc'",
        "(from --set)",
        overrides=("solver.periods=abc",),
    ),
    case(
        "set-unknown-key",
        HEAD,
        "solver.perods",
        "100",
        "(from --set)",
        "Did you mean `periods`?",
        overrides=("solver.perods=100",),
    ),
    case(
        "set-into-a-scalar",
        HEAD,
        "study",
        "is a string, not a mapping",
        overrides=("study.name=x",),
        exact=False,
    ),
    case(
        "set-missing-entry",
        HEAD,
        "points[5]",
        "does not exist",
        overrides=("points[5].backlash=1",),
        exact=False,
    ),
    case(
        "set-threshold",
        HEAD + STOCHASTIC,
        "stochastic.threshold",
        "0.0",
        "(from --set)",
        overrides=("stochastic.threshold=0.0",),
    ),
]


@pytest.fixture(autouse=True)
def fixed_memory(monkeypatch):
    """The memory cases do not depend on this machine: 64 GiB (each case is far above)."""
    monkeypatch.setattr(resources, "physical_memory", lambda: 64 * 1024**3)


def write_case(tmp_path: Path, c: Case) -> Path:
    path = tmp_path / f"{c.id}.yaml"
    path.write_text(c.text, encoding="utf-8")
    return path


def test_table_is_large_and_distinct():
    assert len(CASES) >= 40
    assert len({c.id for c in CASES}) == len(CASES)
    assert len({(c.text, c.overrides) for c in CASES}) == len(CASES)


@pytest.mark.parametrize("c", CASES, ids=lambda c: c.id)
def test_load_study_refuses(tmp_path, c):
    path = write_case(tmp_path, c)
    with pytest.raises(ConfigError) as info:
        load_study(path, c.overrides)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(f"{path}: ")
    assert message.endswith((".", "?"))
    assert c.shown in message
    for text in c.also:
        assert text in message
    if c.exact:
        assert info.value.key_path == c.path
        assert f"`{c.path}`" in message
    else:
        assert c.path in message
    assert info.value.source == str(path)


@pytest.mark.parametrize("command", ["validate", "run"])
@pytest.mark.parametrize("c", CASES, ids=lambda c: c.id)
def test_command_refuses(tmp_path, monkeypatch, c, command):
    """`gearsweep validate` and `gearsweep run`: exit 2, the file and key in the message,
    no traceback, nothing written (run would write results/<study>.h5 here)."""
    path = write_case(tmp_path, c)
    monkeypatch.chdir(tmp_path)
    before = sorted(p.name for p in tmp_path.rglob("*"))
    args = [command, str(path)]
    for item in c.overrides:
        args += ["--set", item]
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    assert result.stderr.startswith(f"error: {path}: ")
    assert c.shown in result.stderr
    assert result.stdout == ""
    assert sorted(p.name for p in tmp_path.rglob("*")) == before
