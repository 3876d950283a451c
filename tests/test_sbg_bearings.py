"""Model level: the spiral bevel pair on four rolling bearings of seed 003 (sbg_bearings).

The reference right-hand side is built here from the DIMENSIONAL equations of seed 003 §2
(gears X, Y, Z, θ; bearings X, Y, Z; shaft springs K_a (2 X1 − X_b11 − X_b12); the mesh force
along X_ml with c_z = cos αn cos βm, MODELS.md §4.5 item 1), with the ball forces from
:class:`gearsweep.bearings.BallBearing` (numpy) and the rotations θ1, θ2 kept apart, never from
the model's own matrices.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from click.testing import CliRunner

from gearsweep.bearings import bearing
from gearsweep.cli import main
from gearsweep.models import get_model
from gearsweep.models import sbg_bearings as sb
from gearsweep.models.base import table_harmonics
from gearsweep.solvers.point import integrate

MODEL = get_model("sbg_bearings")
PHYS = {p.name: p.default for p in MODEL.physical.parameters}
CONFIGS = __import__("pathlib").Path(__file__).resolve().parents[1] / "configs"


def _params(**over) -> dict:
    prm = MODEL.defaults()
    prm.update(over)
    return prm


def _field_at(tau, y, p):
    """(e, s, dy): the excitation at τ, the branch signs of y there and the right-hand side."""
    e = np.empty(7)
    sb.excitation(tau, p, e)
    g = np.empty(2)
    sb.switching(tau, y, p, g)
    s = np.where(g >= 0, 1.0, -1.0)
    dy = np.empty(38)
    sb.rhs(y, e, p, s, dy)
    return e, s, dy


def _si(phys: dict) -> dict:
    """The dimensional constants of the physical inputs, recomputed here."""
    z1, z2 = phys["teeth_pinion"], phys["teeth_gear"]
    d1 = math.atan(z1 / z2)  # 90° shafts
    m, face = phys["module"], phys["face_width"]
    cone = m * z1 / (2 * math.sin(d1))
    r1 = m * z1 / 2 * (cone - face / 2) / cone
    r2 = m * z2 / 2 * (cone - face / 2) / cone
    i1, i2 = phys["pinion_inertia"], phys["gear_inertia"]
    me = 1 / (r1**2 / i1 + r2**2 / i2)
    km = sb.mesh_stiffness_of(phys)[0]
    return {"r1": r1, "r2": r2, "d1": d1, "me": me, "km": km, "wn": math.sqrt(km / me)}


def _dimensional(phys, c, q, qd, t, omega_ratio):
    """Accelerations (20,) of seed 003's equations: X1 Y1 Z1 θ1 X2 Y2 Z2 θ2, then the four
    bearings' X Y Z, at time t [s]; q, qd in the same order (m, rad)."""
    a_n, b_m, d1 = (math.radians(phys["pressure_angle_deg"]), math.radians(35.0), c["d1"])
    cx = math.sin(a_n) * math.cos(d1) - math.cos(a_n) * math.sin(b_m) * math.sin(d1)
    cy = math.sin(a_n) * math.sin(d1) + math.cos(a_n) * math.sin(b_m) * math.cos(d1)
    cz = math.cos(a_n) * math.cos(b_m)
    X1, Y1, Z1, T1, X2, Y2, Z2, T2 = q[:8]
    w_mesh = omega_ratio * c["wn"]
    bm = phys["half_backlash"]
    # K_h(t): the table's Fourier fit, in N/m; e_n(t) = E cos(ω t)
    mean, harm = table_harmonics(sb.mesh_stiffness_of(phys)[2], 24)
    kh = c["km"] * (
        1 + sum(a / mean * math.cos((r + 1) * w_mesh * t + f) for r, (a, f) in enumerate(harm))
    )
    E = phys["error_amplitude"]
    en, end = E * math.cos(w_mesh * t), -E * w_mesh * math.sin(w_mesh * t)

    def xml(v):
        return (
            (v[2] - v[6] + c["r1"] * v[3] - c["r2"] * v[7]) * cz
            - (v[1] - v[5]) * cy
            + (v[4] - v[0]) * cx
        )

    x, xd = xml(q) - en, xml(qd) - end
    f = x - bm if x > bm else (x + bm if x < -bm else 0.0)
    cm = 2 * phys["mesh_damping_ratio"] * math.sqrt(c["km"] * c["me"])
    Fn = kh * f + cm * xd
    F = (Fn * cx, Fn * cy, -Fn * cz)
    m1, m2 = phys["pinion_mass"], phys["gear_mass"]
    ka = phys["shaft_stiffness"]
    ca1 = 2 * phys["shaft_damping_ratio"] * math.sqrt(ka * m1)
    ca2 = 2 * phys["shaft_damping_ratio"] * math.sqrt(ka * m2)
    acc = np.zeros(20)
    b = q[8:].reshape(4, 3)
    bd = qd[8:].reshape(4, 3)
    for j in range(3):
        acc[j] = (
            F[j] - ca1 * (2 * qd[j] - bd[0, j] - bd[1, j]) - ka * (2 * q[j] - b[0, j] - b[1, j])
        ) / m1
        acc[4 + j] = (
            -F[j]
            - ca2 * (2 * qd[4 + j] - bd[2, j] - bd[3, j])
            - ka * (2 * q[4 + j] - b[2, j] - b[3, j])
        ) / m2
    acc[3] = (c["Tp"] + F[2] * c["r1"]) / phys["pinion_inertia"]
    acc[7] = (-c["Tg"] - F[2] * c["r2"]) / phys["gear_inertia"]
    # bearings: b11, b12 on the pinion (radial X, Z; axial Y), b21, b22 on the gear (Y, Z; X)
    shaft_speed = w_mesh / phys["teeth_pinion"]  # one mesh period per pinion tooth
    for k in range(4):
        brg = bearing(
            phys["bearing_pinion" if k < 2 else "bearing_gear"],
            radial_clearance=phys["bearing_clearance"],
        )
        speed = shaft_speed if k < 2 else shaft_speed * phys["teeth_pinion"] / phys["teeth_gear"]
        angles = brg.ball_angles(t, speed)
        r1, r2, ax = (0, 2, 1) if k < 2 else (1, 2, 0)
        side = 1.0 if k % 2 == 0 else -1.0
        Fb = brg.bearing_force(b[k, r1], b[k, r2], b[k, ax], angles, side)
        Fglob = np.zeros(3)
        Fglob[[r1, r2, ax]] = Fb
        gear, ca = (0, ca1) if k < 2 else (4, ca2)
        mb = phys["bearing_mass_pinion" if k < 2 else "bearing_mass_gear"]
        for j in range(3):
            acc[8 + 3 * k + j] = (
                -ca * (bd[k, j] - qd[gear + j])
                - phys["housing_damping"] * bd[k, j]
                - ka * (b[k, j] - q[gear + j])
                + Fglob[j]
                - (mb * phys["gravity"] if j == 2 else 0.0)
            ) / mb
    return acc, x


