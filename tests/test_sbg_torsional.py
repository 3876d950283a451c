"""Seed 002's torsional model (`sbg_torsional`): the same equation as sbg_mesh with d3 = 1,
its physical-input conversion, the stiffness tables of configs/data/seed002/ and the
misalignment study's cases (tables and physical inputs set per case)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from gearsweep.config import ConfigError, dump_study, load_study, resolve_study
from gearsweep.models import get_model, registry_module
from gearsweep.models.base import table_harmonics
from gearsweep.models.sbg_torsional import rectangular_wave_table
from gearsweep.solvers.codegen import kernel_source

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / "configs" / "sbg_misalignment.yaml"
TABLES = ROOT / "configs" / "data" / "seed002"


def test_same_equations_and_kernel_as_sbg_mesh():
    """The model is sbg_mesh (d3 = 1, no force harmonics) with another parameter table: the
    packed vector equals sbg_mesh's for the mapped parameters, and the kernel is the same
    file (compiled once for both)."""
    tors, mesh = get_model("sbg_torsional"), get_model("sbg_mesh")
    assert registry_module("sbg_torsional") == "gearsweep.models.sbg_torsional"
    assert tors.module == mesh.module
    assert kernel_source(tors) == kernel_source(mesh)
    prm = tors.defaults()
    ref = mesh.defaults()
    ref.update(
        zeta=prm["zeta"],
        d3=1.0,
        stiffness_harmonics=[],
        stiffness_table=prm["stiffness_table"],
        table_harmonics=prm["table_harmonics"],
        force_mean=prm["force_mean"],
        force_harmonics=[],
        error_harmonics=[],
        omega=prm["omega"],
        backlash=1.0,
    )
    np.testing.assert_array_equal(tors.pack(prm), mesh.pack(ref))
    assert tors.period(prm) == mesh.period(ref) == 2 * math.pi
    np.testing.assert_array_equal(tors.default_initial_state(prm), [1.0 + prm["force_mean"], 0])
    assert tors.step_scales(prm) == mesh.step_scales(ref)


def test_physical_inputs_give_the_seed_load():
    """T̄g = F_n / (b k0), F_n = T / (r cos αn cos βm): 250 N m on r = 23.09 mm, αn = 20°,
    βm = 5° is 11.566 kN (MODELS.md §3.5 item 5); b = 15 µm, k0 = 6.443e8 N/m."""
    conv = get_model("sbg_torsional").physical.convert
    ph = {
        "torque": 250.0,
        "half_backlash": 15e-6,
        "mean_mesh_stiffness": 6.443e8,
        "mean_radius": 23.09e-3,
        "pressure_angle_deg": 20.0,
        "spiral_angle_deg": 5.0,
    }
    fn = 250.0 / (23.09e-3 * math.cos(math.radians(20)) * math.cos(math.radians(5)))
    assert fn == pytest.approx(11566.08, abs=0.01)
    assert conv(ph)["force_mean"] == pytest.approx(fn / (15e-6 * 6.443e8), rel=1e-14)
    assert conv({**ph, "half_backlash": 30e-6})["force_mean"] == pytest.approx(
        0.5 * conv(ph)["force_mean"], rel=1e-14
    )


@pytest.mark.parametrize("pp", [0.2, 0.4102, 0.6643])
def test_rectangular_wave_mean_one_and_peak_to_peak(pp):
    table = np.array(rectangular_wave_table(pp))
    assert table.shape == (41, 2)
    np.testing.assert_allclose(table[:, 0], np.arange(41) / 41, rtol=0, atol=0)
    assert table[:, 1].mean() == pytest.approx(1.0, abs=1e-15)
    assert np.ptp(table[:, 1]) == pytest.approx(pp, abs=1e-15)
    high = table[:, 1] > 1.0
    assert high.sum() == 29 and np.all(table[high, 0] < 0.70)  # double contact: ε_α − 1
    # 41 samples and 20 harmonics: the Fourier series interpolates the samples exactly
    mean, harmonics = table_harmonics(table, 20)
    amp, phase = np.array(harmonics).T
    r = np.arange(1, 21)
    series = [mean + np.sum(amp * np.cos(2 * np.pi * r * ph + phase)) for ph in table[:, 0]]
    np.testing.assert_allclose(series, table[:, 1], atol=1e-12)


def _csv(path: Path) -> tuple[list[str], np.ndarray]:
    lines = path.read_text().splitlines()
    header = [line for line in lines if line.startswith("#")]
    data = np.array([[float(c) for c in line.split(",")] for line in lines if line[0].isdigit()])
    return header, data


@pytest.mark.parametrize("case, pp, delta", [(1, 0.428, 0.6643), (2, 0.318, 0.4102),
                                              (3, 0.378, 0.4102)])  # fmt: skip
def test_committed_tables_are_the_stated_rectangular_waves(case, pp, delta):
    """Each CSV says how it was built; its samples are that rectangular wave (to the 6
    written decimals), and its stated k0 = p-p / Δ is the one the study file uses."""
    header, data = _csv(TABLES / f"case{case}_stiffness.csv")
    assert "not measured" in header[0]
    assert f"relative p-p {delta:.4f}" in header[1]
    np.testing.assert_allclose(data, rectangular_wave_table(delta), atol=5e-7)
    k0 = pp / delta * 1e9
    assert f"{k0:.4g} N/m" in header[3]
    study = load_study(CONFIG)
    case_k0 = study.sweep.cases[case - 1].physical["mean_mesh_stiffness"]
    assert case_k0 == pytest.approx(k0, rel=2e-4)


@pytest.mark.slow
def test_tables_rebuild_from_their_script():
    """make_tables.py --check: the Floquet fit of the tongue edges gives the committed CSVs."""
    import subprocess
    import sys

    out = subprocess.run(
        [sys.executable, str(TABLES / "make_tables.py"), "--check"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert out.returncode == 0, out.stdout + out.stderr


def test_misalignment_study_cases():
    """Three cases with their own stiffness table (read from the CSV, relative to the study
    file) and their own k0, converted with the study's other physical inputs to T̄g."""
    study = load_study(CONFIG)
    conv = get_model("sbg_torsional").physical.convert
    base = study.model.physical.as_dict()
    assert [c.name for c in study.sweep.cases] == [
        "case 1 axial 0.01 mm",
        "case 2 radial 0.015 mm",
        "case 3 axial and radial",
    ]
    for k, case in enumerate(study.sweep.cases, start=1):
        _, data = _csv(TABLES / f"case{k}_stiffness.csv")
        table = np.array(case.overrides["stiffness_table"])
        np.testing.assert_array_equal(table, data)
        expect = conv({**base, **case.physical.as_dict()})["force_mean"]
        assert case.overrides["force_mean"] == expect
        record = case.record()
        assert record["physical.mean_mesh_stiffness"] == case.physical["mean_mesh_stiffness"]
        assert record["force_mean"] == expect
    loads = [c.overrides["force_mean"] for c in study.sweep.cases]
    assert loads[0] > loads[1] > loads[2]  # stiffer mesh, smaller T̄g = F_n / (b k0)
    # the resolved study file shows each case as written: its own keys, not the T̄g made of them
    dumped = yaml.safe_load(dump_study(study))["sweep"]["cases"]
    assert [sorted(c) for c in dumped] == [["mean_mesh_stiffness", "name", "stiffness_table"]] * 3


