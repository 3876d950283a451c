"""Study-file loading, validation, defaults, overrides and dumping (gearsweep.config)."""

from __future__ import annotations

import copy
import dataclasses
import pickle
import textwrap
from pathlib import Path

import numpy as np
import pytest
import yaml

from gearsweep.config import (
    Analysis,
    Classify,
    ConfigError,
    CriticalVariance,
    Grid,
    Lyapunov,
    Params,
    Poincare,
    Quadrature,
    Run,
    Solver,
    Study,
    Sweep,
    Verification,
    dump_study,
    load_study,
    resolve_study,
    resources,
    study_file_reference,
)
from gearsweep.config import docs as config_docs
from gearsweep.config.analysis import Spectrum

MINIMAL = """\
study: tiny
model:
  name: sbg_mesh
"""

# The example block of SPEC.md, "Study file (YAML)", verbatim.
SPEC_EXAMPLE = """\
study: sbg_backlash                  # names the output store results/sbg_backlash.h5
model:
  name: sbg_mesh                     # seed 000, reduced dimensionless mesh equation
  params:
    zeta: 0.05                       # ζh, mesh damping ratio
    d3: 1.0                          # cos αn cos βm; or give pressure_angle_deg + spiral_angle_deg instead
    stiffness_harmonics: [[0.2, 0.0]]    # κh(τ) = 1 + Σ a_r cos(r ωh τ + φ_r): [a_r, φ_r] per harmonic r
    force_mean: 0.5                  # fm
    force_harmonics: [[2.092, 0.0]]  # fv(τ) = Σ A_r cos(r ωF τ + φ_r)
    error_harmonics: []              # static transmission error e(τ) = Σ E_r cos(r ωh τ + φ_r); fe = −e''
    omega: 1.0                       # ωh, mesh frequency ratio
    omega_force: null                # ωF; null means equal to ωh
    backlash: 0.9                    # b, half backlash, dimensionless
solver:
  method: rk4                        # fixed step with located backlash crossings; other methods as they exist
  steps_per_period: 256
  transient_periods: 500
  periods: 2000                      # periods analysed after the transient
  initial_state: null                # null: the model's default
analysis:
  poincare: {observables: [mesh_displacement], max_points: 200}
  lyapunov: {exponents: 1}           # 1 = largest only; n = leading n of the spectrum
  rms: true
sweep:
  parameter: backlash                # any model parameter, or solver.*
  values: {start: 0.0, stop: 2.0, num: 401}   # or an explicit list
  direction: independent             # independent | forward | backward | both
stochastic:                          # optional; seed 000 §3
  parameter: backlash
  distribution: normal               # normal | truncated_normal | uniform
  mean: [0.3, 0.6, 0.9]              # or {start, stop, num}
  variance: [0.0, 0.000144, 0.000361, 0.000625, 0.001024, 0.001764]
  samples: 300
  seed: 20261215
  method: monte_carlo                # monte_carlo | quadrature
  critical_variance: {criterion: any_chaotic, confidence: 0.95}
points:                              # optional; single parameter sets kept with full time histories
  - {backlash: 0.9}
  - {backlash: 1.9}
run:
  jobs: 2
  backend: loky
"""  # noqa: E501 (verbatim from SPEC.md)


