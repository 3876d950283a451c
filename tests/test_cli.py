"""Every command through click's CliRunner: outputs, exit codes, nothing written on bad input."""

from __future__ import annotations

import textwrap

import pytest
from click.testing import CliRunner

from gearsweep.cli import main
from gearsweep.store import open_store

STUDY = textwrap.dedent("""\
    study: cli_small
    model:
      name: sbg_mesh
      params: {d3: 1.0}
    solver: {steps_per_period: 64, transient_periods: 20, periods: 40}
    sweep:
      parameter: backlash
      values: {start: 0.0, stop: 2.0, num: 5}
      direction: both
    """)


@pytest.fixture()
def study_file(tmp_path):
    p = tmp_path / "study.yaml"
    p.write_text(STUDY)
    return p


def invoke(*args, cwd=None):
    runner = CliRunner()
    return runner.invoke(main, [str(a) for a in args], catch_exceptions=False)


def test_help_lists_commands():
    r = invoke("--help")
    assert r.exit_code == 0
    for cmd in ("run", "plot", "validate", "info", "models", "table"):
        assert cmd in r.output


def test_run_info_table_plot(study_file, tmp_path):
    out = tmp_path / "s.h5"
    r = invoke("run", study_file, "--out", out, "-j", "1")
    assert r.exit_code == 0, r.output
    assert "forward sweep of backlash" in r.output and "backward" in r.output
    assert out.exists()
    r = invoke("info", out)
    assert r.exit_code == 0
    assert "cli_small" in r.output and "forward: backlash in [0, 2], 5 points, 5 done" in r.output
    assert "complete" in r.output and "INCOMPLETE" not in r.output
    r = invoke("table", out)
    assert r.exit_code == 0 and "| line | backlash from |" in r.output
    r = invoke("table", out, "--csv")
    assert r.exit_code == 0
    rows = r.output.strip().splitlines()
    assert rows[0].startswith("line,backlash from,backlash to,motion")
    assert all(len(row.split(",")) == 7 for row in rows) and '"' not in r.output
    r = invoke("plot", out, "--out-dir", tmp_path / "fig")
    assert r.exit_code == 0
    png = tmp_path / "fig" / "bifurcation.png"
    assert png.exists() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    r = invoke("plot", out, "--out-dir", tmp_path / "fig", "--format", "pdf", "--kind", "rms")
    assert r.exit_code == 0 and (tmp_path / "fig" / "rms.pdf").exists()


def test_run_refuses_existing_store_without_overwrite(study_file, tmp_path):
    out = tmp_path / "s.h5"
    out.write_bytes(b"keep me")
    r = invoke("run", study_file, "--out", out, "-j", "1")
    assert r.exit_code == 2 and "--overwrite" in r.output
    assert out.read_bytes() == b"keep me"


def test_run_exit_1_when_points_fail(tmp_path):
    p = tmp_path / "fail.yaml"
    p.write_text(
        STUDY.replace("parameter: backlash", "parameter: force_mean")
        .replace("values: {start: 0.0, stop: 2.0, num: 5}", "values: [0.5, 1.0e308]")
        .replace("direction: both", "direction: independent")
    )
    out = tmp_path / "fail.h5"
    r = invoke("run", p, "--out", out, "-j", "1", "-q")
    assert r.exit_code == 1
    assert "1 point(s) or draw(s) failed" in r.output
    with open_store(out) as reader:
        assert list(reader.line("independent").failed) == [False, True]
    r = invoke("info", out)
    assert "1 failed" in r.output