def _raw(case: dict) -> dict:
    return {
        "study": "t",
        "model": {"name": "sbg_torsional", "physical": {"torque": 100.0}},
        "sweep": {"parameter": "omega", "values": [1.0, 1.2], "cases": [case]},
    }


def test_case_rules_for_physical_inputs_and_tables():
    with pytest.raises(ConfigError, match="comes from model.physical"):
        resolve_study(_raw({"name": "a", "force_mean": 1.0}))
    with pytest.raises(ConfigError, match="mean_mesh_stiffness"):
        resolve_study(_raw({"name": "a", "mean_mesh_stiffness": -1.0}))
    with pytest.raises(ConfigError, match="phase"):
        resolve_study(_raw({"name": "a", "stiffness_table": [[0.0, 1.0], [0.5, 1.0], [1.5, 1]]}))
    with pytest.raises(ConfigError, match="cannot read"):
        resolve_study(_raw({"name": "a", "stiffness_table": {"file": "no_such.csv"}}))
    # without model.physical a case may set the converted parameter itself
    raw = _raw({"name": "a", "force_mean": 0.7})
    del raw["model"]["physical"]
    assert resolve_study(raw).sweep.cases[0].overrides["force_mean"] == 0.7
    # a physical input needs model.physical in the study
    raw = _raw({"name": "a", "torque": 10.0})
    del raw["model"]["physical"]
    with pytest.raises(ConfigError, match="torque"):
        resolve_study(raw)


def test_unbounded_response_is_the_diverged_class_not_a_failure(tmp_path):
    """Inside the linear instability tongue near ω = 1 (case 1's 66 % stiffness modulation,
    ζ = 0.01) a large start grows without bound: the point is stored with status RUNAWAY and
    motion class "diverged", counted apart from failures, and the run exits 0."""
    from gearsweep.analysis.classify import DIVERGED, FAILED
    from gearsweep.runner import run_study
    from gearsweep.solvers.status import RUNAWAY
    from gearsweep.store import open_store

    study = load_study(
        CONFIG,
        [
            "solver.transient_periods=200",
            "solver.periods=100",
            "solver.initial_state=[5.0, 0.0]",
            "sweep={parameter: omega, values: [0.94, 2.3], direction: independent}",
        ],
    )
    report = run_study(study, tmp_path / "d.h5", jobs=1, quiet=True, auto_jobs=False)
    assert report.exit_code == 0 and report.n_failed == 0
    with open_store(report.store) as store:
        (line,) = store.lines()
        assert list(line.status) == [RUNAWAY, 0]
        assert line.motion[0] == DIVERGED and line.motion[1] not in (DIVERGED, FAILED)
        assert list(line.diverged) == [True, False] and not line.failed.any()
        assert np.isnan(line.lle[0]) and np.isfinite(line.lle[1])
        assert "unbounded" in line.status_message[0]


