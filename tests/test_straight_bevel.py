"""Model level: the straight bevel pair with friction of seed 001 (straight_bevel_7dof).

The references are built here from the DIMENSIONAL equations (seed 001 §2 with the resolutions
of MODELS.md §2.5: direction cosines from the force components, x_n as a coordinate, the
consistent z projection, disks' inertias, Tredgold virtual gears for the friction arms), in
plain numpy and with the geometry recomputed here, never from the model's own matrices.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from gearsweep.models import get_model
from gearsweep.models import straight_bevel_7dof as sb
from gearsweep.solvers.point import integrate

MODEL = get_model("straight_bevel_7dof")
MESH = get_model("sbg_mesh")
PHYS = {p.name: p.default for p in MODEL.physical.parameters}


def _params(**over) -> dict:
    prm = MODEL.defaults()
    prm.update(over)
    return prm


def _run(prm, model=MODEL, y0=None, **kw):
    kw.setdefault("steps_per_period", 128)
    kw.setdefault("transient_periods", 300)
    kw.setdefault("periods", 300)
    y0 = model.default_initial_state(prm) if y0 is None else y0
    return integrate(model, model.pack(prm), model.period(prm), True, y0, **kw)


# --------------------------------------------------------------------- geometry and numbers


def test_direction_cosines_are_the_seed_force_components():
    a = sb.direction_cosines(_params())
    np.testing.assert_allclose(a, [0.9063, 0.2240, 0.3584, 0.4226, 0.4803, 0.7686], atol=1e-4)
    assert abs(np.sum(a[:3] ** 2) - 1.0) < 1e-15
    assert abs(np.sum(a[3:] ** 2) - 1.0) < 1e-15


def _virtual_gears(phys):
    """Tredgold virtual spur gears at the mean cone, recomputed from the textbook formulas."""
    m, z1, z2 = phys["module"], phys["teeth_pinion"], phys["teeth_gear"]
    d1 = math.radians(phys["pitch_angle_deg"])
    d2 = math.radians(phys["shaft_angle_deg"]) - d1
    an = math.radians(phys["pressure_angle_deg"])
    re = m * z1 / 2 / math.sin(d1)  # outer cone distance
    mm = m * (1 - phys["face_width"] / 2 / re)
    rv = [mm * z1 / 2 / math.cos(d1), mm * z2 / 2 / math.cos(d2)]
    rb = [r * math.cos(an) for r in rv]
    ra = [r + mm for r in rv]
    approach = math.sqrt(ra[1] ** 2 - rb[1] ** 2) - rv[1] * math.sin(an)
    recess = math.sqrt(ra[0] ** 2 - rb[0] ** 2) - rv[0] * math.sin(an)
    pb = math.pi * mm * math.cos(an)
    return {
        "mm": mm,
        "rv": rv,
        "zv": [z1 / math.cos(d1), z2 / math.cos(d2)],
        "pb": pb,
        "ratio": (approach + recess) / pb,
        "sA": rb[0] * math.tan(an) - approach,  # start of contact from the pinion's tangency
        "phiP": approach / pb,  # the pitch point is reached after the approach path
        "L": (rb[0] + rb[1]) * math.tan(an),
        "R": [mm * z1 / 2, mm * z2 / 2],
        "delta": [d1, d2],
    }


def test_mesh_geometry_matches_the_documented_numbers():
    """MODELS.md §2.5 item 6: m_m 3.470 mm, z_v 14.15/33.97, r_v 24.55/58.93 mm, p_b 9.88 mm,
    contact ratio 1.42, s_A 3.01 mm, pitch point at phase 0.745."""
    geo = sb.mesh_geometry(PHYS)
    ref = _virtual_gears(PHYS)
    assert abs(geo["mean_module"] - 3.470e-3) < 1e-6
    np.testing.assert_allclose(ref["zv"], [14.15, 33.97], atol=0.01)
    np.testing.assert_allclose(
        [geo["virtual_radius_pinion"], geo["virtual_radius_gear"]],
        [24.55e-3, 58.93e-3],
        atol=1e-5,
    )
    assert abs(geo["base_pitch"] - 9.88e-3) < 1e-5
    assert abs(geo["contact_ratio"] - 1.42) < 0.005
    assert abs(geo["contact_start"] - 3.01e-3) < 1e-5
    assert abs(geo["pitch_point_phase"] - 0.745) < 0.001
    # the same from the approach and recess paths
    assert abs(geo["contact_ratio"] - ref["ratio"]) < 1e-12
    assert abs(geo["pitch_point_phase"] - ref["phiP"]) < 1e-12
    assert abs(geo["contact_start"] - ref["sA"]) < 1e-15


def test_documented_default_numbers():
    """MODELS.md §2.5 items 8–9: disks of 0.214/0.481 kg, M_e 0.148 kg, ω_n 8.22e4 rad/s,
    f_g 0.0665, f_e 0.0296, k_1x 0.346, k_2x 0.154; static force 0.106 (10.6 kN)."""
    prm = _params()
    ref = _virtual_gears(PHYS)
    m1 = 7850 * math.pi * ref["R"][0] ** 2 * 0.02
    m2 = 7850 * math.pi * ref["R"][1] ** 2 * 0.02
    me = m1 * m2 / (m1 + m2)
    assert abs(m1 - 0.214) < 5e-4 and abs(m2 - 0.481) < 5e-4 and abs(me - 0.148) < 5e-4
    wn = math.sqrt(1e9 / me)
    assert abs(wn - 8.22e4) < 50
    assert abs(prm["mass_ratio_pinion"] - me / m1) < 1e-12
    assert abs(prm["force_pinion"] - 0.0665) < 1e-4
    assert abs(prm["force_gear"] - 0.0296) < 1e-4
    assert abs(prm["kappa_x1"] - 0.346) < 1e-3 and abs(prm["kappa_x2"] - 0.154) < 1e-3
    assert abs(prm["eta"] - 2.0) < 1e-12 and abs(prm["torque_factor"] - 2.0) < 1e-12
    # static normal force = the force that carries T_g on the pinion's mean radius
    fn = sb.static_mesh_force(prm) * me * wn**2 * 1e-4
    a1 = math.cos(math.radians(25.0))
    assert abs(fn - 200.0 / (a1 * ref["R"][0])) < 1e-6 * fn
    assert abs(sb.static_mesh_force(prm) - 0.106) < 5e-4


def test_linear_frequencies_real_for_both_z_projections():
    """MODELS.md §2.8: fastest frequency 1.66 (consistent) and 1.58 (seed's −a3) at the mean
    stiffness; both spectra real (the consistent one from a symmetric form)."""
    for variant, fastest in (("consistent", 1.66), ("seed_literal", 1.58)):
        prm = _params(z_projection=variant)
        lam = np.linalg.eigvals(sb.stiffness_matrix(prm, 1.0))
        assert np.all(np.abs(lam.imag) < 1e-12) and np.all(lam.real > 0)
        assert abs(math.sqrt(lam.real.max()) - fastest) < 0.005, variant


# ------------------------------------------------------------------ the equations themselves


def _dimensional_accelerations(phys, q, qd, t, lam, theta):
    """Accelerations of the dimensional model (8 coordinates X1 Y1 Z1 θ1 X2 Y2 Z2 θ2) and
    Ẍ_n, with friction sign ``lam`` and mesh phase ``theta`` (SI units)."""
    ref = _virtual_gears(phys)
    R1, R2 = ref["R"]
    rho, th = phys["density"], phys["disk_thickness"]
    m1, m2 = rho * math.pi * R1**2 * th, rho * math.pi * R2**2 * th
    i1, i2 = m1 * R1**2 / 2, m2 * R2**2 / 2
    me = m1 * m2 / (m1 + m2)
    km = phys["mesh_stiffness"]
    wn = math.sqrt(km / me)
    an, d1 = math.radians(phys["pressure_angle_deg"]), math.radians(phys["pitch_angle_deg"])
    a = [
        math.cos(an),
        math.sin(an) * math.sin(d1),
        math.sin(an) * math.cos(d1),
        math.sin(an),
        math.cos(an) * math.sin(d1),
        math.cos(an) * math.cos(d1),
    ]
    om = 1.0 * wn  # Ω for the dimensionless ω = 1 of the test
    bc = phys["characteristic_length"]
    kn = km * (1 + phys["stiffness_amplitude"] * math.cos(om * t))
    E = phys["error_amplitude"] * math.cos(om * t)
    Ed = -phys["error_amplitude"] * om * math.sin(om * t)
    Edd = -phys["error_amplitude"] * om**2 * math.cos(om * t)
    cn = 2 * phys["mesh_damping_ratio"] * math.sqrt(km * me)
    X1, Y1, Z1, T1, X2, Y2, Z2, T2 = q
    Xn = a[0] * (X1 - X2) + a[1] * (Y1 - Y2) + a[2] * (Z1 - Z2) + a[0] * (R1 * T1 + R2 * T2) - E
    Xnd = (
        a[0] * (qd[0] - qd[4])
        + a[1] * (qd[1] - qd[5])
        + a[2] * (qd[2] - qd[6])
        + a[0] * (R1 * qd[3] + R2 * qd[7])
        - Ed
    )
    B = phys["half_backlash"]
    fb = Xn - B if Xn > B else (Xn + B if Xn < -B else 0.0)
    Fn = kn * fb + cn * Xnd
    mu = phys["friction_coefficient"]
    Ff = lam * mu * Fn
    kb, Bj = phys["bearing_stiffness"], phys["bearing_clearance"]

    def fc(x):
        return x - Bj if x > Bj else (x + Bj if x < -Bj else 0.0)

    acc = np.zeros(8)
    for j, (idx, m) in enumerate(((0, m1), (1, m1), (2, m1))):
        cb = 2 * phys["bearing_damping_ratio"] * math.sqrt(kb * m)
        acc[idx] = (-cb * qd[idx] - kb * fc(q[idx]) - Fn * a[j] + Ff * a[3 + j]) / m
    for j, (idx, m) in enumerate(((4, m2), (5, m2), (6, m2))):
        cb = 2 * phys["bearing_damping_ratio"] * math.sqrt(kb * m)
        acc[idx] = (-cb * qd[idx] - kb * fc(q[idx]) + Fn * a[j] - Ff * a[3 + j]) / m
    # friction arms on the virtual gears, projected on the real axes
    S1 = ref["sA"] + ref["pb"] * theta
    S2 = ref["L"] - S1
    Tg = phys["input_torque"]
    Te = Tg * phys["teeth_gear"] / phys["teeth_pinion"]
    acc[3] = (Tg - a[0] * R1 * Fn - Ff * a[3] * S1 * math.cos(ref["delta"][0])) / i1
    acc[7] = (Te - a[0] * R2 * Fn - Ff * a[3] * S2 * math.cos(ref["delta"][1])) / i2
    xnn = (
        a[0] * (acc[0] - acc[4])
        + a[1] * (acc[1] - acc[5])
        + a[2] * (acc[2] - acc[6])
        + a[0] * (R1 * acc[3] + R2 * acc[7])
        - Edd
    )
    return acc, Xn, Xnd, xnn, wn, bc


@pytest.mark.parametrize("lam", [1.0, -1.0])
def test_rhs_equals_the_dimensional_model(lam):
    """At random states in and out of contact and of the clearances, on both friction branches,
    the dimensionless right-hand side equals the dimensional accelerations / (b_c ω_n²)."""
    prm = _params(omega=1.0)
    p = MODEL.pack(prm)
    rng = np.random.default_rng(11)
    for _ in range(20):
        q = rng.normal(scale=1.5e-4, size=8)
        q[3] /= 0.02
        q[7] /= 0.03
        qd = rng.normal(scale=1.5e-4 * 8e4, size=8)
        qd[3] /= 0.02
        qd[7] /= 0.03
        # a phase on the friction branch's own side of the pitch point
        phip = prm["pitch_point_phase"]
        theta = rng.uniform(0.01, phip - 0.01) if lam > 0 else rng.uniform(phip + 0.01, 0.99)
        wn0 = _dimensional_accelerations(PHYS, q, qd, 0.0, lam, 0.0)[4]
        acc, Xn, Xnd, xnn, wn, bc = _dimensional_accelerations(
            PHYS, q, qd, theta * 2 * math.pi / wn0, lam, theta
        )
        tau = theta * 2 * math.pi  # ω = 1: τ = 2π θ
        y = np.zeros(14)
        trans = [0, 1, 2, 4, 5, 6]
        y[:6] = q[trans] / bc
        y[6] = Xn / bc
        y[7:13] = qd[trans] / (bc * wn)
        y[13] = Xnd / (bc * wn)
        e = np.empty(3)
        sb.excitation(tau, p, e)
        g = np.empty(16)
        sb.switching(tau, y, p, g)
        s = np.where(g >= 0, 1.0, -1.0)
        # kinematic λ is the sign of the mesh-phase surface
        assert s[14] == lam
        dy = np.empty(14)
        sb.rhs(y, e, p, s, dy)
        scale = bc * wn**2
        np.testing.assert_allclose(dy[7:13], acc[trans] / scale, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(dy[13], xnn / scale, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(dy[:7], y[7:], rtol=0, atol=0)


def test_phase_surface_zeros_and_gradient():
    """g14 vanishes at the tooth change (θ = 0) and at the pitch point (θ = φP), is positive
    on the approach side; ∂g14/∂τ matches central differences; no state gradient."""
    prm = _params(omega=1.3)
    p = MODEL.pack(prm)
    T = MODEL.period(prm)
    phip = prm["pitch_point_phase"]
    y = MODEL.default_initial_state(prm)
    g = np.empty(16)
    for theta, sign in ((0.3 * phip, 1), (0.9 * phip, 1), (phip + 0.1, -1), (0.99, -1)):
        sb.switching(theta * T + 5 * T, y, p, g)
        assert np.sign(g[14]) == sign
    for theta in (0.0, phip):
        sb.switching(theta * T, y, p, g)
        assert abs(g[14]) < 1e-12
    grad = np.empty(15)
    tau = 0.37 * T
    sb.switching_gradient(tau, y, p, 14, grad)
    gp, gm = np.empty(16), np.empty(16)
    sb.switching(tau + 1e-6, y, p, gp)
    sb.switching(tau - 1e-6, y, p, gm)
    assert np.all(grad[:14] == 0.0)
    assert abs(grad[14] - (gp[14] - gm[14]) / 2e-6) < 1e-7


def test_friction_arm_stays_on_its_tooth_across_the_tooth_change():
    """γ(θ) on the approach branch just past a located tooth change is γ0 (not γ0 + γ1), on the
    recess branch just before it γ0 + γ1 (the engine's stages may see either side of θ = 0)."""
    prm = _params(omega=1.0)
    p = MODEL.pack(prm)
    y = MODEL.default_initial_state(prm)
    T = MODEL.period(prm)
    s = np.ones(16)
    e = np.empty(3)
    dy_end, dy_start = np.empty(14), np.empty(14)
    s[14] = -1.0  # recess: the old tooth at the end of its contact
    sb.excitation(T * (1 + 1e-13), p, e)  # a rounding error past the change
    sb.rhs(y, e, p, s, dy_end)
    sb.excitation(T * (1 - 1e-13), p, e)
    dy_ref = np.empty(14)
    sb.rhs(y, e, p, s, dy_ref)
    np.testing.assert_allclose(dy_end, dy_ref, rtol=1e-9)
    s[14] = 1.0  # approach: the new tooth
    sb.excitation(T * (1 - 1e-13), p, e)
    sb.rhs(y, e, p, s, dy_start)
    sb.excitation(T * (1 + 1e-13), p, e)
    sb.rhs(y, e, p, s, dy_ref)
    np.testing.assert_allclose(dy_start, dy_ref, rtol=1e-9)
    assert abs(dy_start[13] - dy_end[13]) > 1e-4  # the two teeth differ


# ------------------------------------------------------------------------- integrated checks


def _rigid(prm, factor=1e4):
    """Bearings ``factor`` × stiffer, their damping ratio kept, no clearance."""
    out = dict(prm)
    for t in sb.TRANSLATIONS:
        out[f"kappa_{t}"] = prm[f"kappa_{t}"] * factor
        out[f"zeta_{t}"] = prm[f"zeta_{t}"] * math.sqrt(factor)
        out[f"clearance_{t}"] = 0.0
    return out


def _reduced(prm):
    """sbg_mesh parameters of the rigid frictionless limit (MODELS.md §2.7 test 1)."""
    a1 = sb.direction_cosines(prm)[0]
    return {
        **MESH.defaults(),
        "d3": prm["eta"] * a1 * a1,
        "zeta": prm["zeta"],
        "backlash": prm["backlash"],
        "force_mean": sb.drive(prm),
        "force_harmonics": [],
        "stiffness_harmonics": [[prm["stiffness_amplitude"], prm["mesh_phase"]]],
        "error_harmonics": [[prm["error_amplitude"], prm["mesh_phase"]]],
        "omega": prm["omega"],
    }


#: the frequency sweep of the rigid-bearing check: 21 points over the studies' range
RIGID_OMEGAS = np.linspace(0.4, 2.4, 21)


def test_rigid_frictionless_limit_is_sbg_mesh_on_a_frequency_sweep():
    """μ = 0 and bearings 1e4 × stiffer without clearance: the LLE of the 7-DOF model equals
    that of sbg_mesh with d3 = η a1², fm = c_T a1 (f_g + f_e), ζh = ξ to 1e-3 at 21 ω, and so
    do the Poincaré samples of x_n (both from the same static rest). Measured: 4e-4 and 3e-4
    at most; with bearings 1e3 × stiffer 2e-3 and 3e-3 (the O(1/κ) compliance)."""
    worst = 0.0
    for w in RIGID_OMEGAS:
        prm = _rigid(_params(friction="none", omega=float(w)))
        wmax, _ = sb.step_scales(prm)
        n = max(128, math.ceil(12 * wmax / w))
        # long enough for near-equal real Floquet multipliers (ω ≈ 1.2) to separate
        kw = dict(steps_per_period=n, transient_periods=400, periods=1000)
        full = _run(prm, **kw)
        red = _run(_reduced(prm), MESH, **kw)
        assert full.status == red.status == 0
        d = abs(full.lyapunov[0] - red.lyapunov[0])
        worst = max(worst, d)
        assert d < 1e-3, (w, full.lyapunov, red.lyapunov)
        np.testing.assert_allclose(full.poincare[:, 0], red.poincare[:, 0], atol=1e-3)
    assert worst > 0.0  # two different kernels: not the same numbers by accident


def test_lle_converges_to_frictionless_as_mu_goes_to_zero():
    """On a periodic point the LLE with kinematic friction tends to the frictionless one: the
    difference shrinks monotonically with μ = 0.04 … 0.005, by 8× over that range (linear:
    measured 9×), keeps its sign, and is zero at μ = 0. Bearing damping 0.2 keeps the bearing
    modes faster than the mesh mode, whose damping friction changes (MODELS.md §2.8: the
    jump 2 μ B_i … of the friction force)."""
    omega = 0.8
    damp = {f"zeta_{t}": 0.2 for t in sb.TRANSLATIONS}
    kw = dict(transient_periods=200, periods=200)
    base = _run(_params(friction="none", omega=omega, **damp), **kw)
    assert base.status == 0 and base.lyapunov[0] < -0.1
    diffs = []
    for mu in (0.04, 0.02, 0.01, 0.005):
        res = _run(_params(friction_coefficient=mu, omega=omega, **damp), **kw)
        assert res.status == 0
        diffs.append(res.lyapunov[0] - base.lyapunov[0])
    d = np.abs(diffs)
    assert np.all(np.sign(diffs) == np.sign(diffs[0])), diffs
    assert np.all(np.diff(d) < 0) and d[-1] < d[0] / 8, diffs
    # μ = 0 with the kinematic time events still located: the same field, other sub-steps
    zero = _run(_params(friction_coefficient=0.0, omega=omega, **damp), **kw)
    assert abs(zero.lyapunov[0] - base.lyapunov[0]) < 1e-9


def test_kinematic_friction_has_two_time_events_per_period():
    """The friction sign flips at the pitch point and back at the tooth change: 2 located
    events per mesh period on top of the contact crossings (friction: none has none)."""
    prm = _params(omega=0.8)
    with_f = _run(prm, transient_periods=0, periods=50)
    without = _run(_params(omega=0.8, friction="none"), transient_periods=0, periods=50)
    assert with_f.n_events - without.n_events == pytest.approx(100, abs=4)


#: the seed's point statement (§4): at ω = 1.04 chaos for ξ = 0.06, P8 for ξ = 0.08. What the
#: model gives with the study files' settings (seed-literal coefficients, kinematic friction,
#: from rest, 500 + 1000 periods), as docs/reproduction.md reports it
POINT_104 = {0.06: ("chaotic", 0), 0.08: ("chaotic", 0)}


@pytest.mark.parametrize("zeta", sorted(POINT_104))
def test_seed_point_statement_at_omega_104(zeta):
    """Reported, not asserted to match the seed: the class this model gives there, so that a
    change of the model shows up here and in docs/reproduction.md."""
    from gearsweep.analysis.classify import classify, motion_label

    prm = _params(coefficients="seed_literal", omega=1.04, zeta=zeta)
    n = max(64, math.ceil(50 * sb.step_scales(prm)[0] / 1.04))
    res = _run(prm, steps_per_period=n, transient_periods=500, periods=1000, max_poincare=200)
    assert res.status == 0
    motion, period = classify(0, float(res.lyapunov[0]), res.poincare[:, :1], 1e-6, 32, 0.002)
    label, want_period = POINT_104[zeta]
    assert motion_label(motion, period).startswith(label) and period == want_period, (
        zeta,
        motion,
        period,
        res.lyapunov,
    )


# ------------------------------------------------------------------ slow: their own kernels


def _mean_trace(prm) -> float:
    """The time average of tr J for kinematic friction (independent of the state: damping is
    never gated), from the coefficients: docs/models/straight_bevel_7dof.md §5."""
    c = sb.coupling(prm)
    k = sb.coefficients(prm)
    a = sb.direction_cosines(prm)
    mu = sb.friction_coefficient(prm)
    phip, g0, g1 = prm["pitch_point_phase"], prm["gamma_start"], prm["gamma_slope"]
    lam = 2 * phip - 1
    lam_gamma = g0 * (2 * phip - 1) + g1 * (phip**2 - 0.5)
    s_sm = float(np.sum(c["proj"] * c["sm"]))
    s_sf = float(np.sum(c["proj"] * c["sf"]))
    x2 = 2 * prm["zeta"]
    trace = -2 * float(np.sum(c["zeta"]))
    trace += x2 * (s_sm - k["eta"] * a[0] ** 2)
    trace += x2 * mu * (lam * s_sf - k["friction_factor"] * a[0] * a[3] * lam_gamma)
    return trace


@pytest.mark.slow  # the only user of the 14-tangent kernel of this model (~90 s compile)
@pytest.mark.parametrize(("omega", "coef"), [(0.7, "derived"), (1.2, "seed_literal")])
def test_exponent_sum_equals_mean_trace(omega, coef):
    """All 14 exponents add up to the closed-form mean trace (kinematic friction), on a
    periodic (0.7, derived) and a chaotic point (1.2, seed-literal), to 1e-5 (measured 2e-6:
    the RK4 error of the determinant at 50 steps per fastest period)."""
    prm = _params(omega=omega, coefficients=coef, friction_coefficient=0.08)
    n = max(64, math.ceil(50 * sb.step_scales(prm)[0] / omega))
    res = _run(prm, steps_per_period=n, transient_periods=50, periods=300, exponents=14)
    assert res.status == 0
    assert abs(float(np.sum(res.lyapunov)) - _mean_trace(prm)) < 1e-5, (
        np.sum(res.lyapunov),
        _mean_trace(prm),
    )


#: sliding_velocity points of the seed-literal pair: periodic, chaotic, periodic with sticking
#: (x_n' = 0 held over part of each period: Filippov sliding)
SLIDING_POINTS = [(0.6, "periodic"), (1.2, "chaotic"), (0.3, "sticking")]


def _sliding_run(omega, model=MODEL, **kw):
    prm = _params(friction="sliding_velocity", coefficients="seed_literal", omega=omega)
    n = max(64, math.ceil(50 * sb.step_scales(prm)[0] / omega))
    return _run(prm, model, steps_per_period=n, transient_periods=300, periods=600, **kw)


@pytest.mark.slow  # the two-trajectory kernel of this model (~70 s compile)
@pytest.mark.parametrize(("omega", "kind"), SLIDING_POINTS)
def test_sliding_velocity_saltation_vs_two_trajectory(omega, kind):
    """λ = sgn x_n': the variational LLE with saltation matrices (and the Filippov sliding
    field while x_n' = 0 is held) agrees with the two-trajectory LLE to 1e-4. Measured: 2e-6
    (periodic), 6e-7 (chaotic)."""
    var = _sliding_run(omega, exponents=1, history_stride=1, history_samples=20000)
    pair = _sliding_run(omega, exponents=1, method="two_trajectory")
    assert var.status == pair.status == 0, (var.message, pair.message)
    assert abs(var.lyapunov[0] - pair.lyapunov[0]) < 1e-4, (var.lyapunov, pair.lyapunov)
    assert (var.lyapunov[0] > 0.005) == (kind == "chaotic")
    stuck = np.abs(var.history[:, 13]) < 1e-12
    assert (stuck.mean() > 0.05) == (kind == "sticking"), stuck.mean()


@pytest.fixture(scope="module")
def bevel_without_saltation(tmp_path_factory):
    """The model with its sliding-velocity surface declared a kink: the engine flips the branch
    but leaves the tangent vectors alone (no saltation), and never slides."""
    from pathlib import Path

    from gearsweep.models import canonical_name

    text = Path(sb.__file__).read_text()
    old = 'switch_kinds=["kink"] * 14 + ["jump", "jump"]'
    assert text.count(old) == 1
    text = text.replace(old, 'switch_kinds=["kink"] * 14 + ["jump", "kink"]')
    path = tmp_path_factory.mktemp("nosalt") / "bevel_no_saltation.py"
    path.write_text(text)
    return get_model(canonical_name(str(path)))


#: transversal points (no sliding, which a kink would chatter on): periodic and chaotic
CONTRAST_POINTS = [(0.8, "periodic"), (1.2, "chaotic")]


@pytest.mark.slow  # its own kernel
@pytest.mark.parametrize(("omega", "kind"), CONTRAST_POINTS)
def test_sliding_velocity_without_saltation_is_off(omega, kind, bevel_without_saltation):
    """Without the saltation matrices the variational LLE misses the jump of the friction
    force at each reversal of x_n': off the two-trajectory one by more than 5e-5 and 20× the
    error with saltation (measured 1.6e-4 periodic and 1.2e-3 chaotic, against 6e-6 and 6e-7
    with saltation; μ = 0.05 makes the jump small)."""
    assert bevel_without_saltation.switch_kind_list()[15] == "kink"
    pair = _sliding_run(omega, exponents=1, method="two_trajectory")
    var = _sliding_run(omega, exponents=1)
    kink = _sliding_run(omega, bevel_without_saltation, exponents=1)
    assert pair.status == kink.status == var.status == 0, (pair.message, kink.message)
    err = abs(var.lyapunov[0] - pair.lyapunov[0])
    off = abs(kink.lyapunov[0] - pair.lyapunov[0])
    assert err < 1e-5 and off > max(5e-5, 20 * err), (var.lyapunov, kink.lyapunov, pair.lyapunov)
    assert (pair.lyapunov[0] > 0.005) == (kind == "chaotic")
