"""Model level: the spur gear 3-DOF model of seed 004 (gearsweep.models.spur_3dof).

Expected values come from the dimensional equations of the module docstring (seed 004, with
δ = x + y1 − y2 − e), written out again here with masses, stiffnesses and forces in SI units,
or from sbg_mesh in the limit of immovable bearings; never from the model's own functions.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from gearsweep.models import get_model
from gearsweep.models import spur_3dof as sp
from gearsweep.solvers.point import integrate

MODEL = get_model("spur_3dof")
SBG = get_model("sbg_mesh")

# An unequal gear pair in SI units (every conversion factor differs from 1 and from the other gear)
PHYS = {
    "mass_1": 0.8,
    "mass_2": 2.3,
    "inertia_1": 4.1e-4,
    "inertia_2": 3.6e-3,
    "base_radius_1": 0.031,
    "base_radius_2": 0.058,
    "mesh_stiffness": 3.1e8,
    "bearing_stiffness_1": 1.4e8,
    "bearing_stiffness_2": 5.2e8,
    "mesh_damping_ratio": 0.06,
    "bearing_damping_ratio_1": 0.03,
    "bearing_damping_ratio_2": 0.05,
    "half_backlash": 4.0e-5,
    "bearing_clearance_1": 2.0e-5,
    "bearing_clearance_2": 3.0e-5,
    "length_scale": 5.0e-4,
    "mesh_force": 1500.0,
    "bearing_load_1": 120.0,
    "bearing_load_2": -80.0,
}


def _params(**overrides) -> dict:
    prm = MODEL.defaults()
    prm.update(overrides)
    return prm


def _rhs(y, e, p, s) -> np.ndarray:
    dy = np.empty(6)
    sp.rhs(np.asarray(y, float), np.asarray(e, float), p, np.asarray(s, float), dy)
    return dy


def _jac(y, e, p, s) -> np.ndarray:
    jac = np.empty((6, 6))
    sp.jacobian(np.asarray(y, float), np.asarray(e, float), p, np.asarray(s, float), jac)
    return jac


def _signs(y, p) -> np.ndarray:
    g = np.empty(6)
    sp.switching(0.0, np.asarray(y, float), p, g)
    return np.where(g >= 0.0, 1.0, -1.0)


def _dz(u: float, c: float) -> float:
    """Seed 004: dead zone f(u) = u − c (u > c), 0 (|u| ≤ c), u + c (u < −c)."""
    return u - c if u > c else (u + c if u < -c else 0.0)


def _phi(u, c):
    """Potential of the dead zone: ∫ f = ½ (|u| − c)² outside, 0 inside."""
    return np.where(np.abs(u) > c, 0.5 * (np.abs(u) - c) ** 2, 0.0)


def _mc(ph: dict) -> float:
    i1, i2, r1, r2 = (ph[k] for k in ("inertia_1", "inertia_2", "base_radius_1", "base_radius_2"))
    return i1 * i2 / (i1 * r2**2 + i2 * r1**2)


# ------------------------------------------------------------------ conversion and equations


def test_physical_conversion_by_hand():
    """PHYS converted by hand: m_c = I1 I2/(I1 r2² + I2 r1²), ω_n² = k_hm/m_c, ..."""
    out = MODEL.physical.convert(dict(PHYS))
    mc = 4.1e-4 * 3.6e-3 / (4.1e-4 * 0.058**2 + 3.6e-3 * 0.031**2)
    assert mc == pytest.approx(
        1.476e-6 / 4.83884e-6, rel=1e-6
    )  # kg: 1.476e-6 / (1.37924e-6 + 3.4596e-6)
    wn2 = 3.1e8 / mc
    k11 = 1.4e8 / (0.8 * wn2)
    k22 = 5.2e8 / (2.3 * wn2)
    expected = {
        "mass_ratio_1": mc / 0.8,
        "mass_ratio_2": mc / 2.3,
        "bearing_stiffness_1": k11,
        "bearing_stiffness_2": k22,
        "zeta_mesh": 0.06,
        # ζ11 = c_b1 / (2 m1 ω_n) with c_b1 = 2 · 0.03 · √(k_b1 m1)
        "zeta_bearing_1": 2 * 0.03 * math.sqrt(1.4e8 * 0.8) / (2 * 0.8 * math.sqrt(wn2)),
        "zeta_bearing_2": 2 * 0.05 * math.sqrt(5.2e8 * 2.3) / (2 * 2.3 * math.sqrt(wn2)),
        "backlash": 0.08,
        "bearing_clearance_1": 0.04,
        "bearing_clearance_2": 0.06,
        "force_mean": 1500.0 / (3.1e8 * 5.0e-4),
        "bearing_load_1": 120.0 / (0.8 * 5.0e-4 * wn2),
        "bearing_load_2": -80.0 / (2.3 * 5.0e-4 * wn2),
    }
    assert set(out) == set(expected) == set(MODEL.physical.produces)
    for k, v in expected.items():
        assert out[k] == pytest.approx(v, rel=1e-12), k
    # the documented default gear pair converts to the dimensionless defaults
    defaults = {q.name: q.default for q in MODEL.physical.parameters}
    for k, v in MODEL.physical.convert(defaults).items():
        assert v == pytest.approx(MODEL.defaults()[k], rel=1e-12, abs=1e-15), k


def _dimensional_accelerations(ph, state_si, tau, e_si, de_si, dde_si, kappa, force_si):
    """ÿ1, ÿ2, ẍ from the dimensional equations (seed 004 signs, δ = x + y1 − y2 − e)."""
    m1, m2, mc = ph["mass_1"], ph["mass_2"], _mc(ph)
    khm = ph["mesh_stiffness"]
    wn = math.sqrt(khm / mc)
    ch = 2 * ph["mesh_damping_ratio"] * math.sqrt(khm * mc)
    cb1 = 2 * ph["bearing_damping_ratio_1"] * math.sqrt(ph["bearing_stiffness_1"] * m1)
    cb2 = 2 * ph["bearing_damping_ratio_2"] * math.sqrt(ph["bearing_stiffness_2"] * m2)
    y1, v1, y2, v2, x, vx = state_si
    d = x + y1 - y2 - e_si
    dd = vx + v1 - v2 - de_si
    kh = kappa * khm
    fh = kh * _dz(d, ph["half_backlash"])
    a1 = (
        ph["bearing_load_1"]
        - cb1 * v1
        - ch * dd
        - ph["bearing_stiffness_1"] * _dz(y1, ph["bearing_clearance_1"])
        - fh
    ) / m1
    a2 = (
        ph["bearing_load_2"]
        - cb2 * v2
        + ch * dd
        - ph["bearing_stiffness_2"] * _dz(y2, ph["bearing_clearance_2"])
        + fh
    ) / m2
    ax = (ph["mesh_force"] + force_si - ch * dd - fh) / mc
    return a1, a2, ax, wn, d, dd


@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5])
def test_rhs_matches_dimensional_equations(seed):
    """Random states on every branch: the model's z' equals the dimensional accelerations
    divided by b_c ω_n² (δ'' = ẍ + ÿ1 − ÿ2 − ë), with stiffness, force and error harmonics."""
    rng = np.random.default_rng(seed)
    prm = _params(**MODEL.physical.convert(dict(PHYS)))
    prm.update(
        omega=2.7,
        stiffness_harmonics=[[0.2, 0.3], [0.05, -1.0]],
        force_harmonics=[[0.004, 0.7]],
        error_harmonics=[[0.01, 0.2], [0.003, 1.1]],
    )
    p = MODEL.pack(prm)
    bc = PHYS["length_scale"]
    w = prm["omega"]
    for _ in range(20):
        z = rng.normal(scale=0.15, size=6)
        tau = rng.uniform(0, 10)
        kappa = 1 + 0.2 * math.cos(w * tau + 0.3) + 0.05 * math.cos(2 * w * tau - 1.0)
        ebar = 0.01 * math.cos(w * tau + 0.2) + 0.003 * math.cos(2 * w * tau + 1.1)
        debar = -0.01 * w * math.sin(w * tau + 0.2) - 0.003 * 2 * w * math.sin(2 * w * tau + 1.1)
        ddebar = -0.01 * w**2 * math.cos(w * tau + 0.2) - 0.003 * (2 * w) ** 2 * math.cos(
            2 * w * tau + 1.1
        )
        mc = _mc(PHYS)
        wn = math.sqrt(PHYS["mesh_stiffness"] / mc)
        fat = 0.004 * math.cos(w * tau + 0.7) * mc * bc * wn**2  # N
        # SI state: x from δ = x + y1 − y2 − e
        y1, v1, y2, v2 = z[0] * bc, z[1] * bc * wn, z[2] * bc, z[3] * bc * wn
        e_si, de_si, dde_si = ebar * bc, debar * bc * wn, ddebar * bc * wn**2
        x = z[4] * bc - y1 + y2 + e_si
        vx = z[5] * bc * wn - v1 + v2 + de_si
        a1, a2, ax, wn, d, dd = _dimensional_accelerations(
            PHYS, (y1, v1, y2, v2, x, vx), tau, e_si, de_si, dde_si, kappa, fat
        )
        assert d / bc == pytest.approx(z[4], rel=1e-10, abs=1e-12)
        expected = np.array([z[1], a1, z[3], a2, z[5], ax + a1 - a2 - dde_si]) / np.array(
            [1, bc * wn**2, 1, bc * wn**2, 1, bc * wn**2]
        )
        e = np.empty(2)
        sp.excitation(tau, p, e)
        assert e[0] == pytest.approx(kappa, rel=1e-13)
        got = _rhs(z, e, p, _signs(z, p))
        np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-11)


def test_seed_signs_are_not_energy_consistent():
    """With the seed's δ = x − y1 + y2 the linear stiffness matrix is not symmetric and, for
    equal gears with k_b = k_h, has complex eigenvalues (flutter, MODELS.md §5.4 item 1);
    with δ = x + y1 − y2 it is symmetric positive definite."""
    m, kh, kb = 1.0, 1.0, 1.0
    mc = m / 4
    M = np.diag([m, m, mc])
    seed_v = np.array([-1.0, 1.0, 1.0])  # ∂δ/∂(y1, y2, x), seed's δ
    # rows: seed equations, mesh force k_h δ with the signs + (gear 1), − (gear 2), + (x)
    rows = np.array([1.0, -1.0, 1.0])
    k_seed = np.diag([kb, kb, 0.0]) + kh * np.outer(rows, seed_v)
    assert not np.allclose(k_seed, k_seed.T)
    lam = np.linalg.eigvals(np.linalg.solve(M, k_seed))
    assert np.abs(lam.imag).max() > 1e-3
    k_ok = np.diag([kb, kb, 0.0]) + kh * np.outer(rows, rows)
    assert np.allclose(k_ok, k_ok.T) and np.linalg.eigvalsh(k_ok).min() > 0


# ------------------------------------------------------------------------ linear frequencies


def _contact_frequencies(prm) -> np.ndarray:
    """Imaginary parts of the eigenvalues of the model's Jacobian in full contact, κh = 1."""
    p = MODEL.pack(prm)
    jac = _jac(np.zeros(6), [1.0, 0.0], p, np.ones(6))
    lam = np.linalg.eigvals(jac)
    assert np.abs(lam.real).max() < 1e-12  # undamped
    return np.sort(lam.imag[lam.imag > 0])


