"""Study-file keys of the engine v2: ``steps_per_period: auto`` and the refusal of unstable
fixed steps, ``analysis.lyapunov.method``, sampled tables and physical inputs."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from gearsweep.config import ConfigError, load_study
from gearsweep.config.solver import auto_steps
from gearsweep.models import get_model
from gearsweep.models.base import table_harmonics
from gearsweep.runner.tasks import compute_point

BASE = "study: t\nmodel:\n  name: sbg_mesh\n  params: {d3: 0.634, backlash: 0.9}\n"


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "study.yaml"
    path.write_text(text)
    return path


def test_auto_steps_follow_the_fastest_frequency(tmp_path):
    """N = max(N_min, ⌈c ω_max T / 2π⌉, 20 S), recorded per point; at ω = 0.1 the forcing period
    holds ten times as many fast periods as at ω = 1, so N grows ten-fold."""
    study = load_study(
        write(tmp_path, BASE + "sweep: {parameter: omega, values: [0.1, 1.0, 2.0]}\n")
    )
    assert study.solver.steps_per_period == "auto"
    model = get_model("sbg_mesh")
    steps = {}
    for w in (0.1, 1.0, 2.0):
        params, solver = study.point_settings("omega", w)
        steps[w] = solver.steps_per_period
        omega_max, _ = model.step_scales(params)
        assert omega_max == pytest.approx(math.sqrt(0.634 * 1.2))
    assert steps[1.0] == 64  # N_min
    assert steps[0.1] == math.ceil(50 * math.sqrt(0.634 * 1.2) / 0.1)
    assert steps[2.0] == 64
    params, solver = study.point_settings("omega", 0.1)
    record, _, _ = compute_point(
        model,
        study,
        params,
        solver.__class__(**{**solver.__dict__, "periods": 2, "transient_periods": 0}),
        None,
    )
    assert record.steps_per_period == steps[0.1]


def test_fixed_step_too_coarse_is_refused_with_the_minimum(tmp_path):
    text = BASE + "solver: {steps_per_period: 8}\nsweep: {parameter: omega, values: [0.1, 1.0]}\n"
    with pytest.raises(ConfigError) as err:
        load_study(write(tmp_path, text))
    message = str(err.value)
    assert "`solver.steps_per_period` = 8" in message
    assert "at omega = 0.1" in message
    least = math.ceil(math.sqrt(0.634 * 1.2) * 2 * math.pi / 0.1 / 2.5)
    assert f"use at least {least} steps per period, or `auto`" in message
    # the same step is fine where ω is large enough
    load_study(write(tmp_path, BASE + "solver: {steps_per_period: 8}\n"))


def test_steps_per_period_rejects_other_words(tmp_path):
    with pytest.raises(ConfigError, match="must be `auto` or an integer"):
        load_study(write(tmp_path, BASE + "solver: {steps_per_period: fast}\n"))


def test_two_trajectory_needs_one_exponent(tmp_path):
    text = BASE + "analysis: {lyapunov: {exponents: 2, method: two_trajectory}}\n"
    with pytest.raises(ConfigError, match="largest exponent only"):
        load_study(write(tmp_path, text))
    ok = load_study(write(tmp_path, BASE + "analysis: {lyapunov: {method: two_trajectory}}\n"))
    assert ok.analysis.lyapunov.method == "two_trajectory"
    assert ok.analysis.lyapunov.separation == 1e-8


def test_two_trajectory_estimate_of_the_default_study_point(tmp_path):
    """sbg_mesh at b = 1.9 (contact lost every period): the two estimates agree."""
    study = load_study(
        write(
            tmp_path,
            BASE + "solver: {steps_per_period: 256, periods: 400, transient_periods: 100}\n",
        ),
    )
    model = get_model("sbg_mesh")
    params, solver = study.point_settings("backlash", 1.9)
    var, _, _ = compute_point(model, study, params, solver, None)
    study2 = load_study(
        write(
            tmp_path,
            BASE + "solver: {steps_per_period: 256, periods: 400, "
            "transient_periods: 100}\nanalysis: {lyapunov: {method: two_trajectory}}\n",
        ),
    )
    pair, _, _ = compute_point(model, study2, params, solver, None)
    assert var.n_events > 0
    assert abs(var.lyapunov[0] - pair.lyapunov[0]) < 1e-6


def test_sampled_table_from_csv_relative_to_the_study(tmp_path):
    """κh sampled over one mesh period in a CSV next to the study file: its Fourier fit gives
    the same dynamics as the harmonics it was sampled from."""
    phase = np.arange(64) / 64
    kappa = 1.0 + 0.2 * np.cos(2 * np.pi * phase) + 0.05 * np.cos(4 * np.pi * phase + 0.3)
    folder = tmp_path / "data"
    folder.mkdir()
    rows = "\n".join(f"{p:.17g},{k:.17g}" for p, k in zip(phase, kappa, strict=True))
    (folder / "kappa.csv").write_text("phase,kappa  # one mesh period\n" + rows + "\n")
    table = BASE.replace(
        "{d3: 0.634, backlash: 0.9}",
        "{d3: 0.634, backlash: 1.9, stiffness_harmonics: [], table_harmonics: 4,\n"
        "           stiffness_table: {file: data/kappa.csv}}",
    )
    harmonics = BASE.replace(
        "{d3: 0.634, backlash: 0.9}",
        "{d3: 0.634, backlash: 1.9, stiffness_harmonics: [[0.2, 0.0], [0.05, 0.3]]}",
    )
    solver = "solver: {steps_per_period: 256, periods: 200, transient_periods: 100}\n"
    a = load_study(write(tmp_path, table + solver))
    b = load_study(write(tmp_path, harmonics + solver))
    assert len(a.model.params["stiffness_table"]) == 64
    mean, fit = table_harmonics(a.model.params.as_dict()["stiffness_table"], 4)
    assert mean == pytest.approx(1.0, abs=1e-14)
    assert fit[0] == pytest.approx([0.2, 0.0], abs=1e-14)
    assert fit[1] == pytest.approx([0.05, 0.3], abs=1e-14)
    assert fit[2][0] == pytest.approx(0.0, abs=1e-14)
    model = get_model("sbg_mesh")
    ra, _, _ = compute_point(model, a, *a.point_settings(None, None), None)
    rb, _, _ = compute_point(model, b, *b.point_settings(None, None), None)
    assert ra.status == rb.status == 0
    assert abs(ra.lyapunov[0] - rb.lyapunov[0]) < 1e-10
    np.testing.assert_allclose(ra.final_state, rb.final_state, atol=1e-10)


@pytest.mark.parametrize(
    ("value", "reason"),
    [
        ("{file: missing.csv}", "cannot read"),
        ("[[0.0, 1.0], [0.5, 1.1]]", "at least 3 samples"),
        ("[[0.0, 1.0], [0.5, 1.1], [0.4, 1.0]]", "phases must increase strictly"),
        ("[[0.0, 1.0], [0.5, 1.1], [1.0, 1.0]]", "must lie in [0, 1)"),
        ("{path: x.csv}", "unknown key"),
    ],
)
def test_bad_tables_are_refused(tmp_path, value, reason):
    text = BASE.replace(
        "{d3: 0.634, backlash: 0.9}",
        f"{{d3: 0.634, stiffness_harmonics: [], stiffness_table: {value}}}",
    )
    with pytest.raises(ConfigError) as err:
        load_study(write(tmp_path, text))
    assert reason in str(err.value) and "stiffness_table" in str(err.value)


def test_bad_csv_line_is_named(tmp_path):
    (tmp_path / "k.csv").write_text("phase,kappa\n0.0,1.0\n0.5,abc\n")
    text = BASE.replace(
        "{d3: 0.634, backlash: 0.9}",
        "{d3: 0.634, stiffness_harmonics: [], stiffness_table: {file: k.csv}}",
    )
    with pytest.raises(ConfigError, match=r"k.csv, line 3: not a number"):
        load_study(write(tmp_path, text))


def test_table_and_harmonics_together_are_refused(tmp_path):
    text = BASE.replace(
        "{d3: 0.634, backlash: 0.9}",
        "{d3: 0.634, stiffness_table: [[0.0, 1.0], [0.3, 1.2], [0.6, 0.9]]}",
    )
    with pytest.raises(ConfigError, match="replaces `stiffness_harmonics`"):
        load_study(write(tmp_path, text))


def test_physical_inputs_refused_where_no_conversion(tmp_path):
    with pytest.raises(ConfigError, match="documents no conversion from physical units"):
        load_study(write(tmp_path, BASE + "  physical: {mass: 1.0}\n"))


def test_auto_steps_without_step_scales_is_256():
    model = get_model("sbg_mesh")
    from dataclasses import replace

    from gearsweep.config import Solver

    no_scales = replace(model, step_scales=None)
    assert auto_steps(Solver(), no_scales, model.defaults()) == 256