def test_direction_cosines_resolved_unit_seed_literal_not():
    """|c| = 1 with c_z = cos αn cos βm; the seed's cos δ1 gives |c|² = 1.239 (MODELS.md §4.5)."""
    assert np.linalg.norm(sb.direction_cosines(_params())) == pytest.approx(1.0, abs=1e-14)
    lit = sb.direction_cosines(_params(direction_cosines="seed_literal"))
    assert float(lit @ lit) == pytest.approx(1.239, abs=1e-3)


def test_mean_radii_and_force_scale_of_table_1():
    """r_m1 = 25.50 mm for Table 1 (MODELS.md §4.4), and the default b_m makes k_m b_m close
    to the seed's force scale 896 N / 0.064 = 14 kN."""
    r1, r2, d1 = sb.mean_radii(PHYS)
    assert r1 == pytest.approx(25.50e-3, abs=0.01e-3)
    assert r2 == pytest.approx(102.0e-3, abs=0.05e-3)
    assert math.degrees(d1) == pytest.approx(14.036, abs=1e-3)
    assert MODEL.defaults()["force_unit"] == pytest.approx(14000.0, rel=0.01)


def test_rhs_equals_the_dimensional_model():
    """At random states (in and out of mesh contact, balls loaded and not), the dimensionless
    right-hand side equals the dimensional accelerations / (b_m ω_n²), u'' = r1 θ1'' − r2 θ2''."""
    phys = dict(PHYS)
    c = _si(phys)
    omega = 1.0
    prm = sb.from_physical(phys)
    prm = {**MODEL.defaults(), **prm, "omega": omega, "force": 0.05}
    p = MODEL.pack(prm)
    bm = phys["half_backlash"]
    # the drive f1m = F_t / (k_m b_m), F_t = T_p / r_m1, T_g = T_p r_m2 / r_m1
    c["Tp"] = 0.05 * c["km"] * bm * c["r1"]
    c["Tg"] = c["Tp"] * c["r2"] / c["r1"]
    rng = np.random.default_rng(3)
    tested_contact = set()
    for _ in range(20):
        q = rng.normal(scale=1.5 * bm, size=20)
        q[3] /= c["r1"]
        q[7] = 0.0
        qd = rng.normal(scale=1.5 * bm * c["wn"], size=20)
        qd[3] /= c["r1"]
        qd[7] = 0.0
        t = rng.uniform(0, 2e-3)
        acc, x = _dimensional(phys, c, q, qd, t, omega)
        tested_contact.add(int(np.sign(round(x / bm, 12)) if abs(x) > bm else 0))
        order = [0, 1, 2, 4, 5, 6]
        y = np.zeros(38)
        y[:6] = q[order] / bm
        y[6] = (c["r1"] * q[3] - c["r2"] * q[7]) / bm
        y[7:19] = q[8:] / bm
        y[19:25] = qd[order] / (bm * c["wn"])
        y[25] = (c["r1"] * qd[3] - c["r2"] * qd[7]) / (bm * c["wn"])
        y[26:] = qd[8:] / (bm * c["wn"])
        _, _, dy = _field_at(t * c["wn"], y, p)
        scale = bm * c["wn"] ** 2
        np.testing.assert_allclose(dy[:19], y[19:], rtol=0, atol=0)
        np.testing.assert_allclose(dy[19:25], acc[order] / scale, rtol=1e-8, atol=1e-9)
        np.testing.assert_allclose(
            dy[25], (c["r1"] * acc[3] - c["r2"] * acc[7]) / scale, rtol=1e-8, atol=1e-9
        )
        np.testing.assert_allclose(dy[26:], acc[8:] / scale, rtol=1e-8, atol=1e-9)
    assert tested_contact == {-1, 0, 1}


