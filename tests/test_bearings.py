"""Ball-bearing module (gearsweep.bearings): kinematics, Hertz stiffness, catalogue, Stribeck /
Sjövall load distribution, the varying-compliance frequency and the numba kernel helper."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from numba import njit

from gearsweep.bearings import (
    CATALOGUE,
    BallBearing,
    ball_bearing_stiffness,
    bearing,
    bearing_names,
    discrete_load_zone_sum,
    load_zone_integral,
    point_contact_stiffness,
    radial_load_distribution,
    series_stiffness,
)
from gearsweep.bearings.hertz import ellipse_parameters_approx, ellipse_parameters_exact
from gearsweep.bearings.kernel import hertz_bearing_force

# Harris & Kotzalas (2006) ch. 7, table of Sjövall's J_r(ε) for point contact (n = 3/2)
SJOVALL_TABLE = {
    0.1: 0.1156,
    0.2: 0.1590,
    0.3: 0.1892,
    0.4: 0.2117,
    0.5: 0.2288,
    0.6: 0.2416,
    0.7: 0.2505,
    0.8: 0.2559,
    0.9: 0.2576,
    1.0: 0.2546,
    1.25: 0.2289,
    2.5: 0.1339,
    5.0: 0.0711,
}


# --- kinematics -------------------------------------------------------------------------------


def test_cage_and_ball_pass_ratios_match_cwru_and_seed_formula():
    b = bearing("6205")
    # CWRU Bearing Data Center, 6205-2RS JEM: FTF 0.3983, BPFO 3.5848 (× shaft speed)
    assert b.cage_speed_ratio() == pytest.approx(0.3983, abs=1e-4)
    assert b.ball_pass_frequency_ratio() == pytest.approx(3.5848, abs=1e-4)
    assert bearing("6203").ball_pass_frequency_ratio() == pytest.approx(3.0530, abs=2e-4)
    # seed 003: ω_c = (v_bn + v_bw)/(r_bn + r_bw), v_bn = ω_s r_bn, v_bw = 0 (outer ring fixed)
    for name in bearing_names():
        bb = bearing(name)
        dc = bb.ball_diameter * math.cos(bb.contact_angle)
        r_bn, r_bw = (bb.pitch_diameter - dc) / 2, (bb.pitch_diameter + dc) / 2
        assert bb.cage_speed_ratio() == pytest.approx(r_bn / (r_bn + r_bw), rel=1e-12)


def test_ball_angles_spacing_and_cage_rotation():
    b = bearing("6206")
    ws = 100.0
    t = np.linspace(0.0, 0.3, 7)
    th = b.ball_angles(t, ws, phase=0.25)
    assert th.shape == (7, 9)
    np.testing.assert_allclose(np.diff(th, axis=1), 2 * np.pi / 9, rtol=1e-12)
    np.testing.assert_allclose(th[:, 0], 0.25 + b.cage_speed_ratio() * ws * t, rtol=1e-12)
    assert b.ball_angles(0.0, ws).shape == (9,)


# --- forces (numpy) ---------------------------------------------------------------------------


def test_force_is_the_restoring_ball_sum_deep_groove():
    b = bearing("6206", radial_clearance=5e-6)
    kb = b.stiffness
    th = b.ball_angles(0.0, 1.0, phase=0.1)
    x1, x2 = 20e-6, -7e-6
    f = b.bearing_force(x1, x2, 3e-6, th)
    d = x1 * np.cos(th) + x2 * np.sin(th) - 5e-6
    q = kb * np.clip(d, 0, None) ** 1.5
    np.testing.assert_allclose(f[:2], [-np.sum(q * np.cos(th)), -np.sum(q * np.sin(th))])
    assert f[2] == 0.0  # α0 = 0: a deep-groove bearing takes no axial load here
    assert np.dot(f[:2], [x1, x2]) < 0  # restoring
    # inside the clearance no ball is loaded
    assert np.all(b.bearing_force(3e-6, 3e-6, 0.0, th) == 0.0)


def test_force_angular_contact_axial_side():
    b = bearing("7206B")
    th = b.ball_angles(0.0, 1.0)
    f_plus = b.bearing_force(0.0, 0.0, 10e-6, th, axial_sign=1.0)
    # pushed on its loaded side all balls share the axial load: F_a = −N_b K_b δ^1.5 sin α0
    delta = 10e-6 * math.sin(b.contact_angle)
    assert f_plus[2] == pytest.approx(-13 * b.stiffness * delta**1.5 * math.sin(b.contact_angle))
    np.testing.assert_allclose(f_plus[:2], 0.0, atol=1e-9 * abs(f_plus[2]))
    # the other way it lifts off (one-sided), and axial_sign = −1 mirrors it
    assert np.all(b.bearing_force(0.0, 0.0, 10e-6, th, axial_sign=-1.0) == 0.0)
    f_minus = b.bearing_force(0.0, 0.0, -10e-6, th, axial_sign=-1.0)
    assert f_minus[2] == pytest.approx(-f_plus[2], rel=1e-12)


def test_force_vectorised_over_time_matches_loop_and_stiffness_matrix_matches_fd():
    b = bearing("7205B", radial_clearance=2e-6)
    t = np.linspace(0.0, 0.01, 5)
    th = b.ball_angles(t, 300.0)
    x1, x2, xa = 1e-5 * np.cos(30 * t), 8e-6 * np.sin(50 * t), np.full(5, 6e-6)
    f = b.bearing_force(x1, x2, xa, th)
    assert f.shape == (5, 3)
    for n in range(5):
        np.testing.assert_allclose(f[n], b.bearing_force(x1[n], x2[n], xa[n], th[n]))
    k = b.bearing_stiffness_matrix(x1, x2, xa, th)
    assert k.shape == (5, 3, 3)
    h = 1e-10
    x = np.array([x1[2], x2[2], xa[2]])
    for j in range(3):
        e = np.zeros(3)
        e[j] = h
        fd = (b.bearing_force(*(x + e), th[2]) - b.bearing_force(*(x - e), th[2])) / (2 * h)
        np.testing.assert_allclose(k[2][:, j], fd, rtol=1e-5, atol=1e-6 * np.abs(k[2]).max())


# --- Hertz stiffness --------------------------------------------------------------------------


def test_brewe_hamrock_fits_against_exact_elliptic_integrals():
    for ratio in (1.5, 2.0, 5.0, 10.0, 20.0, 30.0):
        approx = np.array(ellipse_parameters_approx(ratio))
        exact = np.array(ellipse_parameters_exact(ratio))
        np.testing.assert_allclose(approx, exact, rtol=0.03)
    b = bearing("6206")
    assert b.computed_stiffness("exact").total == pytest.approx(b.stiffness, rel=0.02)


def test_point_contact_circular_limit_is_hertz_sphere():
    # R_x = R_y = R_e: Q = (4/3) E* R_e^{1/2} δ^{3/2}, E* = E'/2 (Johnson 1985 §4.2)
    r_e, e_prime = 5e-3, 226.4e9
    k = point_contact_stiffness(r_e, r_e, e_prime, method="exact")
    assert k == pytest.approx(2.0 / 3.0 * e_prime * math.sqrt(r_e), rel=1e-12)


def test_6206_hertz_stiffness_order_of_magnitude_and_series_rule():
    hs = ball_bearing_stiffness(9.525e-3, 46.4e-3)
    assert 7e9 < hs.total < 13e9  # literature: ~0.8–1.0e10 N/m^1.5 for 6206-size balls
    assert hs.total < min(hs.inner, hs.outer)
    assert hs.inner < hs.outer  # convex inner race: the smaller contact, the softer
    # series: the approaches of the two contacts add under the same ball load
    q = 500.0
    d_i, d_o, d_b = ((q / k) ** (2 / 3) for k in (hs.inner, hs.outer, hs.total))
    assert d_b == pytest.approx(d_i + d_o, rel=1e-12)
    assert series_stiffness(hs.inner, hs.outer) == hs.total
    for name in bearing_names():
        assert 5e9 < bearing(name).stiffness < 2e10, name
    assert bearing("6206", hertz_stiffness=8.5e9).stiffness == 8.5e9


# --- catalogue --------------------------------------------------------------------------------


def test_catalogue_entries_and_errors():
    assert {"6205", "6206", "6207", "6305", "7205B", "7206B", "7206C"} <= set(CATALOGUE)
    b = bearing("6206")
    assert (b.bore, b.outer_diameter, b.n_balls) == (30e-3, 62e-3, 9)
    assert b.ball_diameter == pytest.approx(9.525e-3) and b.pitch_diameter == pytest.approx(46.4e-3)
    assert bearing("7206b").contact_angle_deg == 40.0 and bearing("7206C").contact_angle_deg == 15
    assert bearing("6205", radial_clearance=1e-5).radial_clearance == 1e-5
    with pytest.raises(KeyError, match="6205.*6206"):
        bearing("6999")
    with pytest.raises(dataclasses.FrozenInstanceError):
        b.n_balls = 10
    with pytest.raises(ValueError, match="do not fit"):
        dataclasses.replace(b, n_balls=16)
    with pytest.raises(ValueError, match="pitch_diameter"):
        dataclasses.replace(b, pitch_diameter=70e-3)
    with pytest.raises(ValueError, match="n_balls"):
        BallBearing("x", 0.03, 0.062, 2.5, 0.009, 0.046)


# --- static load distribution (Stribeck, Sjövall) ---------------------------------------------


def test_sjovall_integral_against_harris_table_and_discrete_sum():
    for eps, tabulated in SJOVALL_TABLE.items():
        jr = load_zone_integral(eps)
        assert jr == pytest.approx(tabulated, abs=6e-5), eps
        # the discrete ball sum with many balls converges to the integral
        assert discrete_load_zone_sum(eps, 1000) == pytest.approx(jr, rel=1e-4), eps
    assert load_zone_integral(1.0) == pytest.approx(4 / (5 * math.pi), rel=1e-10)  # closed form
    assert 1 / load_zone_integral(0.5) == pytest.approx(4.37, abs=0.005)


@pytest.mark.parametrize("n_balls", [9, 10, 12, 15])
def test_zero_clearance_stribeck_factor(n_balls):
    d_m = 46.4e-3
    ball = 0.8 * math.pi * d_m / n_balls if n_balls > 9 else 9.525e-3
    b = BallBearing("t", 30e-3, 62e-3, n_balls, min(ball, 9.525e-3), d_m)
    dist = radial_load_distribution(b, 2000.0)
    # exact for a ball on the load line: Q_max N_b / F_r = N_b / Σ cos^{5/2} ψ_i (cos ψ_i > 0)
    c = np.cos(dist.angles)
    exact = n_balls / np.sum(np.clip(c, 0, None) ** 2.5)
    assert dist.stribeck_factor == pytest.approx(exact, rel=1e-9)
    assert dist.stribeck_factor == pytest.approx(4.37, rel=0.015)  # Stribeck's 4.37
    assert 4.0 < dist.stribeck_factor < 5.0
    assert dist.epsilon == pytest.approx(0.5, abs=1e-12)
    assert dist.load_zone_half_angle == pytest.approx(math.pi / 2)
    assert np.sum(dist.ball_loads * c) == pytest.approx(2000.0, rel=1e-10)


def test_clearance_raises_stribeck_factor_to_about_five():
    b = bearing("6206", radial_clearance=10e-6)  # P_d = 20 µm, the top of ISO group N
    dist = radial_load_distribution(b, 2000.0)
    assert 0.3 < dist.epsilon < 0.4
    assert 4.7 < dist.stribeck_factor < 5.3  # Stribeck's practical 5 F_r/(N_b cos α0)
    # the computed loads follow Q_max [1 − (1 − cos ψ)/(2ε)]^{3/2} exactly
    assert dist.stribeck_factor == pytest.approx(
        1 / discrete_load_zone_sum(dist.epsilon, 9), rel=1e-9
    )
    assert dist.stribeck_factor == pytest.approx(1 / load_zone_integral(dist.epsilon), rel=0.03)
    assert dist.load_zone_half_angle < math.pi / 2 and dist.n_loaded == 3
    # equilibrium, through the numpy force
    f = b.bearing_force(dist.radial_displacement, 0.0, 0.0, dist.angles)
    np.testing.assert_allclose(f, [-2000.0, 0.0, 0.0], atol=1e-6)
    # more clearance, smaller zone, larger factor
    wider = radial_load_distribution(bearing("6206", radial_clearance=20e-6), 2000.0)
    assert wider.epsilon < dist.epsilon and wider.stribeck_factor > dist.stribeck_factor


def test_angular_contact_radial_load_and_preload():
    b = bearing("7206B")
    dist = radial_load_distribution(b, 3000.0)
    ca = math.cos(b.contact_angle)
    assert dist.stribeck_factor == pytest.approx(1 / discrete_load_zone_sum(0.5, 13), 1e-9)
    assert dist.max_ball_load == pytest.approx(dist.stribeck_factor * 3000 / (13 * ca))
    assert dist.axial_reaction == pytest.approx(np.sum(dist.ball_loads) * math.sin(b.contact_angle))
    pre = radial_load_distribution(bearing("6206", radial_clearance=-3e-6), 2000.0)
    assert pre.epsilon > 0.5 and pre.load_zone_half_angle > math.pi / 2
    assert pre.stribeck_factor < 4.37  # a light preload spreads the load
    full = radial_load_distribution(bearing("6206", radial_clearance=-20e-6), 2000.0)
    assert full.epsilon > 1 and full.n_loaded == 9 and full.load_zone_half_angle == math.pi
    # (ε > 1: the preload loads every ball, and the factor grows again, as J_r(ε) falls)
    assert full.stribeck_factor == pytest.approx(1 / discrete_load_zone_sum(full.epsilon, 9))
    with pytest.raises(ValueError):
        radial_load_distribution(b, 0.0)


# --- varying compliance -----------------------------------------------------------------------


@njit(cache=True)
def _ring_response(y0, dt, n_steps, n_skip, every, mass, damp, load, omega_c, nb, kb, gap):
    """RK4 of a mass on the ball contacts (2 radial DOF), constant load along r1; records
    (x_r1, x_r2, F_r1, F_r2) every ``every`` steps after ``n_skip``."""
    rec = np.empty(((n_steps - n_skip) // every, 4))
    out = np.empty(12)
    k = np.empty((4, 4))
    y = y0.copy()
    tmp = np.empty(4)
    t = 0.0
    j = 0
    for step in range(n_steps):
        for stage in range(4):
            h = 0.0 if stage == 0 else (0.5 * dt if stage < 3 else dt)
            for i in range(4):
                tmp[i] = y[i] + (h * k[stage - 1, i] if stage > 0 else 0.0)
            th = omega_c * (t + h)
            hertz_bearing_force(
                tmp[0], tmp[1], 0.0, tmp[2], tmp[3], 0.0, math.cos(th), math.sin(th),
                nb, math.cos(2 * math.pi / nb), math.sin(2 * math.pi / nb), kb, gap, 1.0, 0.0,
                1.0, out,
            )  # fmt: skip
            k[stage, 0] = tmp[2]
            k[stage, 1] = tmp[3]
            k[stage, 2] = (load + out[0] - damp * tmp[2]) / mass
            k[stage, 3] = (out[1] - damp * tmp[3]) / mass
        for i in range(4):
            y[i] += dt / 6.0 * (k[0, i] + 2.0 * k[1, i] + 2.0 * k[2, i] + k[3, i])
        t += dt
        if step >= n_skip and (step - n_skip) % every == 0 and j < rec.shape[0]:
            th = omega_c * t
            hertz_bearing_force(
                y[0], y[1], 0.0, 0.0, 0.0, 0.0, math.cos(th), math.sin(th),
                nb, math.cos(2 * math.pi / nb), math.sin(2 * math.pi / nb), kb, gap, 1.0, 0.0,
                1.0, out,
            )  # fmt: skip
            rec[j, 0], rec[j, 1], rec[j, 2], rec[j, 3] = y[0], y[1], out[0], out[1]
            j += 1
    return rec


def test_varying_compliance_peak_at_ball_pass_frequency():
    b = bearing("6206", radial_clearance=10e-6)
    ws = 3000 * 2 * math.pi / 60  # 3000 rpm
    f_bp = b.ball_pass_frequency_ratio() * ws / (2 * math.pi)  # 178.8 Hz
    load, mass = 2000.0, 1.0
    dist = radial_load_distribution(b, load)
    k_r = -b.bearing_stiffness_matrix(dist.radial_displacement, 0, 0, dist.angles)[0, 0]
    damp = 2 * 0.05 * math.sqrt(k_r * mass)  # 5 % of critical at f_n ≈ 1.9 kHz
    dt, every, n_skip, n_rec = 2e-5, 2, 2500, 50000  # 0.05 s transient, then 1 s
    y0 = np.array([dist.radial_displacement, 0.0, 0.0, 0.0])
    rec = _ring_response(
        y0, dt, n_skip + n_rec, n_skip, every, mass, damp, load,
        b.cage_speed_ratio() * ws, b.n_balls, b.stiffness, b.radial_clearance,
    )  # fmt: skip
    assert np.all(np.isfinite(rec)) and rec.shape[0] == n_rec // every
    freqs = np.fft.rfftfreq(rec.shape[0], every * dt)  # 1 Hz resolution
    window = np.hanning(rec.shape[0])
    for col in range(4):  # x_r1, x_r2, F_r1, F_r2
        x = rec[:, col] - rec[:, col].mean()
        spec = np.abs(np.fft.rfft(x * window))
        i = 3 + int(np.argmax(spec[3:]))
        assert freqs[i] == pytest.approx(f_bp, rel=0.01), col
        assert abs(freqs[i] - f_bp) <= freqs[1]  # within one bin
        floor = np.median(spec)
        for harmonic in (2, 3):
            near = np.abs(freqs - harmonic * f_bp) <= 2 * freqs[1]
            assert spec[near].max() > 1e3 * floor, (col, harmonic)
        # nothing at the shaft or cage frequency
        for f_other in (ws / (2 * math.pi), b.cage_speed_ratio() * ws / (2 * math.pi)):
            near = np.abs(freqs - f_other) <= 2 * freqs[1]
            assert spec[near].max() < 1e-3 * spec[i], (col, f_other)


# --- numba kernel -----------------------------------------------------------------------------


def _kernel(b, x, theta1, axial_sign=1.0):
    out = np.full(12, np.nan)
    a = b.contact_angle
    hertz_bearing_force(
        x[0], x[1], x[2], 0.0, 0.0, 0.0, math.cos(theta1), math.sin(theta1), b.n_balls,
        math.cos(2 * math.pi / b.n_balls), math.sin(2 * math.pi / b.n_balls),
        b.stiffness, b.radial_clearance, math.cos(a), math.sin(a), axial_sign, out,
    )  # fmt: skip
    return out


@pytest.mark.parametrize(
    ("name", "gap", "sign"), [("6206", 5e-6, 1.0), ("7206B", 1e-6, 1.0), ("7206C", 0.0, -1.0)]
)
def test_kernel_matches_numpy_force_and_fd_jacobian(name, gap, sign):
    b = bearing(name, radial_clearance=gap)
    rng = np.random.default_rng(3)
    for _ in range(20):
        x = rng.uniform(-25e-6, 25e-6, 3)
        theta1 = rng.uniform(-np.pi, np.pi)
        angles = theta1 + 2 * np.pi * np.arange(b.n_balls) / b.n_balls
        out = _kernel(b, x, theta1, sign)
        f = b.bearing_force(*x, angles, axial_sign=sign)
        scale = max(np.abs(f).max(), 1.0)
        np.testing.assert_allclose(out[:3], f, rtol=1e-10, atol=1e-12 * scale)
        jac = out[3:].reshape(3, 3)
        np.testing.assert_allclose(
            jac, b.bearing_stiffness_matrix(*x, angles, axial_sign=sign), rtol=1e-10, atol=1e-3
        )
        h = 1e-11
        fd = np.empty((3, 3))
        for j in range(3):
            e = np.zeros(3)
            e[j] = h
            fd[:, j] = (
                _kernel(b, x + e, theta1, sign)[:3] - _kernel(b, x - e, theta1, sign)[:3]
            ) / (2 * h)
        np.testing.assert_allclose(jac, fd, rtol=1e-4, atol=1e-5 * max(np.abs(jac).max(), 1.0))
    # loaded along r1 with a ball there: F = (−F_r, 0, ·) as the static solution
    dist = radial_load_distribution(b, 1500.0)
    out = _kernel(b, [dist.radial_displacement, 0.0, 0.0], 0.0, sign)
    assert out[0] == pytest.approx(-1500.0, rel=1e-9) and abs(out[1]) < 1e-8
