"""Study-file loading, validation, defaults, overrides and dumping (gearsweep.config)."""

from __future__ import annotations

import copy
import textwrap
from pathlib import Path

import numpy as np
import pytest
import yaml

from gearsweep.config import (
    ConfigError,
    dump_study,
    grid_values,
    load_study,
    resolve_study,
    sweep_values,
)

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


def test_minimal_study_gets_every_default(tmp_path):
    study = load_study(write(tmp_path, MINIMAL))
    assert list(study) == [
        "study",
        "model",
        "solver",
        "analysis",
        "sweep",
        "stochastic",
        "points",
        "run",
    ]
    assert study["study"] == "tiny"
    params = study["model"]["params"]
    assert params["backlash"] == 0.9
    assert params["zeta"] == 0.05
    assert params["d3"] is None
    assert params["stiffness_harmonics"] == [[0.2, 0.0]]
    assert study["solver"] == {
        "method": "rk4",
        "steps_per_period": 256,
        "transient_periods": 500,
        "periods": 2000,
        "initial_state": None,
        "locate_switching": True,
        "max_switches_per_step": 64,
    }
    assert study["analysis"]["poincare"] == {
        "observables": ["mesh_displacement"],
        "max_points": 200,
    }
    assert study["analysis"]["lyapunov"] == {"exponents": 1}
    assert study["analysis"]["rms"] is True
    assert study["analysis"]["classify"] == {
        "period_tolerance": 1e-6,
        "max_period": 32,
        "lle_zero_tolerance": 0.002,
    }
    assert study["sweep"] is None and study["stochastic"] is None and study["points"] is None
    assert study["run"] == {"jobs": None, "backend": "loky", "scheduler": None, "batch_size": None}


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
    assert study["solver"]["periods"] == 2000
    assert study["analysis"]["poincare"]["max_points"] == 200
    assert study["analysis"]["classify"]["max_period"] == 32
    assert study["run"]["backend"] == "loky"


def test_spec_example_resolves(tmp_path):
    study = load_study(write(tmp_path, SPEC_EXAMPLE))
    assert study["study"] == "sbg_backlash"
    assert study["model"]["params"]["d3"] == 1.0
    assert study["sweep"] == {
        "parameter": "backlash",
        "values": {"start": 0.0, "stop": 2.0, "num": 401},
        "direction": "independent",
    }
    values = sweep_values(study["sweep"])
    assert values.dtype == np.float64 and values.shape == (401,)
    assert values[0] == 0.0 and values[-1] == 2.0
    sto = study["stochastic"]
    assert sto["seed"] == 20261215 and sto["samples"] == 300
    assert sto["threshold"] == 0.0
    np.testing.assert_array_equal(
        grid_values(sto["variance"]), [0.0, 0.000144, 0.000361, 0.000625, 0.001024, 0.001764]
    )
    assert sto["critical_variance"] == {
        "criterion": "any_chaotic",
        "confidence": 0.95,
        "r_tolerance": 1e-6,
        "means": None,
    }
    assert sto["quadrature"] == {
        "grid_points": 201,
        "range": None,
        "tolerance": 1e-6,
        "refine_tolerance": 1e-4,
    }
    assert study["points"] == [{"backlash": 0.9}, {"backlash": 1.9}]
    assert study["run"]["jobs"] == 2


def test_ints_for_floats_are_stored_as_floats(tmp_path):
    study = load_study(write(tmp_path, MINIMAL + "  params: {backlash: 1, omega: 2}\n"))
    assert study["model"]["params"]["backlash"] == 1.0
    assert isinstance(study["model"]["params"]["backlash"], float)
    assert isinstance(study["model"]["params"]["omega"], float)


def test_integral_float_accepted_for_int(tmp_path):
    study = load_study(write(tmp_path, minimal_with("solver: {steps_per_period: 512.0}\n")))
    assert study["solver"]["steps_per_period"] == 512
    assert isinstance(study["solver"]["steps_per_period"], int)


def test_exponent_without_dot_is_a_float(tmp_path):
    # YAML 1.1 (PyYAML's default) would read 1e-8 as the string "1e-8"
    study = load_study(
        write(tmp_path, minimal_with("analysis: {classify: {period_tolerance: 1e-8}}\n"))
    )
    assert study["analysis"]["classify"]["period_tolerance"] == 1e-8


@pytest.mark.parametrize("text", [MINIMAL, SPEC_EXAMPLE])
def test_dump_round_trips(tmp_path, text):
    study = load_study(write(tmp_path, text))
    dumped = dump_study(study)
    assert resolve_study(yaml.safe_load(dumped)) == study
    top_keys = [line.split(":")[0] for line in dumped.splitlines() if line[:1].isalpha()]
    assert top_keys == [
        "study",
        "model",
        "solver",
        "analysis",
        "sweep",
        "stochastic",
        "points",
        "run",
    ]


def test_dump_keeps_schema_order_of_a_shuffled_dict(tmp_path):
    study = load_study(write(tmp_path, MINIMAL))
    shuffled = dict(reversed(list(study.items())))
    shuffled["solver"] = dict(reversed(list(study["solver"].items())))
    assert dump_study(shuffled) == dump_study(study)


def test_resolve_study_does_not_modify_its_input():
    raw = {"study": "x", "model": {"name": "sbg_mesh", "params": {"backlash": 1}}, "solver": None}
    before = copy.deepcopy(raw)
    resolve_study(raw)
    assert raw == before


def test_resolve_study_uses_source_in_messages():
    with pytest.raises(ConfigError, match=r"^mem\.yaml: `study`"):
        resolve_study({"study": 3, "model": {"name": "sbg_mesh"}}, source="mem.yaml")


def test_grid_values_list_and_linspace():
    np.testing.assert_array_equal(grid_values([0.3, 0.1, 2]), [0.3, 0.1, 2.0])
    assert grid_values([1, 2]).dtype == np.float64
    np.testing.assert_allclose(
        grid_values({"start": 1.0, "stop": 0.0, "num": 5}), [1.0, 0.75, 0.5, 0.25, 0.0]
    )
    np.testing.assert_array_equal(grid_values({"start": 2.0, "stop": 3.0, "num": 1}), [2.0])


def test_solver_sweep_keeps_integers(tmp_path):
    study = load_study(
        write(
            tmp_path,
            minimal_with("""\
        sweep: {parameter: solver.steps_per_period, values: [64, 128.0, 256]}
        """),
        )
    )
    assert study["sweep"]["values"] == [64, 128, 256]
    assert all(isinstance(v, int) for v in study["sweep"]["values"])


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
        "transient_periods, periods, initial_state, locate_switching, max_switches_per_step."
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
    assert study["solver"]["periods"] == 100
    assert study["model"]["params"]["backlash"] == 1.2
    assert study["sweep"]["values"] == {"start": 0.0, "stop": 2.0, "num": 11}
    assert study["stochastic"] is None
    assert study["points"][1] == {"backlash": 1.5}


def test_override_creates_missing_sections(tmp_path):
    study = load_study(
        write(tmp_path, MINIMAL),
        ["solver.periods=10", "sweep.parameter=backlash", "sweep.values=[0.1, 0.2]"],
    )
    assert study["solver"]["periods"] == 10
    assert study["sweep"]["values"] == [0.1, 0.2]


def test_later_override_wins(tmp_path):
    study = load_study(write(tmp_path, MINIMAL), ["solver.periods=10", "solver.periods=20"])
    assert study["solver"]["periods"] == 20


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