def _integrate(prm: dict, **kw):
    from gearsweep.solvers.point import integrate

    model = get_model("sbg_torsional")
    y0 = kw.pop("y0", model.default_initial_state(prm))
    return integrate(model, model.pack(prm), model.period(prm), True, np.asarray(y0, float), **kw)


def test_natural_frequency_of_the_two_rotor_system():
    """The seed's Eq. (1) with the mesh in contact: M = diag(I1, I2), K = k [rb1², −rb1 rb2;
    −rb1 rb2, rb2²]. Its one non-zero eigenvalue of M⁻¹K is k rb1² (1/I1 + n²/I2) = ω_n²
    (Eq. 2 and 5), so in units of ω_n the model's linear mean system in contact (ζ = 0,
    constant K̄ = 1) must oscillate at exactly 1; the other mode is the free rigid rotation."""
    from gearsweep.models import sbg_mesh

    i1, i2, rb1, rb2, k = 2.3e-3, 9.1e-3, 0.031, 0.052, 6.4e8
    mass = np.diag([i1, i2])
    stiff = k * np.array([[rb1**2, -rb1 * rb2], [-rb1 * rb2, rb2**2]])
    lam = np.sort(np.linalg.eigvals(np.linalg.solve(mass, stiff)).real)
    n = rb2 / rb1
    i_eq = 1.0 / (1.0 / i1 + n**2 / i2)
    omega_n2 = k * rb1**2 / i_eq
    assert abs(lam[0]) < 1e-9 * lam[1]
    assert lam[1] == pytest.approx(omega_n2, rel=1e-12)
    prm = {**get_model("sbg_torsional").defaults(), "zeta": 0.0, "stiffness_table": None}
    p = get_model("sbg_torsional").pack(prm)
    jac, e = np.empty((2, 2)), np.empty(2)
    sbg_mesh.excitation(0.3, p, e)
    sbg_mesh.jacobian(np.array([3.0, 0.0]), e, p, np.array([1.0, 1.0]), jac)
    eig = np.linalg.eigvals(jac)
    np.testing.assert_allclose(np.sort(np.abs(eig.imag)), [1.0, 1.0], rtol=1e-14)
    np.testing.assert_allclose(eig.real, 0.0, atol=1e-15)


def test_exponent_sum_is_the_mean_trace_through_contact_loss():
    """Both exponents sum to the constant trace −2ζ (damping acts in and out of contact) on
    case-1 orbits that lose contact: the chaotic one at ω = 0.34 (LLE > 0) and a period-2
    orbit with impacts at ω = 1.6."""
    for omega, y0, chaotic in ((0.34, [2.2, 0.0], True), (1.6, [8.0, 0.0], False)):
        prm = {**get_model("sbg_torsional").defaults(), "omega": omega}
        res = _integrate(
            prm, y0=y0, steps_per_period=400, transient_periods=100, periods=400, exponents=2
        )
        assert res.status == 0 and res.n_events_analysed >= 800
        assert (res.lyapunov[0] > 0.01) == chaotic
        assert res.lyapunov.sum() == pytest.approx(-2 * prm["zeta"], abs=1e-8)


def test_energy_is_conserved_without_damping_and_forcing():
    """ζ = 0, constant K̄ = 1, T̄g = 0: E = ½ x'² + ½ f(x)² (f the dead zone of half-width
    1) is constant along an orbit that crosses both flanks and the gap."""
    prm = {
        **get_model("sbg_torsional").defaults(),
        "zeta": 0.0,
        "stiffness_table": None,
        "stiffness_harmonics": [],
        "force_mean": 0.0,
    }

    def energy(y):
        x, v = y
        f = x - 1.0 if x > 1.0 else (x + 1.0 if x < -1.0 else 0.0)
        return 0.5 * v * v + 0.5 * f * f

    y = np.array([2.5, 0.0])
    e0 = energy(y)
    crossings = 0
    for _ in range(40):
        res = _integrate(
            prm, y0=y, steps_per_period=512, transient_periods=0, periods=1, exponents=0
        )
        assert res.status == 0
        crossings += res.n_events
        y = res.final_state
        assert energy(y) == pytest.approx(e0, rel=1e-8)
    assert crossings >= 100  # both flanks and the gap, many times