def test_jacobian_equals_central_differences():
    prm = _params(omega=1.0, force=0.03)
    p = MODEL.pack(prm)
    rng = np.random.default_rng(5)
    y0 = sb.default_initial_state(prm)
    for _ in range(5):
        y = y0 + rng.normal(scale=0.3, size=38)
        e = np.empty(7)
        sb.excitation(rng.uniform(0, 50), p, e)
        g = np.empty(2)
        sb.switching(0.0, y, p, g)
        s = np.where(g >= 0, 1.0, -1.0)
        jac = np.empty((38, 38))
        sb.jacobian(y, e, p, s, jac)
        fd = np.empty((38, 38))
        f1, f2 = np.empty(38), np.empty(38)
        for j in range(38):
            h = 1e-6
            yp, ym = y.copy(), y.copy()
            yp[j] += h
            ym[j] -= h
            sb.rhs(yp, e, p, s, f1)
            sb.rhs(ym, e, p, s, f2)
            fd[:, j] = (f1 - f2) / (2 * h)
        np.testing.assert_allclose(jac, fd, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("force", [0.0, 0.064])
def test_static_equilibrium_is_a_rest_point(force):
    """Without excitation (no stiffness variation, no error) and with the cages all but still,
    the right-hand side vanishes at the Newton equilibrium: at f1m = 0 the shafts hang on the
    balls under gravity (exact tests 1–2 of MODELS.md §4.6)."""
    prm = _params(
        force=force,
        stiffness_table=None,
        stiffness_harmonics=[],
        error_harmonics=[],
        cage_ratio_pinion=1e-12,
        cage_ratio_gear=1e-12,
    )
    p = MODEL.pack(prm)
    y = sb.default_initial_state(prm)
    _, _, dy = _field_at(0.0, y, p)
    g = np.empty(2)
    sb.switching(0.0, y, p, g)
    assert np.max(np.abs(dy)) < 1e-10
    if force == 0.0:
        # the mesh is open (centre of the backlash) and the bearing masses sag in −Z
        assert abs(g[0]) == pytest.approx(1.0) and abs(g[1]) == pytest.approx(1.0)
        assert all(y[sb._B0[k] + 2] < 0 for k in range(4))


def test_rigid_supports_leave_the_mesh_mode_at_c_z():
    """With shafts, balls and housings made rigid, the model's mesh mode is u'' = −c_z² k̄ u
    (the reduced seed-000 mesh equation, d3 = c_z²): its frequency tends to c_z."""
    prm = _params(
        shaft_stiffness_pinion=1e5,
        shaft_stiffness_gear=1e5,
        hertz_pinion=1e5,
        hertz_gear=1e5,
        housing_stiffness=1e5,
        clearance_pinion=0.0,
        clearance_gear=0.0,
        force=0.05,
    )
    w = sb.natural_frequencies(prm)
    cz = sb.direction_cosines(prm)[2]
    assert np.min(np.abs(w - cz)) < 2e-3 * cz


def test_bearing_force_spectrum_shows_the_ball_pass_frequency():
    """The radial force of bearing b11 at a periodic point (f1m = 0.08, ω = 1) has its largest
    peak below the mesh frequency at a varying-compliance frequency N_b ω_c (MODELS.md §4.6
    exact test 3), and both shafts' stand out."""
    prm = _params(omega=1.0, force=0.08)
    T = MODEL.period(prm)
    n = 240
    periods = 200
    res = integrate(
        MODEL,
        MODEL.pack(prm),
        T,
        False,
        sb.default_initial_state(prm),
        steps_per_period=n,
        transient_periods=100,
        periods=periods,
        history_stride=4,
        history_observables=True,
    )
    assert res.status == 0
    force = res.history[:, 38 + MODEL.observables.index("bearing_force_b11")]
    amp = np.abs(np.fft.rfft((force - force.mean()) * np.hanning(len(force))))
    order = np.arange(len(amp)) / periods  # multiples of the mesh frequency
    band = (order > 0.05) & (order < 0.95)
    peak = order[band][np.argmax(amp[band])]
    orders = dict(sb.excitation_orders(prm))
    vc1, vc2 = orders["VC1"], orders["VC2"]
    assert vc1 == pytest.approx(14 * bearing("7206C").cage_speed_ratio() / 12, rel=1e-12)
    assert vc2 == pytest.approx(vc1 * 12 / 48, rel=1e-12)
    # the largest peak below the mesh frequency is a ball-pass frequency (the gear shaft's
    # modulates the whole pair) and both stand out of the band by ten times its median
    assert min(abs(peak - vc1), abs(peak - vc2)) <= 1.0 / periods
    for vc in (vc1, vc2):
        near = np.abs(order - vc) <= 1.0 / periods
        assert amp[near].max() > 10 * np.median(amp[band])


def test_configs_validate_and_experiment_table(tmp_path):
    """Both seed-003 studies validate; the experiment study (on short settings) prints the
    comparison table with the measured values and the relative errors."""
    runner = CliRunner()
    for name in ("sbg_bearings_force.yaml", "sbg_bearings_experiment.yaml"):
        res = runner.invoke(main, ["validate", str(CONFIGS / name)])
        assert res.exit_code == 0, res.output
    out = tmp_path / "exp.h5"
    res = runner.invoke(
        main,
        [
            "run",
            str(CONFIGS / "sbg_bearings_experiment.yaml"),
            "--out",
            str(out),
            "-q",
            "-j",
            "1",
            "--set",
            "solver.transient_periods=20",
            "--set",
            "solver.periods=20",
        ],
    )
    assert res.exit_code == 0, res.output
    res = runner.invoke(main, ["table", str(out), "--which", "comparison", "--csv"])
    assert res.exit_code == 0, res.output
    rows = [r.split(",") for r in res.output.strip().splitlines()]
    assert rows[0][:4] == ["case", "value", "measured", "seed model"]
    assert [r[2] for r in rows[1:]] == ["4.59", "8.88", "12.41"]
    assert [r[4] for r in rows[1:]] == ["+8.5 %", "+7.2 %", "+8.6 %"]
    for r in rows[1:]:
        rms, mean_abs = float(r[5]), float(r[7])
        assert 0 < mean_abs < rms  # mean |a| ≤ RMS (Cauchy–Schwarz), strictly for a non-constant a


def test_observables_are_the_right_hand_side_in_si():
    """The acceleration observable is the X2 row of the right-hand side in m/s², its helper
    squares to |a| (so its RMS² is the mean |a|), the ball-force observables are the radial
    Hertz forces of b11 (X, Z) and b21 (Y, Z) in N."""
    prm = _params(omega=1.0, force=0.04)
    p = MODEL.pack(prm)
    rng = np.random.default_rng(8)
    y0 = sb.default_initial_state(prm)
    for _ in range(5):
        y = y0 + rng.normal(scale=0.2, size=38)
        tau = rng.uniform(0, 30)
        e, _, dy = _field_at(tau, y, p)
        out = np.empty(len(MODEL.observables))
        sb.observables(tau, y, e, p, out)
        a = dy[19 + 3] * prm["acceleration_unit"]
        assert out[3] == pytest.approx(a, rel=1e-12, abs=1e-12)
        assert out[4] ** 2 == pytest.approx(abs(a), rel=1e-12) and np.sign(out[4]) == np.sign(a)
        hertz, _ = sb.hertz_force(prm, y[:19], (math.atan2(e[4], e[3]), math.atan2(e[6], e[5])))
        unit = prm["force_unit"]
        assert out[5] == pytest.approx(math.hypot(hertz[7], hertz[9]) * unit, rel=1e-9)
        assert out[6] == pytest.approx(math.hypot(hertz[14], hertz[15]) * unit, rel=1e-9)