def test_natural_frequencies_against_dimensional_assembly():
    """ω_i/ω_n from M, K assembled in SI from the dimensional equations (coordinates y1, y2, x,
    potential ½k_b1 y1² + ½k_b2 y2² + ½k_h (x + y1 − y2)²)."""
    ph = dict(PHYS, mesh_damping_ratio=0.0, bearing_damping_ratio_1=0.0)
    ph["bearing_damping_ratio_2"] = 0.0
    mc = _mc(ph)
    M = np.diag([ph["mass_1"], ph["mass_2"], mc])
    v = np.array([1.0, -1.0, 1.0])
    K = np.diag([ph["bearing_stiffness_1"], ph["bearing_stiffness_2"], 0.0])
    K = K + ph["mesh_stiffness"] * np.outer(v, v)
    wn = math.sqrt(ph["mesh_stiffness"] / mc)
    ref = np.sort(np.sqrt(np.linalg.eigvals(np.linalg.solve(M, K)).real)) / wn
    prm = _params(**MODEL.physical.convert(ph))
    np.testing.assert_allclose(_contact_frequencies(prm), ref, rtol=1e-10)
    np.testing.assert_allclose(sp.natural_frequencies(prm), ref, rtol=1e-10)
    # MODELS.md §5.5: equal gears, k_b = k_h: ω² = 0.157, 0.25, 1.593 (the defaults)
    undamped = _params(zeta_mesh=0.0, zeta_bearing_1=0.0, zeta_bearing_2=0.0)
    om2 = _contact_frequencies(undamped) ** 2
    np.testing.assert_allclose(om2, [0.157, 0.25, 1.593], atol=5e-4)
    d = MODEL.derived(MODEL.defaults())
    assert d["natural_frequency_3"] ** 2 == pytest.approx(om2[2], rel=1e-12)
    assert d["zeta33"] == pytest.approx(0.05 * 1.5) and d["k33_factor"] == 1.5