@pytest.mark.parametrize(
    "text, expected",
    [
        (
            "study: x\nmodel: {name: sbg_mesh}\nsolver: {step_per_period: 64}\n",
            "Did you mean `steps_per_period`?",
        ),
        ("study: x\nmodel: {name: spur}\n", "sbg_mesh"),
        ("study: x\nmodel: {name: sbg_mesh, params: {backlash: -1}}\n", "must be >= 0"),
        ("study: x\nmodel: {name: sbg_mesh}\nsolver: {periods: 0}\n", "solver.periods"),
        ("study: x\nmodel: {name: sbg_mesh\n", "line"),
        ("study: x\nmodel: {name: sbg_mesh}\nsweep: {parameter: gap, values: [1]}\n", "gap"),
        (
            "study: x\nmodel: {name: sbg_mesh}\nstochastic: {mean: [0.9], variance: [-1.0]}\n",
            "stochastic.variance",
        ),
        (
            "study: x\nmodel: {name: sbg_mesh}\nstochastic: {mean: [-0.5], variance: [0]}\n",
            "stochastic.mean",
        ),
        (
            "study: x\nmodel: {name: sbg_mesh}\nstochastic: {mean: [0.9], variance: [0],"
            " distribution: gauss}\n",
            "truncated_normal",
        ),
        (
            "study: x\nmodel: {name: sbg_mesh}\nstochastic: {mean: [0.9], variance: [0],"
            " quadrature: {range: [2.0, 1.0]}}\n",
            "stochastic.quadrature.range",
        ),
        (
            "study: x\nmodel: {name: sbg_mesh}\nstochastic: {mean: [0.9], variance: [0],"
            " quadrature: {grid_point: 11}}\n",
            "Did you mean `grid_points`?",
        ),
        (
            "study: x\nmodel: {name: sbg_mesh}\nstochastic: {mean: [0.9], variance: [0],"
            " critical_variance: {r_tolerance: 2}}\n",
            "stochastic.critical_variance.r_tolerance",
        ),
        (
            "study: x\nmodel: {name: sbg_mesh}\nstochastic: {mean: [0.9], variance: [0],"
            " samples: 0}\n",
            "stochastic.samples",
        ),
        (
            "study: x\nmodel: {name: sbg_mesh}\nstochastic: {variance: [0]}\n",
            "mean",
        ),
    ],
)
def test_bad_study_exit_2_nothing_written(tmp_path, text, expected):
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    out = tmp_path / "never.h5"
    for cmd in (["validate", p], ["run", p, "--out", out]):
        r = invoke(*cmd)
        assert r.exit_code == 2, r.output
        assert expected in r.output
        assert "Traceback" not in r.output
    assert not out.exists() and not (tmp_path / "never.h5.partial").exists()


def test_missing_file_and_bad_override(tmp_path, study_file):
    r = invoke("run", tmp_path / "nope.yaml")
    assert r.exit_code == 2 and "not found" in r.output
    r = invoke("validate", study_file, "--set", "solver.periods")
    assert r.exit_code == 2 and "solver.periods" in r.output
    r = invoke("validate", study_file, "--set", "solver.periods=7")
    assert r.exit_code == 0 and "periods: 7" in r.output


def test_validate_prints_resolved_defaults(study_file):
    r = invoke("validate", study_file)
    assert r.exit_code == 0
    assert "steps_per_period: 64" in r.output and "zeta: 0.05" in r.output
    assert "max_points: 200" in r.output


def test_models():
    r = invoke("models")
    assert r.exit_code == 0 and "sbg_mesh" in r.output
    r = invoke("models", "sbg_mesh")
    assert r.exit_code == 0
    assert "backlash  [-]  default 0.9" in r.output and "seed 000" in r.output
    r = invoke("models", "nope")
    assert r.exit_code == 2 and "sbg_mesh" in r.output


def test_info_and_plot_on_missing_store(tmp_path):
    assert invoke("info", tmp_path / "none.h5").exit_code == 2
    assert invoke("plot", tmp_path / "none.h5").exit_code == 2
    assert invoke("table", tmp_path / "none.h5").exit_code == 2