def write(tmp_path: Path, text: str, name: str = "study.yaml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


def minimal_with(extra: str) -> str:
    """The minimal study plus more top-level YAML (dedented)."""
    return MINIMAL + textwrap.dedent(extra)


def error_of(tmp_path: Path, text: str, overrides: tuple[str, ...] = ()) -> str:
    """The ConfigError message for a study file; checks that it is one paragraph naming it."""
    path = write(tmp_path, text)
    with pytest.raises(ConfigError) as info:
        load_study(path, overrides)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(f"{path}: ")
    return message


# --------------------------------------------------------------------------------------------
# Valid studies

TOP_KEYS = [
    "study",
    "model",
    "solver",
    "analysis",
    "sweep",
    "stochastic",
    "points",
    "run",
    "comparison",
]

# Every key given, none at its default: the dump must carry all of them back.
FULL = """\
study: full-1.0
model:
  name: sbg_mesh
  params:
    zeta: 0.07
    pressure_angle_deg: 20
    spiral_angle_deg: 35
    stiffness_harmonics: [[0.2, 0.0], [0.05, 1.5]]
    force_mean: 0.4
    force_harmonics: [[2.0, 0.1]]
    error_harmonics: [[0.01, 0.0]]
    omega: 1.1
    omega_force: 2.2
    backlash: 1.0
solver:
  method: rk4
  steps_per_period: 128
  transient_periods: 10
  periods: 20
  initial_state: [1.5, -0.25]
  locate_switching: false
  max_switches_per_step: 16
analysis:
  poincare: {observables: [mesh_velocity, mesh_displacement], max_points: 50}
  lyapunov: {exponents: 2}
  rms: false
  classify: {period_tolerance: 1.0e-5, max_period: 16, lle_zero_tolerance: 0.01}
sweep:
  parameter: solver.periods
  values: {start: 100, stop: 400, num: 4}
  direction: both
stochastic:
  parameter: force_mean
  distribution: uniform
  mean: {start: 0.2, stop: 0.6, num: 3}
  variance: [0.0, 1e-4]
  samples: 20
  seed: 7
  method: both
  critical_variance:
    criterion: any_chaotic
    confidence: 0.9
    r_tolerance: 1.0e-3
    means: [0.3, 0.5]
  quadrature:
    grid_points: 51
    range: [0.0, 1.0]
    tolerance: 1.0e-5
    refine_tolerance: 1.0e-3
    verification: {draws: 12, rounds: 3, lle_tolerance: 0.01}
points:
  - {backlash: 0.5}
  - {}
run:
  jobs: 3
  backend: dask
  scheduler: 'yes'
  batch_size: 10
"""


def test_minimal_study_gets_every_default(tmp_path):
    study = load_study(write(tmp_path, MINIMAL))
    assert isinstance(study, Study)
    assert [f.name for f in dataclasses.fields(Study) if f.compare] == TOP_KEYS
    assert study.study == "tiny"
    params = study.model.params
    assert study.model.name == "sbg_mesh"
    assert params["backlash"] == 0.9
    assert params["zeta"] == 0.05
    assert params["d3"] is None
    assert params["stiffness_harmonics"] == ((0.2, 0.0),)
    assert params.as_dict()["stiffness_harmonics"] == [[0.2, 0.0]]
    assert study.solver == Solver(
        method="rk4",
        steps_per_period="auto",
        auto_min_steps=64,
        auto_steps_per_fastest_period=50,
        transient_periods=500,
        periods=2000,
        initial_state=None,
        locate_switching=True,
        max_switches_per_step=64,
    )
    assert study.analysis.poincare == Poincare(observables=("mesh_displacement",), max_points=200)
    assert study.analysis.lyapunov == Lyapunov(exponents=1)
    assert study.analysis.lyapunov.method == "variational"
    assert study.analysis.rms is True
    assert study.analysis.classify == Classify(
        period_tolerance=1e-6, max_period=32, lle_zero_tolerance=0.002
    )
    assert study.sweep is None and study.stochastic is None and study.points is None
    assert study.run == Run(jobs=None, backend="loky", scheduler=None, batch_size=None)


def test_python_defaults_are_the_resolved_defaults(tmp_path):
    study = load_study(write(tmp_path, MINIMAL))
    assert study.solver == Solver()
    assert study.run == Run()
    assert study.analysis == Analysis(
        poincare=Poincare(observables=("mesh_displacement",)),
        spectrum=Spectrum(observables=("mesh_displacement",)),
    )
    sto = load_study(write(tmp_path, minimal_with("stochastic: {mean: [0.9], variance: [0]}\n")))
    assert sto.stochastic.critical_variance == CriticalVariance()
    assert sto.stochastic.quadrature == Quadrature()
    assert sto.stochastic.quadrature.verification == Verification(
        draws=48, rounds=2, lle_tolerance=0.005
    )


def test_study_is_frozen_hashable_picklable(tmp_path):
    study = load_study(write(tmp_path, FULL))
    with pytest.raises(dataclasses.FrozenInstanceError):
        study.solver.periods = 3
    with pytest.raises(AttributeError):
        study.model.params.backlash = 3
    assert hash(study) == hash(resolve_study(yaml.safe_load(dump_study(study))))
    assert pickle.loads(pickle.dumps(study)) == study
    assert study.source == str(tmp_path / "study.yaml")
    assert dataclasses.replace(study, source="elsewhere") == study


def test_null_sections_mean_defaults(tmp_path):
    study = load_study(
        write(
            tmp_path,
            minimal_with("""\
        solver:
        analysis:
          poincare:
          classify:
        run:
        """),
        )
    )
    assert study.solver.periods == 2000
    assert study.analysis.poincare.max_points == 200
    assert study.analysis.classify.max_period == 32
    assert study.run.backend == "loky"


def test_spec_example_resolves(tmp_path):
    study = load_study(write(tmp_path, SPEC_EXAMPLE))
    assert study.study == "sbg_backlash"
    assert study.model.params["d3"] == 1.0
    assert study.sweep == Sweep(
        parameter="backlash", values=Grid(start=0.0, stop=2.0, num=401), direction="independent"
    )
    values = study.sweep.values.values()
    assert values.dtype == np.float64 and values.shape == (401,)
    assert values[0] == 0.0 and values[-1] == 2.0
    assert len(study.sweep.values) == 401
    sto = study.stochastic
    assert sto.seed == 20261215 and sto.samples == 300
    assert not hasattr(sto, "threshold")
    np.testing.assert_array_equal(
        sto.variance.values(), [0.0, 0.000144, 0.000361, 0.000625, 0.001024, 0.001764]
    )
    assert sto.critical_variance == CriticalVariance(
        criterion="any_chaotic", confidence=0.95, r_tolerance=1e-6, means=None
    )
    assert sto.quadrature == Quadrature(
        grid_points=201, range=None, tolerance=1e-6, refine_tolerance=1e-4
    )
    assert study.points == (Params(backlash=0.9), Params(backlash=1.9))
    assert study.run.jobs == 2


def test_full_study_keeps_every_value(tmp_path):
    study = load_study(write(tmp_path, FULL))
    assert study.study == "full-1.0"
    assert study.model.params["pressure_angle_deg"] == 20.0
    assert study.model.params["error_harmonics"] == ((0.01, 0.0),)
    assert study.solver.initial_state == (1.5, -0.25)
    assert study.analysis.poincare.observables == ("mesh_velocity", "mesh_displacement")
    assert study.sweep.values == Grid(start=100, stop=400, num=4)
    assert study.sweep.lines == ("forward", "backward")
    assert study.stochastic.quadrature.range == (0.0, 1.0)
    assert study.stochastic.quadrature.verification == Verification(
        draws=12, rounds=3, lle_tolerance=0.01
    )
    assert study.stochastic.critical_variance.means == Grid.of([0.3, 0.5])
    assert study.points == (Params(backlash=0.5), Params())
    assert study.run.scheduler == "yes"


def test_ints_for_floats_are_stored_as_floats(tmp_path):
    study = load_study(write(tmp_path, MINIMAL + "  params: {backlash: 1, omega: 2}\n"))
    assert study.model.params["backlash"] == 1.0
    assert isinstance(study.model.params["backlash"], float)
    assert isinstance(study.model.params["omega"], float)


def test_integral_float_accepted_for_int(tmp_path):
    study = load_study(write(tmp_path, minimal_with("solver: {steps_per_period: 512.0}\n")))
    assert study.solver.steps_per_period == 512
    assert isinstance(study.solver.steps_per_period, int)


def test_exponent_without_dot_is_a_float(tmp_path):
    # YAML 1.1 (PyYAML's default) would read 1e-8 as the string "1e-8"
    study = load_study(
        write(tmp_path, minimal_with("analysis: {classify: {period_tolerance: 1e-8}}\n"))
    )
    assert study.analysis.classify.period_tolerance == 1e-8


@pytest.mark.parametrize("text", [MINIMAL, SPEC_EXAMPLE, FULL])
def test_dump_round_trips(tmp_path, text):
    study = load_study(write(tmp_path, text))
    dumped = dump_study(study)
    assert resolve_study(yaml.safe_load(dumped), study.source) == study
    assert dump_study(resolve_study(yaml.safe_load(dumped))) == dumped
    top_keys = [line.split(":")[0] for line in dumped.splitlines() if line[:1].isalpha()]
    assert top_keys == TOP_KEYS


def test_dump_keeps_schema_order_of_a_shuffled_dict(tmp_path):
    study = load_study(write(tmp_path, SPEC_EXAMPLE))
    raw = yaml.safe_load(dump_study(study))
    shuffled = dict(reversed(list(raw.items())))
    shuffled["solver"] = dict(reversed(list(raw["solver"].items())))
    shuffled["stochastic"] = dict(reversed(list(raw["stochastic"].items())))
    assert dump_study(resolve_study(shuffled)) == dump_study(study)


def test_dump_writes_lists_of_numbers_in_flow_style(tmp_path):
    dumped = dump_study(load_study(write(tmp_path, FULL)))
    assert "stiffness_harmonics: [[0.2, 0.0], [0.05, 1.5]]" in dumped
    assert "initial_state: [1.5, -0.25]" in dumped
    assert "variance: [0.0, 0.0001]" in dumped
    assert "source" not in dumped


def test_resolve_study_does_not_modify_its_input():
    raw = {"study": "x", "model": {"name": "sbg_mesh", "params": {"backlash": 1}}, "solver": None}
    before = copy.deepcopy(raw)
    resolve_study(raw)
    assert raw == before


def test_resolve_study_uses_source_in_messages():
    with pytest.raises(ConfigError, match=r"^mem\.yaml: `study`"):
        resolve_study({"study": 3, "model": {"name": "sbg_mesh"}}, source="mem.yaml")


def test_grid_values_list_and_linspace():
    np.testing.assert_array_equal(Grid.of([0.3, 0.1, 2]).values(), [0.3, 0.1, 2.0])
    assert Grid.of([1, 2]).values().dtype == np.float64
    np.testing.assert_allclose(Grid.linspace(1.0, 0.0, 5).values(), [1.0, 0.75, 0.5, 0.25, 0.0])
    np.testing.assert_array_equal(Grid.linspace(2.0, 3.0, 1).values(), [2.0])
    assert len(Grid.linspace(0.0, 1.0, 7)) == 7 and len(Grid.of([4, 5])) == 2
    assert Grid.of([0.3, 0.1]).to_yaml() == [0.3, 0.1]
    assert Grid.linspace(0.0, 1.0, 3).to_yaml() == {"start": 0.0, "stop": 1.0, "num": 3}
    with pytest.raises(ValueError):
        Grid(start=0.0, stop=1.0)
    with pytest.raises(ValueError):
        Grid.of([])


def test_params_mapping():
    p = Params({"backlash": 0.9, "force_harmonics": [[2.0, 0.0]]})
    assert p == {"backlash": 0.9, "force_harmonics": ((2.0, 0.0),)}
    assert p.as_dict() == {"backlash": 0.9, "force_harmonics": [[2.0, 0.0]]}
    assert p.as_dict() is not p.as_dict()
    assert p.replace(backlash=1.0)["backlash"] == 1.0 and p["backlash"] == 0.9
    assert hash(p) == hash(Params(force_harmonics=((2.0, 0.0),), backlash=0.9))
    assert pickle.loads(pickle.dumps(p)) == p
    assert list(p) == ["backlash", "force_harmonics"]


def test_point_settings(tmp_path):
    study = load_study(write(tmp_path, SPEC_EXAMPLE))
    params, solver = study.point_settings(None, None)
    assert params == study.model.params.as_dict() and solver is study.solver
    params, solver = study.point_settings("backlash", 1.25)
    assert params["backlash"] == 1.25 and solver == study.solver
    assert study.model.params["backlash"] == 0.9
    params, solver = study.point_settings("solver.periods", 64.0)
    assert solver.periods == 64 and isinstance(solver.periods, int)
    assert params == study.model.params.as_dict()
    assert study.with_points_overrides(study.points[1])["backlash"] == 1.9


def test_solver_sweep_keeps_integers(tmp_path):
    study = load_study(
        write(
            tmp_path,
            minimal_with("""\
        sweep: {parameter: solver.steps_per_period, values: [64, 128.0, 256]}
        """),
        )
    )
    assert study.sweep.values.explicit == (64, 128, 256)
    assert all(isinstance(v, int) for v in study.sweep.values.explicit)


def test_estimate_bytes(tmp_path):
    study = load_study(write(tmp_path, SPEC_EXAMPLE))
    terms = resources.estimate_bytes(study)
    # 401 points x (200 samples x 1 observable + 1 exponent + 1 rms + 2 state + 8 scalars)
    assert terms["sweep"] == 401 * (200 + 1 + 1 + 2 + 8) * 8
    assert terms["monte_carlo"] == 3 * 6 * 300 * 3 * 8
    assert terms["points"] == 2 * 50_000 * 3 * 8
    assert terms["quadrature"] == 0  # method: monte_carlo
    assert all(isinstance(v, int) and v >= 0 for v in terms.values())


def test_memory_estimate_names_the_dominant_key(tmp_path, monkeypatch):
    monkeypatch.setattr(resources, "physical_memory", lambda: 2 * 1024**3)
    message = error_of(
        tmp_path,
        minimal_with("sweep: {parameter: backlash, values: {start: 0, stop: 2, num: 2000000}}\n"),
    )
    assert "`sweep.values.num` = 2000000:" in message
    assert "this machine has 2.0 GiB of memory" in message
    fits = int(message.split("so at most ")[1].split()[0])
    assert 0 < fits < 2_000_000
    text = minimal_with(
        f"sweep: {{parameter: backlash, values: {{start: 0, stop: 2, num: {fits}}}}}\n"
    )
    load_study(write(tmp_path, text))
    message = error_of(
        tmp_path,
        minimal_with("stochastic: {mean: [0.9], variance: [0.0], samples: 10000000}\n"),
        ("stochastic.mean={start: 0.5, stop: 1, num: 20}",),
    )
    assert "`stochastic.samples` = 10000000:" in message and "Monte Carlo draws" in message


def test_memory_check_skipped_when_memory_unknown(tmp_path, monkeypatch):
    monkeypatch.setattr(resources, "physical_memory", lambda: None)
    text = minimal_with(
        "sweep: {parameter: backlash, values: {start: 0, stop: 2, num: 100000000}}\n"
    )
    assert len(load_study(write(tmp_path, text)).sweep.values) == 100_000_000


# --------------------------------------------------------------------------------------------
# The generated reference


def test_study_file_doc_is_up_to_date():
    text = config_docs.STUDY_FILE_DOC.read_text(encoding="utf-8")
    assert config_docs.generated_part(text) == study_file_reference(), (
        "docs/study-file.md is out of date with the study-file declarations; regenerate it "
        "with `.venv/bin/python -m gearsweep.config.docs`"
    )


def test_reference_lists_every_section_and_key():
    reference = study_file_reference()
    for title in (
        "### Top level",
        "### `model`",
        "### `solver`",
        "### `analysis.poincare`",
        "### `analysis.classify`",
        "### `sweep`",
        "### `stochastic.critical_variance`",
        "### `stochastic.quadrature.verification`",
        "### `run`",
        "### `model.params` of `sbg_mesh`",
    ):
        assert title + "\n" in reference
    assert (
        "| `steps_per_period` | `auto` | `auto`, or an integer >= 8, at most 1000000 |" in reference
    )
    assert "threshold" not in reference


# --------------------------------------------------------------------------------------------
# Bad files


def test_missing_file(tmp_path):
    path = tmp_path / "nope.yaml"
    with pytest.raises(ConfigError) as info:
        load_study(path)
    assert str(info.value) == f"{path}: file not found."


def test_directory_instead_of_file(tmp_path):
    with pytest.raises(ConfigError, match="is a directory"):
        load_study(tmp_path)


def test_yaml_syntax_error_gives_line_and_column(tmp_path):
    message = error_of(tmp_path, "study: x\nmodel:\n  name: sbg_mesh\n solver: 1\n")
    assert "YAML syntax error at line 4, column 2" in message


def test_duplicate_key_is_an_error(tmp_path):
    message = error_of(tmp_path, "study: x\nmodel: {name: sbg_mesh}\nstudy: y\n")
    assert "duplicate key 'study'" in message
    assert "line 3" in message and "first given at line 1" in message


def test_top_level_list(tmp_path):
    message = error_of(tmp_path, "- study: x\n- model: sbg_mesh\n")
    assert "top level must be a mapping" in message
    assert "got a list" in message


def test_empty_file(tmp_path):
    assert "the file is empty" in error_of(tmp_path, "# nothing\n")


def test_missing_study_key(tmp_path):
    message = error_of(tmp_path, "model: {name: sbg_mesh}\n")
    assert "missing required key `study`" in message


def test_bad_study_name(tmp_path):
    message = error_of(tmp_path, "study: a/b\nmodel: {name: sbg_mesh}\n")
    assert "`study` = 'a/b'" in message and "letters, digits" in message


def test_unknown_top_level_key_suggests(tmp_path):
    message = error_of(tmp_path, minimal_with("solvr: {periods: 10}\n"))
    assert "unknown key `solvr`" in message
    assert "Did you mean `solver`?" in message
    assert "Valid keys at the top level: study, model, solver," in message


def test_unknown_nested_key_suggests(tmp_path):
    message = error_of(tmp_path, minimal_with("solver: {step_per_period: 256}\n"))
    assert message == (
        f"{tmp_path / 'study.yaml'}: unknown key `solver.step_per_period` (value 256). "
        "Did you mean `steps_per_period`? Valid keys under `solver`: method, steps_per_period, "
        "auto_min_steps, auto_steps_per_fastest_period, transient_periods, periods, "
        "initial_state, locate_switching, max_switches_per_step, ensemble."
    )


def test_unknown_model_lists_registered(tmp_path):
    message = error_of(tmp_path, "study: x\nmodel: {name: spur_gear}\n")
    assert "`model.name` = 'spur_gear'" in message
    assert "unknown model" in message and "sbg_mesh" in message


def test_missing_model_name(tmp_path):
    message = error_of(tmp_path, "study: x\nmodel: {params: {backlash: 1.0}}\n")
    assert "missing required key `model.name`" in message and "sbg_mesh" in message


def test_unknown_model_param_suggests(tmp_path):
    message = error_of(tmp_path, MINIMAL + "  params: {backlsh: 0.5}\n")
    assert "unknown key `model.params.backlsh` (value 0.5)" in message
    assert "Did you mean `backlash`?" in message
    assert "Valid keys under `model.params`: zeta, d3," in message


@pytest.mark.parametrize(
    ("extra", "path", "shown", "reason"),
    [
        ("  params: {zeta: high}\n", "model.params.zeta", "'high'", "must be a number"),
        ("  params: {backlash: true}\n", "model.params.backlash", "true", "must be a number"),
        ("solver: {periods: true}\n", "solver.periods", "true", "got a boolean"),
        ("solver: {periods: 10.5}\n", "solver.periods", "10.5", "not a fraction"),
        ("solver: {locate_switching: 1}\n", "solver.locate_switching", "1", "true or false"),
        ("solver: {method: euler}\n", "solver.method", "'euler'", "must be one of rk4"),
        ("run: {jobs: 0}\n", "run.jobs", "0", "an integer >= 1"),
        ("run: {backend: spark}\n", "run.backend", "'spark'", "loky, dask"),
        ("analysis: {rms: 'yes please'}\n", "analysis.rms", "'yes please'", "true or false"),
        (
            "analysis: {lyapunov: {exponents: 3}}\n",
            "analysis.lyapunov.exponents",
            "3",
            "from 0 to 2",
        ),
        (
            "analysis: {classify: {period_tolerance: 0}}\n",
            "analysis.classify.period_tolerance",
            "0",
            "> 0",
        ),
    ],
)
def test_wrong_type_or_range(tmp_path, extra, path, shown, reason):
    text = MINIMAL + extra if extra.startswith(" ") else minimal_with(extra)
    message = error_of(tmp_path, text)
    assert f"`{path}` = {shown}:" in message
    assert reason in message


def test_negative_backlash_in_model_params(tmp_path):
    message = error_of(tmp_path, MINIMAL + "  params: {backlash: -0.5}\n")
    assert message.endswith("`model.params.backlash` = -0.5: backlash must be >= 0.")


def test_harmonics_given_as_a_single_pair(tmp_path):
    message = error_of(tmp_path, MINIMAL + "  params: {stiffness_harmonics: [0.2, 0.0]}\n")
    assert "`model.params.stiffness_harmonics` = [0.2, 0.0]" in message
    assert "[[amplitude, phase_rad]]" in message


@pytest.mark.parametrize(
    ("values", "path", "shown"),
    [
        ("[0.0, 0.5, 1.0, -1.0]", "sweep.values[3]", "-1.0"),
        ("{start: -0.5, stop: 2.0, num: 11}", "sweep.values.start", "-0.5"),
        ("{start: 0.0, stop: -2, num: 11}", "sweep.values.stop", "-2"),
    ],
)
def test_negative_backlash_in_sweep_values(tmp_path, values, path, shown):
    text = minimal_with(f"sweep: {{parameter: backlash, values: {values}}}\n")
    message = error_of(tmp_path, text)
    assert message.endswith(f"`{path}` = {shown}: backlash must be >= 0.")


def test_sweep_value_fails_cross_check(tmp_path):
    text = MINIMAL + textwrap.dedent("""\
          params: {pressure_angle_deg: 20, spiral_angle_deg: 35}
        sweep: {parameter: d3, values: [0.5, 0.9]}
        """)
    message = error_of(tmp_path, text)
    assert "`sweep.values[0]` = 0.5" in message and "give either `d3`" in message


@pytest.mark.parametrize("key", ["steps_per_period", "periods"])
def test_zero_solver_counts(tmp_path, key):
    minimum = {"steps_per_period": 8, "periods": 1}[key]
    message = error_of(tmp_path, minimal_with(f"solver: {{{key}: 0}}\n"))
    assert message.endswith(f"`solver.{key}` = 0: must be an integer >= {minimum}.")


def test_bad_direction_suggests(tmp_path):
    message = error_of(
        tmp_path,
        minimal_with("sweep: {parameter: backlash, values: [0.5], direction: backwards}\n"),
    )
    assert "`sweep.direction` = 'backwards'" in message
    assert "independent, forward, backward, both" in message
    assert "Did you mean `backward`?" in message


def test_unknown_sweep_parameter_suggests(tmp_path):
    message = error_of(tmp_path, minimal_with("sweep: {parameter: backlsh, values: [0.5]}\n"))
    assert "`sweep.parameter` = 'backlsh'" in message
    assert "Did you mean `backlash`?" in message
    assert "solver.steps_per_period" in message


def test_harmonics_cannot_be_swept(tmp_path):
    message = error_of(
        tmp_path, minimal_with("sweep: {parameter: force_harmonics, values: [0.5]}\n")
    )
    assert "`sweep.parameter` = 'force_harmonics'" in message and "harmonics list" in message


def test_sweep_needs_values(tmp_path):
    message = error_of(tmp_path, minimal_with("sweep: {parameter: backlash}\n"))
    assert "missing required key `sweep.values`" in message


def test_solver_sweep_rejects_non_integer_grid(tmp_path):
    message = error_of(
        tmp_path,
        minimal_with(
            "sweep: {parameter: solver.periods, values: {start: 100, stop: 200, num: 4}}\n"
        ),
    )
    assert "`sweep.values` = {start: 100, stop: 200, num: 4}" in message
    assert "non-integer values (e.g. 133.333)" in message


def test_solver_sweep_value_range(tmp_path):
    message = error_of(
        tmp_path, minimal_with("sweep: {parameter: solver.steps_per_period, values: [64, 4]}\n")
    )
    assert message.endswith(
        "`sweep.values[1]` = 4: solver.steps_per_period must be an integer >= 8."
    )


def test_bad_distribution(tmp_path):
    message = error_of(
        tmp_path,
        minimal_with("stochastic: {distribution: gaussian, mean: [0.9], variance: [0.0]}\n"),
    )
    assert "`stochastic.distribution` = 'gaussian'" in message
    assert "normal, truncated_normal, uniform" in message


def test_negative_variance(tmp_path):
    message = error_of(
        tmp_path, minimal_with("stochastic: {mean: [0.9], variance: [0.0, 0.001, -0.001]}\n")
    )
    assert message.endswith("`stochastic.variance[2]` = -0.001: variance must be a number >= 0.")


def test_negative_variance_grid_start(tmp_path):
    message = error_of(
        tmp_path,
        minimal_with("stochastic: {mean: [0.9], variance: {start: -1.0e-3, stop: 0.01, num: 5}}\n"),
    )
    assert "`stochastic.variance.start` = -0.001" in message


def test_stochastic_needs_mean(tmp_path):
    message = error_of(tmp_path, minimal_with("stochastic: {variance: [0.0]}\n"))
    assert "missing required key `stochastic.mean`" in message


def test_stochastic_confidence_open_interval(tmp_path):
    message = error_of(
        tmp_path,
        minimal_with(
            "stochastic: {mean: [0.9], variance: [0.0], critical_variance: {confidence: 1.0}}\n"
        ),
    )
    assert "`stochastic.critical_variance.confidence` = 1.0: must be a number in (0, 1)" in message


def test_initial_state_wrong_length(tmp_path):
    message = error_of(tmp_path, minimal_with("solver: {initial_state: [0.1, 0.0, 0.0]}\n"))
    assert "`solver.initial_state` = [0.1, 0.0, 0.0]" in message
    assert "exactly 2 finite numbers (lambda, lambda_dot), got 3" in message


def test_d3_with_angles_fails_cross_check(tmp_path):
    message = error_of(
        tmp_path, MINIMAL + "  params: {d3: 0.8, pressure_angle_deg: 20, spiral_angle_deg: 35}\n"
    )
    assert "`model.params` = {d3: 0.8, pressure_angle_deg: 20, spiral_angle_deg: 35}" in message
    assert "give either `d3` or both" in message


def test_unknown_observable(tmp_path):
    message = error_of(
        tmp_path,
        minimal_with("analysis: {poincare: {observables: [mesh_displacement, mesh_velo]}}\n"),
    )
    assert "`analysis.poincare.observables[1]` = 'mesh_velo'" in message
    assert "Did you mean `mesh_velocity`?" in message


def test_duplicate_observable(tmp_path):
    message = error_of(
        tmp_path,
        minimal_with("analysis: {poincare: {observables: [mesh_velocity, mesh_velocity]}}\n"),
    )
    assert "`analysis.poincare.observables[1]` = 'mesh_velocity': is listed twice" in message


def test_point_with_negative_backlash(tmp_path):
    message = error_of(tmp_path, minimal_with("points: [{backlash: 0.9}, {backlash: -1}]\n"))
    assert message.endswith("`points[1].backlash` = -1: backlash must be >= 0.")


def test_point_with_unknown_parameter(tmp_path):
    message = error_of(tmp_path, minimal_with("points: [{backlas: 0.9}]\n"))
    assert "unknown key `points[0].backlas`" in message and "Did you mean `backlash`?" in message


# --------------------------------------------------------------------------------------------
# --set overrides


def test_override_changes_values(tmp_path):
    path = write(tmp_path, SPEC_EXAMPLE)
    study = load_study(
        path,
        [
            "solver.periods=100",
            "model.params.backlash=1.2",
            "sweep.values.num=11",
            "stochastic=null",
            "points[1].backlash=1.5",
        ],
    )
    assert study.solver.periods == 100
    assert study.model.params["backlash"] == 1.2
    assert study.sweep.values == Grid.linspace(0.0, 2.0, 11)
    assert study.stochastic is None
    assert study.points[1] == {"backlash": 1.5}


def test_override_creates_missing_sections(tmp_path):
    study = load_study(
        write(tmp_path, MINIMAL),
        ["solver.periods=10", "sweep.parameter=backlash", "sweep.values=[0.1, 0.2]"],
    )
    assert study.solver.periods == 10
    assert study.sweep.values.explicit == (0.1, 0.2)


def test_later_override_wins(tmp_path):
    study = load_study(write(tmp_path, MINIMAL), ["solver.periods=10", "solver.periods=20"])
    assert study.solver.periods == 20


def test_override_without_equals(tmp_path):
    message = error_of(tmp_path, MINIMAL, ("solver.periods",))
    assert "bad override `--set solver.periods`" in message and "KEY.PATH=VALUE" in message


def test_override_bad_key_path(tmp_path):
    message = error_of(tmp_path, MINIMAL, ("solver..periods=3",))
    assert "`solver..periods` is not a key path" in message


def test_override_into_a_scalar(tmp_path):
    message = error_of(tmp_path, MINIMAL, ("study.name=x",))
    assert "`study` is a string, not a mapping" in message


def test_override_unknown_key_says_from_set(tmp_path):
    message = error_of(tmp_path, MINIMAL, ("solver.perods=100",))
    assert "unknown key `solver.perods` (from --set) (value 100)" in message
    assert "Did you mean `periods`?" in message


def test_override_bad_value_says_from_set(tmp_path):
    message = error_of(tmp_path, MINIMAL, ("solver.periods=0",))
    assert "`solver.periods` (from --set) = 0: must be an integer >= 1" in message


def test_file_error_not_blamed_on_set(tmp_path):
    message = error_of(tmp_path, minimal_with("solver: {periods: 0}\n"), ("solver.method=rk4",))
    assert "(from --set)" not in message and "`solver.periods` = 0" in message


def test_override_of_removed_threshold_says_from_set(tmp_path):
    text = minimal_with("stochastic: {mean: [0.9], variance: [0.0]}\n")
    message = error_of(tmp_path, text, ("stochastic.threshold=0.0",))
    assert "`stochastic.threshold` (from --set) = 0.0: this key was removed" in message


# --------------------------------------------------------------------------------------------
# New rules


def test_threshold_is_refused_with_the_one_definition_of_chaos(tmp_path):
    message = error_of(
        tmp_path, minimal_with("stochastic: {mean: [0.9], variance: [0.0], threshold: 0.0}\n")
    )
    assert "`stochastic.threshold` = 0.0: this key was removed" in message
    assert "`analysis.classify.lle_zero_tolerance`" in message
    assert "no period is found and its LLE exceeds it" in message


@pytest.mark.parametrize("name", ["..", ".", ".hidden", "a b", "x" * 101, "", "ä"])
def test_study_name_must_be_a_plain_file_name(tmp_path, name):
    message = error_of(tmp_path, f"study: {name!r}\nmodel: {{name: sbg_mesh}}\n")
    assert "`study` = " in message and "plain file name" in message


@pytest.mark.parametrize("name", ["a", "x" * 100, "run-2.v1", "_x", "-x", "1e3"])
def test_study_name_accepted(tmp_path, name):
    study = load_study(write(tmp_path, f"study: {name!r}\nmodel: {{name: sbg_mesh}}\n"))
    assert study.study == name
    assert resolve_study(yaml.safe_load(dump_study(study))) == study


@pytest.mark.parametrize(
    ("extra", "path", "limit"),
    [
        ("solver: {steps_per_period: 1000001}\n", "solver.steps_per_period", 1_000_000),
        ("solver: {transient_periods: 1e30}\n", "solver.transient_periods", 1_000_000_000),
        ("solver: {periods: 1000000001}\n", "solver.periods", 1_000_000_000),
        ("solver: {max_switches_per_step: 100001}\n", "solver.max_switches_per_step", 100_000),
        ("analysis: {poincare: {max_points: 1000001}}\n", "analysis.poincare.max_points", 10**6),
        ("analysis: {classify: {max_period: 10001}}\n", "analysis.classify.max_period", 10_000),
        (
            "stochastic: {mean: [0.9], variance: [0.0], samples: 10000001}\n",
            "stochastic.samples",
            10_000_000,
        ),
        (
            "stochastic: {mean: [0.9], variance: [0.0], quadrature: {grid_points: 1000001}}\n",
            "stochastic.quadrature.grid_points",
            1_000_000,
        ),
        (
            "sweep: {parameter: backlash, values: {start: 0, stop: 1, num: 100000001}}\n",
            "sweep.values.num",
            100_000_000,
        ),
        ("run: {jobs: 4097}\n", "run.jobs", 4096),
        ("run: {batch_size: 1000001}\n", "run.batch_size", 1_000_000),
        (
            "stochastic: {mean: [0.9], variance: [0.0], seed: 9223372036854775808}\n",
            "stochastic.seed",
            2**63 - 1,
        ),
    ],
)
def test_upper_limits(tmp_path, extra, path, limit):
    message = error_of(tmp_path, minimal_with(extra))
    assert f"`{path}` = " in message
    assert f"to {limit} (the upper limit gearsweep accepts for this key)" in message


def test_limits_are_inclusive(tmp_path):
    text = minimal_with("solver: {steps_per_period: 1000000, periods: 1}\nrun: {jobs: 4096}\n")
    study = load_study(write(tmp_path, text))
    assert study.solver.steps_per_period == 1_000_000 and study.run.jobs == 4096


@pytest.mark.parametrize(
    ("extra", "path", "shown"),
    [
        (
            "stochastic: {mean: [0.9], variance: [0.0], quadrature: {verification: {draws: 1}}}",
            "stochastic.quadrature.verification.draws",
            "1",
        ),
        (
            "stochastic: {mean: [0.9], variance: [0.0], quadrature: {verification: {rounds: 11}}}",
            "stochastic.quadrature.verification.rounds",
            "11",
        ),
        (
            "stochastic: {mean: [0.9], variance: [0.0], "
            "quadrature: {verification: {lle_tolerance: 0}}}",
            "stochastic.quadrature.verification.lle_tolerance",
            "0",
        ),
    ],
)
def test_verification_rules(tmp_path, extra, path, shown):
    message = error_of(tmp_path, minimal_with(extra + "\n"))
    assert f"`{path}` = {shown}: must be" in message