def test_step_scales_and_static_state():
    prm = MODEL.defaults()
    omega_max, harmonics = MODEL.step_scales(prm)
    # fastest mode at the stiffest mesh κ = 1.2
    assert omega_max == pytest.approx(sp.natural_frequencies(prm, 1.2)[-1], rel=1e-12)
    assert 1.26 < omega_max < 1.5 and harmonics == 1
    # static equilibrium: κ f_h = F'm, bearing 1 pushed to −y, bearing 2 to +y by the mesh
    y0 = MODEL.default_initial_state(prm)
    np.testing.assert_allclose(y0, [-0.06 - 0.01, 0, 0.06 + 0.01, 0, 0.06 + 0.01, 0], atol=1e-15)
    p = MODEL.pack(prm)
    np.testing.assert_allclose(_rhs(y0, [1.0, prm["force_mean"]], p, _signs(y0, p)), 0, atol=1e-15)


def test_seed_literal_mesh_equation_ignores_bearings():
    """coupling: seed_literal: the z6 equation has no bearing terms (rhs and Jacobian), the
    bearings are linear (k11 z1), and the bearing switching functions never cross."""
    prm = _params(coupling="seed_literal", error_harmonics=[])
    p = MODEL.pack(prm)
    e = np.array([1.13, 0.02])
    rng = np.random.default_rng(7)
    base = np.array([0.0, 0.0, 0.0, 0.0, 0.09, -0.3])
    ref = _rhs(base, e, p, _signs(base, p))
    for _ in range(10):
        y = base.copy()
        y[:4] = rng.normal(scale=0.3, size=4)
        s = _signs(y, p)
        np.testing.assert_array_equal(s[2:], 1.0)
        dy = _rhs(y, e, p, s)
        assert dy[5] == ref[5] and dy[4] == ref[4]
        assert np.all(_jac(y, e, p, s)[5, :4] == 0.0)
        # z2' = −2ζ11 z2 − 2 μ1 ζh z6 − k11 z1 − μ1 κ f_h(z5) + F'b1 (seed's z2 equation)
        fh = _dz(y[4], 0.06)
        z2 = -2 * 0.02 * y[1] - 2 * 0.25 * 0.05 * y[5] - 0.25 * y[0] - 0.25 * 1.13 * fh
        assert dy[1] == pytest.approx(z2, rel=1e-13, abs=1e-16)
    # the full coupling does see the bearings
    pf = MODEL.pack(_params())
    y = base.copy()
    y[0] = 0.2
    assert _rhs(y, e, pf, _signs(y, pf))[5] != _rhs(base, e, pf, _signs(base, pf))[5]
    assert MODEL.default_initial_state(prm)[0] == pytest.approx(-0.25 * 0.01 / 0.25)


