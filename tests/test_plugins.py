"""Plug-in models named by a file relative to the study file or by a dotted path: loaded,
documented by ``gearsweep models``, their kernels cached like a built-in's; a plug-in that is
missing, broken, incomplete or does not compile is refused with exit 2 and a message naming
the file, nothing written, no traceback."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from gearsweep.config import ConfigError, load_study
from gearsweep.models import ModelLoadError, canonical_name, get_model
from gearsweep.models.plugins import load_plugin
from gearsweep.solvers.codegen import kernel_key

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
DUFFING = (EXAMPLES / "models" / "duffing.py").read_text()


def gearsweep(*args: str, cwd: Path, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "gearsweep", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, **(env or {})},
    )


def _study(folder: Path, name: str, extra: str = "") -> Path:
    path = folder / f"p_{Path(name).stem}.yaml"
    path.write_text(f"study: p\nmodel: {{name: {name}}}\n{extra}")
    return path


BROKEN = {
    "nothere.py": None,
    "syntax.py": "def broken(:\n",
    "empty_model.py": "X = 1\n",
    "raises.py": "raise RuntimeError('no licence server')\n",
    "not_a_model.py": "MODEL = 3\n",
    "no_rhs.py": DUFFING.replace("def rhs(", "def rhs_renamed("),
    "bad_sizes.py": DUFFING.replace('state_names=["x", "x_dot"]', 'state_names=["x"]'),
    "no_switching.py": DUFFING.replace("n_switch=0,", "n_switch=2,"),
}
REASONS = {
    "nothere.py": "no such file",
    "syntax.py": "syntax error at line 1",
    "empty_model.py": "defines no MODEL",
    "raises.py": "importing it raised RuntimeError: no licence server",
    "not_a_model.py": "must be a gearsweep.models.base.Model instance",
    "no_rhs.py": "does not define the function(s) rhs",
    "bad_sizes.py": "state_names must have 2 entries",
    "no_switching.py": "does not define the function(s) switching",
}


@pytest.mark.parametrize("case", sorted(BROKEN))
def test_broken_plugin_is_a_config_error_naming_the_file(case, tmp_path):
    if BROKEN[case] is not None:
        (tmp_path / case).write_text(BROKEN[case])
    study = _study(tmp_path, f"./{case}")
    with pytest.raises(ConfigError) as err:
        load_study(study)
    message = str(err.value)
    assert str(tmp_path / case) in message
    assert REASONS[case] in message
    assert err.value.key_path == "model.name"


@pytest.mark.parametrize("case", ["nothere.py", "syntax.py", "empty_model.py", "no_rhs.py"])
def test_broken_plugin_run_exits_2_without_traceback(case, tmp_path):
    if BROKEN[case] is not None:
        (tmp_path / case).write_text(BROKEN[case])
    study = _study(tmp_path, f"./{case}")
    out = gearsweep("run", study.name, "--out", str(tmp_path / "p.h5"), cwd=tmp_path)
    assert out.returncode == 2, out.stderr
    assert "Traceback" not in out.stderr + out.stdout
    assert case.removesuffix(".py") in out.stderr
    assert not (tmp_path / "p.h5").exists()
    assert not list(tmp_path.glob("p.h5*"))


def test_plugin_that_does_not_compile_exits_2(tmp_path):
    """A typing error in the model's numba code (a tuple where a float is needed) is found at
    the compile before the run: exit 2 naming the file, nothing written."""
    text = DUFFING.replace("e[0] = p[_GAMMA] * math.cos(p[_OMEGA] * tau)", "e[0] = (p[0], 1.0)")
    (tmp_path / "typo.py").write_text(text)
    study = _study(tmp_path, "./typo.py", "solver: {periods: 2, transient_periods: 0}\n")
    out = gearsweep(
        "run",
        study.name,
        "--out",
        str(tmp_path / "p.h5"),
        cwd=tmp_path,
        env={"GEARSWEEP_KERNEL_DIR": str(tmp_path / "kernels")},
    )
    assert out.returncode == 2, out.stderr
    assert "Traceback" not in out.stderr
    assert str(tmp_path / "typo.py") in out.stderr
    assert "failed to compile" in out.stderr
    assert not list(tmp_path.glob("p.h5*"))


def test_relative_to_the_study_file_not_the_working_directory(tmp_path):
    (tmp_path / "models").mkdir()
    shutil.copy(EXAMPLES / "models" / "duffing.py", tmp_path / "models" / "mine.py")
    study_path = _study(tmp_path, "./models/mine.py")
    study = load_study(study_path)  # the test's working directory is elsewhere
    assert study.model.name == str((tmp_path / "models" / "mine.py").resolve())
    assert get_model(study.model.name).name == "duffing"
    assert study.model.params["gamma"] == 0.3


def test_dotted_path_plugin(tmp_path, monkeypatch):
    pkg = tmp_path / "mygears"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "oscillators.py").write_text(DUFFING.replace("MODEL = Model(", "DUFFING = Model("))
    monkeypatch.syspath_prepend(str(tmp_path))
    study = load_study(_study(tmp_path, "mygears.oscillators:DUFFING"))
    model = get_model(study.model.name)
    assert model.module == "mygears.oscillators" and model.dim == 2
    with pytest.raises(ModelLoadError, match="module not found"):
        load_plugin("mygears.nothere:MODEL")
    with pytest.raises(ModelLoadError, match="defines no MODEL"):
        load_plugin("mygears.oscillators")


def test_models_command_documents_a_plugin_file(tmp_path):
    shutil.copy(EXAMPLES / "models" / "impact_oscillator.py", tmp_path / "impact.py")
    out = gearsweep("models", "./impact.py", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    text = out.stdout
    assert text.startswith("impact_oscillator: Forced linear oscillator")
    assert "switching surfaces (1): stop (reset)" in text
    assert "restitution  [-]  default 0.8  (scalar)" in text
    assert "model.physical (converted to zeta, omega, gap, force)" in text
    bad = gearsweep("models", "./nothere.py", cwd=tmp_path)
    assert bad.returncode == 2 and "nothere.py: no such file" in bad.stderr


@pytest.mark.slow
def test_plugin_kernel_is_cached_and_follows_edits(tmp_path):
    """Second process: the kernel loads from the cache (no new cache files); editing the model
    file writes a new kernel (numba's cache alone would not see the edit)."""
    kernels = tmp_path / "kernels"
    shutil.copy(EXAMPLES / "models" / "duffing.py", tmp_path / "duff.py")
    study = _study(
        tmp_path,
        "./duff.py",
        "solver: {periods: 3, transient_periods: 0, steps_per_period: 64}\n"
        "analysis: {lyapunov: {exponents: 1}}\n",
    )
    env = {"GEARSWEEP_KERNEL_DIR": str(kernels)}

    def run(out: str) -> subprocess.CompletedProcess:
        res = gearsweep("run", study.name, "--out", out, "-q", "-j", "1", cwd=tmp_path, env=env)
        assert res.returncode == 0, res.stderr
        return res

    run("a.h5")
    files = sorted(p.name for p in kernels.rglob("*") if p.is_file())
    key = kernel_key(get_model(canonical_name(str(tmp_path / "duff.py"))))
    assert any(f.startswith(f"kernel_{key}_k1_") for f in files)
    run("b.h5")
    assert sorted(p.name for p in kernels.rglob("*") if p.is_file()) == files
    (tmp_path / "duff.py").write_text(DUFFING.replace("(example plug-in)", "(edited)"))
    run("c.h5")
    kernels_now = [p.name for p in kernels.glob(f"kernel_{key}_k1_*.py")]
    assert len(kernels_now) == 1 and kernels_now[0] not in files


def test_worker_processes_load_the_plugin_and_give_the_same_numbers(tmp_path):
    """Two loky workers (not in-process): each imports the plug-in file by its canonical name
    and loads its kernel; the store equals the in-process run's."""
    import numpy as np

    from gearsweep.runner import run_study
    from gearsweep.store import open_store

    study = load_study(
        EXAMPLES / "duffing.yaml",
        ["solver.transient_periods=5", "solver.periods=20", "points=null"],
    )
    one = run_study(study, tmp_path / "one.h5", jobs=1, quiet=True)
    two = run_study(study, tmp_path / "two.h5", jobs=2, quiet=True, auto_jobs=False)
    with open_store(one.store) as a, open_store(two.store) as b:
        assert b.header().jobs_used == 2
        la, lb = a.line("forward"), b.line("forward")
        for field in ("lyapunov", "poincare", "rms", "final_state", "status"):
            assert np.array_equal(getattr(la, field), getattr(lb, field), equal_nan=True), field
