"""Model level: the resolved 8-DOF spiral bevel pair of seed 000 §1.3 (gearsweep.models.sbg_8dof).

References are built here from the DIMENSIONAL 8-DOF equations (seed 000 §1.3 with the
resolutions of MODELS.md §1.4: c_i := d_i, +d3 rp θp), assembled in plain numpy, never from
the model's own matrices.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from gearsweep.models import get_model
from gearsweep.models import sbg_8dof as s8
from gearsweep.solvers.point import integrate

MODEL = get_model("sbg_8dof")
MESH = get_model("sbg_mesh")
PHYS = {p.name: p.default for p in MODEL.physical.parameters}


def _cosines(alpha_deg, beta_deg, delta_deg):
    a, b, d = map(math.radians, (alpha_deg, beta_deg, delta_deg))
    return (
        math.sin(a) * math.cos(d) + math.cos(a) * math.sin(b) * math.sin(d),
        math.sin(a) * math.sin(d) - math.cos(a) * math.sin(b) * math.cos(d),
        math.cos(a) * math.cos(b),
    )


def _lambda_gradient(phys):
    """∂λn/∂q for q = [Xp, Yp, Zp, θp, Xg, Yg, Zg, θg] (MODELS.md §1.4 item 2)."""
    d1, d2, d3 = _cosines(
        phys["pressure_angle_deg"], phys["spiral_angle_deg"], phys["pitch_angle_deg"]
    )
    rp, rg = phys["pinion_radius"], phys["gear_radius"]
    return np.array([d1, -d2, -d3, d3 * rp, -d1, d2, d3, d3 * rg]), (d1, d2, d3)


def _mass_stiffness(phys):
    """Dimensional M, K (8 x 8) of the linear system in contact at k_m."""
    mp, mg = phys["pinion_mass"], phys["gear_mass"]
    M = np.diag([mp, mp, mp, phys["pinion_inertia"], mg, mg, mg, phys["gear_inertia"]])
    kb = [phys[f"bearing_stiffness_{t}"] for t in s8.TRANSLATIONS]
    K = np.diag(kb[:3] + [0.0] + kb[3:] + [0.0])
    grad, _ = _lambda_gradient(phys)
    return M, K + phys["mesh_stiffness"] * np.outer(grad, grad)


def _omega_n(phys):
    jp, jg = phys["pinion_inertia"], phys["gear_inertia"]
    rp, rg = phys["pinion_radius"], phys["gear_radius"]
    me = jp * jg / (rp**2 * jg + rg**2 * jp)
    return math.sqrt(phys["mesh_stiffness"] / me), me


def _params(phys=None, **over):
    prm = MODEL.defaults()
    prm.update(s8.from_physical(PHYS if phys is None else phys))
    prm.update(over)
    return prm


def _jac(y, e, p, s):
    jac = np.empty((14, 14))
    s8.jacobian(np.asarray(y, float), np.asarray(e, float), p, np.asarray(s, float), jac)
    return jac


# ----------------------------------------------------------------------- geometry, algebra


@pytest.mark.parametrize("angles", [(20.0, 35.0, 14.036243), (14.5, 0.0, 30.0), (25.0, 50.0, 60.0)])
def test_direction_cosines_unit_and_forces_from_potential(angles):
    """|d| = 1, and −∂(½ k f(λn)²)/∂q gives the seed's F on the pinion, −F on the gear and the
    torques −Fz rp, −Fz rg (seed 000 §1.2–1.3) for Fn = k f."""
    phys = dict(PHYS, pressure_angle_deg=angles[0], spiral_angle_deg=angles[1])
    phys["pitch_angle_deg"] = angles[2]
    grad, (d1, d2, d3) = _lambda_gradient(phys)
    assert d1 * d1 + d2 * d2 + d3 * d3 == pytest.approx(1.0, abs=1e-15)
    assert s8.direction_cosines(_params(phys)) == pytest.approx((d1, d2, d3), abs=1e-15)
    fn = 3.7  # k f(λn)
    forces = -fn * grad
    fx, fy, fz = -d1 * fn, d2 * fn, d3 * fn
    rp, rg = phys["pinion_radius"], phys["gear_radius"]
    expected = [fx, fy, fz, -fz * rp, -fx, -fy, -fz, -fz * rg]
    np.testing.assert_allclose(forces, expected, rtol=1e-14, atol=1e-14)


def test_documented_default_numbers():
    """MODELS.md §1.7: d = (0.4625, −0.4399, 0.7698), m_p 0.577 kg, m_g 6.42 kg, m_e 0.265 kg,
    ω_n = 4.76e4 rad/s; defaults are the conversion of the documented physical defaults."""
    d = s8.direction_cosines(MODEL.defaults())
    np.testing.assert_allclose(d, (0.4625, -0.4399, 0.7698), atol=5e-5)
    assert PHYS["pinion_mass"] == pytest.approx(0.577, abs=1e-3)
    assert PHYS["gear_mass"] == pytest.approx(6.42, abs=1e-2)
    wn, me = _omega_n(PHYS)
    assert me == pytest.approx(0.265, abs=1e-3)
    assert wn == pytest.approx(4.76e4, rel=1e-3)
    conv = s8.from_physical(PHYS)
    defaults = MODEL.defaults()
    for k, v in conv.items():
        if k == "force_harmonics":
            np.testing.assert_allclose(v, defaults[k], rtol=1e-12)
        else:
            assert v == pytest.approx(defaults[k], rel=1e-12), k
    assert conv["force_mean"] == pytest.approx(0.5, rel=1e-12)
    assert conv["backlash"] == pytest.approx(0.9, rel=1e-12)
    # κ = k_b / (m ω_n²) and ρp + ρg = 1 with ρg = m_e rg² / Jg
    assert conv["kappa_zg"] == pytest.approx(5e8 / (PHYS["gear_mass"] * wn**2), rel=1e-12)
    rho_g = me * PHYS["gear_radius"] ** 2 / PHYS["gear_inertia"]
    assert conv["inertia_share_pinion"] + rho_g == pytest.approx(1.0, abs=1e-14)


@pytest.mark.parametrize("fluct", ["pinion", "mesh"])
def test_rhs_equals_dimensional_8dof(fluct):
    """The model's field equals the dimensional seed equations (resolved), made dimensionless:
    random state, unequal bearings and damping, error harmonics, a gear load off balance."""
    rng = np.random.default_rng(7)
    phys = dict(PHYS)
    for t in s8.TRANSLATIONS:
        phys[f"bearing_stiffness_{t}"] = rng.uniform(1e8, 1e9)
        phys[f"bearing_damping_ratio_{t}"] = rng.uniform(0.0, 0.05)
    wn, me = _omega_n(phys)
    bc = phys["characteristic_length"]
    rp, rg = phys["pinion_radius"], phys["gear_radius"]
    eh = [[0.03, 0.4], [0.01, -1.0]]  # ē in b_c
    prm = _params(
        phys,
        load_fluctuation=fluct,
        gear_load=0.43,
        error_harmonics=eh,
        stiffness_harmonics=[[0.2, 0.3], [0.05, 1.0]],
        omega=1.3,
    )
    p = MODEL.pack(prm)
    M, _ = _mass_stiffness(phys)
    grad, (d1, d2, d3) = _lambda_gradient(phys)
    w, wf = 1.3 * wn, 1.3 * wn  # Ω_h, Ω_F
    km, kb = phys["mesh_stiffness"], [phys[f"bearing_stiffness_{t}"] for t in s8.TRANSLATIONS]
    mass = [phys["pinion_mass"]] * 3 + [phys["gear_mass"]] * 3
    cb = [
        2 * mass[i] * wn * phys[f"bearing_damping_ratio_{t}"] for i, t in enumerate(s8.TRANSLATIONS)
    ]
    ch = 2 * me * wn * phys["mesh_damping_ratio"]
    tpm, tpv = phys["mean_torque"], phys["torque_amplitude"]
    tg_mean = 0.43 * rg * me * bc * wn**2
    for _ in range(4):
        t = rng.uniform(0.0, 1e-3)
        q = rng.normal(scale=bc, size=8)
        qd = rng.normal(scale=bc * wn, size=8)
        en = sum(a * bc * math.cos(r * w * t + ph) for r, (a, ph) in enumerate(eh, 1))
        en_d = sum(-a * bc * r * w * math.sin(r * w * t + ph) for r, (a, ph) in enumerate(eh, 1))
        en_dd = sum(
            -a * bc * (r * w) ** 2 * math.cos(r * w * t + ph) for r, (a, ph) in enumerate(eh, 1)
        )
        lam = grad @ q - en
        lam_d = grad @ qd - en_d
        for b in (0.9, 0.0, 2.5):
            bm = b * bc
            f = lam - bm if lam > bm else (lam + bm if lam < -bm else 0.0)
            kh = km * (1 + 0.2 * math.cos(w * t + 0.3) + 0.05 * math.cos(2 * w * t + 1.0))
            fn = kh * f + ch * lam_d
            tpvt = tpv * math.cos(wf * t)
            tp = tpm + tpvt
            tg = tg_mean + (tpvt * rg / rp if fluct == "mesh" else 0.0)
            lin = np.array(
                [-cb[i] * qd[j] - kb[i] * q[j] for i, j in enumerate((0, 1, 2, 4, 5, 6))]
            )
            gen = -fn * grad  # mesh forces and torques
            rhs_dim = gen.copy()
            rhs_dim[[0, 1, 2, 4, 5, 6]] += lin
            rhs_dim[3] += tp
            rhs_dim[7] += tg
            qdd = rhs_dim / np.diag(M)
            lam_dd = grad @ qdd - en_dd
            # dimensionless state and expected derivative
            trans = [0, 1, 2, 4, 5, 6]
            y = np.concatenate(
                [q[trans] / bc, [lam / bc], qd[trans] / (bc * wn), [lam_d / (bc * wn)]]
            )
            expected = np.concatenate([y[7:], qdd[trans] / (bc * wn**2), [lam_dd / (bc * wn**2)]])
            pb = p.copy()
            pb[s8._B] = b
            g = np.empty(2)
            s8.switching(0.0, y, pb, g)
            s = np.where(g >= 0.0, 1.0, -1.0)
            e = np.empty(3)
            s8.excitation(t * wn, pb, e)
            dy = np.empty(14)
            s8.rhs(y, e, pb, s, dy)
            np.testing.assert_allclose(dy, expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())


# ---------------------------------------------------------------------- linear mean system


@pytest.mark.parametrize("kb", [1e8, 5e8, 1e9])
def test_natural_frequencies_vs_dimensional_eigenproblem(kb):
    """Model Jacobian in contact (ζ = 0, κh = 1) against sqrt(eig(M⁻¹K)) of the dimensional
    8-DOF system, rigid-rotation zero mode dropped."""
    phys = dict(PHYS)
    phys.update({f"bearing_stiffness_{t}": kb for t in s8.TRANSLATIONS})
    phys.update({f"bearing_damping_ratio_{t}": 0.0 for t in s8.TRANSLATIONS})
    phys["mesh_damping_ratio"] = 0.0
    prm = _params(phys, stiffness_harmonics=[])
    p = MODEL.pack(prm)
    jac = _jac(np.zeros(14), [1.0, 0.0, 0.0], p, [1.0, 1.0])
    ev = np.linalg.eigvals(jac)
    assert np.abs(ev.real).max() < 1e-12
    model_w = np.sort(np.abs(ev.imag))[::2]
    M, K = _mass_stiffness(phys)
    wn, _ = _omega_n(phys)
    ref = np.sort(np.sqrt(np.abs(np.linalg.eigvals(np.linalg.solve(M, K)).real)))
    assert ref[0] < 1e-6 * ref[-1]  # the rigid rotation
    np.testing.assert_allclose(model_w, ref[1:] / wn, rtol=1e-9)
    np.testing.assert_allclose(s8.natural_frequencies(prm), ref[1:] / wn, rtol=1e-9)
    table = {  # MODELS.md §1.8 (3 digits)
        1e8: [0.080, 0.083, 0.083, 0.208, 0.277, 0.277, 1.061],
        5e8: [0.179, 0.185, 0.185, 0.436, 0.618, 0.618, 1.135],
        1e9: [0.252, 0.262, 0.262, 0.564, 0.874, 0.874, 1.243],
    }[kb]
    np.testing.assert_allclose(model_w, table, atol=6e-4)


def test_step_scales_fastest_mode_at_stiffest_mesh():
    prm = MODEL.defaults()
    w_max, order = MODEL.step_scales(prm)
    phys = dict(PHYS, mesh_stiffness=PHYS["mesh_stiffness"] * 1.2)  # κh max = 1 + ε
    M, K = _mass_stiffness(phys)
    wn, _ = _omega_n(PHYS)
    ref = np.sqrt(np.abs(np.linalg.eigvals(np.linalg.solve(M, K)).real)).max() / wn
    assert w_max == pytest.approx(ref, rel=1e-9)
    assert order == 1


def test_static_equilibrium_is_a_rest_point():
    """default_initial_state: rhs = 0 at constant mean stiffness and mean load, in contact."""
    for fluct, fg in (("pinion", None), ("mesh", 0.3)):
        prm = MODEL.defaults()
        prm.update(load_fluctuation=fluct, gear_load=fg, stiffness_harmonics=[])
        p = MODEL.pack(prm)
        y = MODEL.default_initial_state(prm)
        assert y[6] > prm["backlash"]
        rho = prm["inertia_share_pinion"]
        w0 = rho * 0.5 + (1 - rho) * (0.5 if fg is None else fg)
        dy = np.empty(14)
        s8.rhs(y, np.array([1.0, w0, 0.0]), p, np.array([1.0, 1.0]), dy)
        np.testing.assert_allclose(dy, 0.0, atol=1e-14)


# ------------------------------------------------------------------------ kernel-level checks


@pytest.mark.slow  # the only user of the 14-tangent kernel in the suite (a ~30 s compile)
def test_exponent_sum_equals_jacobian_trace():
    """Sum of all 14 exponents = −2 Σ ζ_ij − 2 ζh (μp + μg + d3²), constant (never gated), with
    contact lost and regained during the run."""
    prm = MODEL.defaults()
    prm["zeta_xg"] = 0.045
    prm["zeta_yp"] = 0.021
    p = MODEL.pack(prm)
    res = integrate(
        MODEL, p, MODEL.period(prm), True, MODEL.default_initial_state(prm),
        steps_per_period=128, transient_periods=5, periods=40, exponents=14, rms=False,
    )  # fmt: skip
    assert res.status == 0 and res.n_events_analysed > 20
    zeta_b = sum(prm[f"zeta_{t}"] for t in s8.TRANSLATIONS)
    d3 = s8.direction_cosines(prm)[2]
    trace = -2 * zeta_b - 2 * prm["zeta"] * (
        prm["mass_ratio_pinion"] + prm["mass_ratio_gear"] + d3 * d3
    )
    assert res.lyapunov.sum() == pytest.approx(trace, abs=1e-6)


def _energy(y, prm):
    """Dimensionless energy / (m_e b_c² ω_n²): Σ (x'² + κ x²)/(2μ) + w'²/2 + κh f(λ)²/2
    (rigid rotation removed: its momentum is conserved without torques), w' from λ'."""
    g, mu, kappa, _ = s8.coupling(prm)
    d3 = g[5]
    q, v = y[:, :6], y[:, 7:13]
    lam, lam_d = y[:, 6], y[:, 13]
    b = prm["backlash"]
    f = np.where(lam > b, lam - b, np.where(lam < -b, lam + b, 0.0))
    w_d = (lam_d - v @ g) / d3
    return 0.5 * ((v**2 + kappa * q**2) / mu).sum(axis=1) + 0.5 * w_d**2 + 0.5 * f**2


def test_energy_conserved_through_backlash_contacts():
    prm = MODEL.defaults()
    prm.update({f"zeta_{t}": 0.0 for t in s8.TRANSLATIONS})
    prm.update(zeta=0.0, stiffness_harmonics=[], force_mean=0.0, force_harmonics=[], backlash=0.7)
    p = MODEL.pack(prm)
    y0 = np.zeros(14)
    y0[:6] = [0.1, -0.2, 0.05, 0.3, 0.0, -0.1]
    y0[6] = 2.5
    y0[7:13] = [0.0, 0.1, -0.05, 0.02, 0.0, 0.1]
    T = MODEL.period(prm)
    res = integrate(
        MODEL, p, T, True, y0, steps_per_period=512, transient_periods=0, periods=40,
        exponents=1, history_stride=16, rms=False,
    )  # fmt: skip
    assert res.status == 0
    lam = res.history[:, 6]
    assert lam.max() > 0.7 and lam.min() < -0.7 and res.n_events > 40  # both flanks, often
    e = _energy(res.history, prm)
    e0 = _energy(y0[None, :], prm)[0]
    assert np.abs(e / e0 - 1).max() < 1e-7


# ------------------------------------------------------------------- rigid-bearing limit


def _rigid_pair(b, fluct="pinion"):
    """The 8-DOF model with k_ij = 1e6 k_m (κ_ij = 1e6 μ_j) and the sbg_mesh parameters it
    reduces to: d3 → d3², fm → d3 fm, fv → d3 ρp fv (pinion) or d3 fv (mesh)."""
    prm = MODEL.defaults()
    for t in s8.TRANSLATIONS:
        prm[f"kappa_{t}"] = 1e6 * prm["mass_ratio_pinion" if t[1] == "p" else "mass_ratio_gear"]
    prm.update(backlash=b, load_fluctuation=fluct)
    d3 = s8.direction_cosines(prm)[2]
    share = prm["inertia_share_pinion"] if fluct == "pinion" else 1.0
    red = MESH.defaults()
    red.update(
        d3=d3 * d3,
        zeta=prm["zeta"],
        force_mean=d3 * prm["force_mean"],
        force_harmonics=[[d3 * share * a, ph] for a, ph in prm["force_harmonics"]],
        stiffness_harmonics=prm["stiffness_harmonics"],
        backlash=b,
    )
    return prm, red


@pytest.mark.parametrize(("b", "fluct"), [(0.4, "pinion"), (1.2, "mesh"), (1.8, "pinion")])
def test_rigid_bearing_limit_matches_sbg_mesh(b, fluct):
    """LLE within 1e-3 and the stroboscopic λ close (the translations are ~1e-6 b_c)."""
    prm, red = _rigid_pair(b, fluct)
    w_max, _ = MODEL.step_scales(prm)
    n = 2048
    assert 2 * math.pi / n * w_max <= 2.5
    out = []
    for model, par, steps in ((MODEL, prm, n), (MESH, red, 256)):
        res = integrate(
            model, model.pack(par), model.period(par), True, model.default_initial_state(par),
            steps_per_period=steps, transient_periods=60, periods=300, max_poincare=20,
        )  # fmt: skip
        assert res.status == 0
        out.append(res)
    assert out[0].lyapunov[0] == pytest.approx(out[1].lyapunov[0], abs=1e-3)
    np.testing.assert_allclose(out[0].poincare[:, 0], out[1].poincare[:, 0], atol=1e-3)


def _run_check_pair(tmp_path, overrides):
    """Run configs/checks/sbg_8dof_rigid.yaml and its reduced twin with ``overrides``; the
    LLE per point of both (configs/checks/compare_lle.py compares the stores the same way)."""
    from pathlib import Path

    from gearsweep.config import load_study
    from gearsweep.runner import run_study
    from gearsweep.store import open_store

    checks = Path(__file__).resolve().parent.parent / "configs" / "checks"
    out = []
    for name in ("sbg_8dof_rigid", "sbg_8dof_rigid_reduced"):
        study = load_study(checks / f"{name}.yaml", overrides)
        report = run_study(study, tmp_path / f"{name}.h5", jobs=2, quiet=True, auto_jobs=False)
        assert report.exit_code == 0
        with open_store(report.store) as store:
            (line,) = store.lines()
            out.append((line.values.copy(), line.lle.copy(), line.motion.copy()))
    return out


def test_check_configs_agree_on_a_coarse_grid(tmp_path):
    """The two exact-check study files themselves (bearings 1e6 × km on the 8-DOF model, and
    the sbg_mesh study that limit reduces to): same values, LLE within 1e-3, same motion, on
    5 of their backlash values with shorter runs."""
    (b8, lle8, m8), (br, ller, mr) = _run_check_pair(
        tmp_path,
        [
            "sweep.values={start: 0.2, stop: 2.0, num: 5}",
            "solver.transient_periods=300",
            "solver.periods=500",
        ],
    )
    np.testing.assert_array_equal(b8, br)
    assert np.all(np.isfinite(lle8)) and np.all(np.isfinite(ller))
    assert np.max(np.abs(lle8 - ller)) < 1e-3
    np.testing.assert_array_equal(m8, mr)


@pytest.mark.slow
def test_check_configs_agree_everywhere(tmp_path):
    """The full check: 37 values of b in [0.2, 2.0], 500 + 2000 periods (about 2.5 min on 2
    cores): LLE curves within 1e-3 at every point (measured: max 1.8e-4 at b = 1.90)."""
    (b8, lle8, _), (br, ller, _) = _run_check_pair(tmp_path, [])
    assert b8.size == 37
    np.testing.assert_array_equal(b8, br)
    assert np.max(np.abs(lle8 - ller)) < 1e-3