# ------------------------------------------------------------------------------ integrations

# an orbit that crosses all six surfaces (bearings rattle in their clearances, mesh loses
# contact on both flanks)
RATTLE = {
    "omega": 1.0,
    "force_mean": 0.0,
    "force_harmonics": [[0.3, 0.0]],
    "error_harmonics": [[0.02, 0.4]],
    "stiffness_harmonics": [[0.2, 0.3], [0.05, 1.0]],
    "backlash": 0.1,
    "bearing_clearance_1": 0.05,
    "bearing_clearance_2": 0.08,
    "mass_ratio_1": 0.3,
    "mass_ratio_2": 0.2,
    "bearing_stiffness_1": 0.4,
    "bearing_stiffness_2": 0.3,
    "zeta_bearing_1": 0.03,
    "zeta_bearing_2": 0.01,
    "zeta_mesh": 0.04,
}


def _crossings(h, prm) -> np.ndarray:
    b, b1, b2 = prm["backlash"], prm["bearing_clearance_1"], prm["bearing_clearance_2"]
    g = np.stack([h[:, 4] - b, h[:, 4] + b, h[:, 0] - b1, h[:, 0] + b1, h[:, 2] - b2, h[:, 2] + b2])
    return (np.diff(np.sign(g), axis=1) != 0).sum(axis=1)