STOCHASTIC = textwrap.dedent("""\
    study: cli_stoch
    model:
      name: sbg_mesh
      params: {d3: 1.0}
    solver: {steps_per_period: 64, transient_periods: 20, periods: 40}
    stochastic:
      mean: [1.7]
      variance: [0.0, 0.0025]
      samples: 12
      seed: 3
      method: both
      quadrature: {grid_points: 5, range: [1.6, 1.9], tolerance: 1.0e-2, verification: {draws: 8}}
    """)


def test_stochastic_run_table_plot(tmp_path):
    p = tmp_path / "stoch.yaml"
    p.write_text(STOCHASTIC)
    out = tmp_path / "stoch.h5"
    r = invoke("run", p, "--out", out, "-j", "1")
    assert r.exit_code == 0, r.output
    assert "critical values" in r.output and "σc² (MC)" in r.output
    assert "a batch of N = 12 pairs holds a chaotic pair with probability ≥ c = 0.5" in r.output
    r = invoke("info", out)
    assert r.exit_code == 0
    assert "stochastic backlash ~ normal, method both: 1 means x 2 variances, N = 12" in r.output
    assert "0 of 24 draws failed" in r.output and "verification draws" in r.output
    r = invoke("table", out)
    assert r.exit_code == 0
    assert "| mean μ (b) | variance σ² | σ | R % (MC) | R 95% low | R 95% high |" in r.output
    assert "| 1.7 | 0.0025 | 0.05 |" in r.output
    header = "| mean μ (b) | σc² (MC) | σc² 95% low (MC) | σc² 95% high (MC) | σc² 10% batch (MC) |"
    assert header in r.output and "### Critical variance curve σc²(μ)" in r.output
    r = invoke("table", out, "--csv")
    assert r.exit_code == 2 and "--which" in r.output  # one table per CSV
    r = invoke("table", out, "--csv", "--which", "stochastic")
    rows = r.output.strip().splitlines()
    assert r.exit_code == 0 and len(rows) == 3 and '"' not in r.output
    assert len({len(row.split(",")) for row in rows}) == 1
    r = invoke("plot", out, "--out-dir", tmp_path / "fig")
    assert r.exit_code == 0, r.output
    for kind in ("critical_variance", "chaotic_index", "lle_histograms"):
        assert (tmp_path / "fig" / f"{kind}.png").exists(), kind


def test_full_disk_exits_74_and_keeps_the_partial_store(study_file, tmp_path, monkeypatch):
    from conftest import fill_disk_after

    fill_disk_after(monkeypatch, 30)
    out = tmp_path / "full.h5"
    r = invoke("run", study_file, "--out", out, "-j", "1", "-q")
    assert r.exit_code == 74 and "the disk is full" in r.output and "--resume" in r.output
    assert not out.exists() and (tmp_path / "full.h5.partial").exists()
    monkeypatch.undo()
    r = invoke("info", out)
    assert r.exit_code == 0 and "INCOMPLETE" in r.output
    r = invoke("run", study_file, "--out", out, "-j", "1", "-q", "--resume")
    assert r.exit_code == 0 and out.exists()


def test_table_of_a_partial_store_shows_pending_rows(study_file, tmp_path, monkeypatch):
    """Rows not computed yet are 'not computed', never 'failed'."""
    import gearsweep.runner.interrupt as interrupt
    from gearsweep.runner.sweep import SweepDriver

    original = SweepDriver.on_result

    def stop_after_first(self, task, result):
        out = original(self, task, result)
        interrupt._handler(2, None)
        return out

    monkeypatch.setattr(SweepDriver, "on_result", stop_after_first)
    out = tmp_path / "p.h5"
    r = invoke("run", study_file, "--out", out, "-j", "1", "-q", "--set", "run.batch_size=2")
    assert r.exit_code == 130
    r = invoke("table", out)
    assert r.exit_code == 0 and "not computed" in r.output and "failed" not in r.output
    r = invoke("info", out)
    assert "not computed" in r.output and "INCOMPLETE" in r.output and "0 failed" in r.output