def test_exponent_sum_is_mean_trace():
    """Σ λ_i = trace of the Jacobian = −2(ζ11 + ζ22 + (1 + μ1 + μ2) ζh) on every branch."""
    prm = _params(**RATTLE)
    res = integrate(
        MODEL,
        MODEL.pack(prm),
        MODEL.period(prm),
        True,
        np.zeros(6),
        steps_per_period=256,
        transient_periods=20,
        periods=100,
        exponents=6,
        history_stride=1,
    )
    assert res.status == 0
    assert np.all(_crossings(res.history, prm) > 50)
    trace = -2 * (0.03 + 0.01 + (1 + 0.3 + 0.2) * 0.04)
    assert res.lyapunov.sum() == pytest.approx(trace, abs=1e-7)


def test_energy_conserved_without_damping_and_forcing():
    """ζ = 0, κh = 1, no loads: E = ½ z2²/μ1 + ½ z4²/μ2 + ½ (z6 − z2 + z4)²
    + (k11/μ1) Φ(z1; b1) + (k22/μ2) Φ(z3; b2) + Φ(z5; b) (energy / (m_c b_c² ω_n²)) stays
    constant through backlash and clearance contacts."""
    prm = _params(**RATTLE)
    prm.update(
        force_harmonics=[],
        error_harmonics=[],
        stiffness_harmonics=[],
        zeta_bearing_1=0.0,
        zeta_bearing_2=0.0,
        zeta_mesh=0.0,
    )
    mu1, mu2, k11, k22 = 0.3, 0.2, 0.4, 0.3
    y0 = np.array([0.0, 0.05, 0.0, -0.06, 0.0, 0.3])
    res = integrate(
        MODEL,
        MODEL.pack(prm),
        MODEL.period(prm),
        True,
        y0,
        steps_per_period=1024,
        transient_periods=0,
        periods=50,
        exponents=6,
        history_stride=1,
    )
    h = np.vstack([y0, res.history])
    assert np.all(_crossings(h, prm) > 30)
    z1, z2, z3, z4, z5, z6 = h.T
    energy = (
        0.5 * z2**2 / mu1
        + 0.5 * z4**2 / mu2
        + 0.5 * (z6 - z2 + z4) ** 2
        + k11 / mu1 * _phi(z1, 0.05)
        + k22 / mu2 * _phi(z3, 0.08)
        + _phi(z5, 0.1)
    )
    assert energy[0] == pytest.approx(0.0312166666666667, rel=1e-12)
    assert np.abs(energy / energy[0] - 1).max() < 1e-9
    assert abs(res.lyapunov.sum()) < 1e-10  # volume preserving


# sbg_mesh's own study values (seed 000 §2) at d3 = 1: stiff mesh forcing, contact loss
SBG_COMMON = {
    "stiffness_harmonics": [[0.2, 0.0]],
    "force_mean": 0.5,
    "force_harmonics": [[2.092, 0.0]],
    "error_harmonics": [[0.01, 0.3]],
    "omega": 1.0,
}


def _sbg(b: float, n: int):
    q = SBG.defaults()
    q.update(SBG_COMMON, zeta=0.05, d3=1.0, backlash=b)
    return integrate(
        SBG,
        SBG.pack(q),
        SBG.period(q),
        True,
        SBG.default_initial_state(q),
        steps_per_period=n,
        transient_periods=300,
        periods=300,
        exponents=2,
        max_poincare=4,
    )


def _spur(b: float, n: int, **over):
    q = _params(**SBG_COMMON)
    q.update(zeta_mesh=0.05, backlash=b, **over)
    return integrate(
        MODEL,
        MODEL.pack(q),
        MODEL.period(q),
        True,
        MODEL.default_initial_state(q),
        steps_per_period=n,
        transient_periods=300,
        periods=300,
        exponents=6,
        max_poincare=4,
    )


def test_immovable_bearings_exact_limit_is_sbg_mesh():
    """μ1 = μ2 = 0 with the bearings at rest in contact under their loads (the bracket R1 − R2
    vanishes): the δ equation is sbg_mesh with d3 = 1; the bearing exponents (−0.5, heavily
    damped) lie below the mesh ones. Backlash sweep, same steps."""
    over = dict(
        mass_ratio_1=0.0,
        mass_ratio_2=0.0,
        zeta_bearing_1=0.5,
        zeta_bearing_2=0.5,
        bearing_load_1=0.1,
        bearing_load_2=-0.1,
    )
    for b in (0.3, 0.6, 0.9, 1.2, 1.5, 1.8):
        r0, r1 = _sbg(b, 256), _spur(b, 256, **over)
        assert r0.status == r1.status == 0
        assert abs(r1.lyapunov[0] - r0.lyapunov[0]) < 1e-3, b
        np.testing.assert_allclose(r1.poincare[:, 0], r0.poincare[:, 0], atol=1e-6)
        np.testing.assert_allclose(r1.lyapunov[:2], r0.lyapunov, atol=1e-3)


def test_stiff_bearings_physical_limit_is_sbg_mesh():
    """μ = 0.25, no bearing clearance, k11 = k22 = K → ∞ (bearing damping ratio 0.04): the
    mesh motion tends to sbg_mesh (d3 = 1) like 1/K."""
    b = 0.3
    r0 = _sbg(b, 2048)
    diffs = []
    for K in (1e3, 1e4):
        z = 0.04 * math.sqrt(K)
        r1 = _spur(
            b,
            2048,
            bearing_stiffness_1=K,
            bearing_stiffness_2=K,
            zeta_bearing_1=z,
            zeta_bearing_2=z,
            bearing_clearance_1=0.0,
            bearing_clearance_2=0.0,
        )
        assert r1.status == 0
        diffs.append(np.abs(r1.poincare[:, 0] - r0.poincare[:, 0]).max())
        lle_diff = abs(r1.lyapunov[0] - r0.lyapunov[0])
    assert lle_diff < 1e-3
    assert diffs[1] < 0.02 and 7 < diffs[0] / diffs[1] < 13
