"""Model level: the reduced spiral bevel mesh equation of seed 000, §1.2–§2
(gearsweep.models.sbg_mesh).

Every expected value here is computed from the formulas of the module docstring (and of the
seed), written out again in plain Python, never from the model's own functions.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from gearsweep.models import get_model
from gearsweep.models import sbg_mesh as sm

MODEL = get_model("sbg_mesh")

# Several harmonics of each kind, non-zero phases, ωF ≠ ωh: every term of the excitation counts.
RICH = {
    "zeta": 0.07,
    "d3": 0.634,
    "stiffness_harmonics": [[0.2, 0.3], [0.05, -1.1], [0.01, 2.0]],
    "force_mean": 0.45,
    "force_harmonics": [[2.092, 0.1], [0.3, 0.7]],
    "error_harmonics": [[0.01, 0.2], [0.004, 1.3]],
    "omega": 1.3,
    "omega_force": 2.6,
    "backlash": 0.8,
}


def _params(**overrides) -> dict:
    prm = MODEL.defaults()
    prm["d3"] = 0.634
    prm.update(overrides)
    return prm


def _signs(y: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Branch signs as the kernel sets them: +1 where g_i >= 0, else -1."""
    g = np.empty(MODEL.n_switch)
    sm.switching(0.0, y, p, g)
    return np.where(g >= 0.0, 1.0, -1.0)


def _rhs(y, e, p, s) -> np.ndarray:
    dy = np.empty(MODEL.dim)
    sm.rhs(np.asarray(y, float), np.asarray(e, float), p, np.asarray(s, float), dy)
    return dy


def _jac(y, e, p, s) -> np.ndarray:
    jac = np.empty((MODEL.dim, MODEL.dim))
    sm.jacobian(np.asarray(y, float), np.asarray(e, float), p, np.asarray(s, float), jac)
    return jac


def _excitation(tau: float, p: np.ndarray) -> np.ndarray:
    e = np.empty(MODEL.n_excitation)
    sm.excitation(float(tau), p, e)
    return e


def _backlash_f(lam: float, b: float) -> float:
    """Seed 000, §1.2 / §1.4: dead-zone function."""
    if lam > b:
        return lam - b
    if lam < -b:
        return lam + b
    return 0.0


def _hand_excitation(tau: float, prm: dict) -> tuple[float, float]:
    """κh(τ) and fm + fv(τ) + fe(τ) from the module docstring."""
    w = prm["omega"]
    wf = w if prm.get("omega_force") is None else prm["omega_force"]
    kappa = 1.0
    for r, (a, phi) in enumerate(prm["stiffness_harmonics"], start=1):
        kappa += a * math.cos(r * w * tau + phi)
    force = prm["force_mean"]
    for r, (a, phi) in enumerate(prm["force_harmonics"], start=1):
        force += a * math.cos(r * wf * tau + phi)
    for r, (e_r, phi) in enumerate(prm["error_harmonics"], start=1):
        # fe = −e''(τ) for e(τ) = Σ E_r cos(r ωh τ + φ_r)
        force += e_r * (r * w) ** 2 * math.cos(r * w * tau + phi)
    return kappa, force


# --------------------------------------------------------------------------- backlash function


@pytest.mark.parametrize("b", [0.9, 0.35, 1.7])
def test_backlash_function_three_regions(b):
    """With κ = 1, force 0, ζ = 0: dy[1] = −d3 f(λ), f = λ−b, 0, λ+b (seed 000, §1.2)."""
    p = MODEL.pack(_params(backlash=b, zeta=0.0))
    d3 = p[1]
    e = np.array([1.0, 0.0])
    lams = np.concatenate([np.linspace(-3 * b - 1, 3 * b + 1, 41), [b + 1e-9, -b - 1e-9]])
    regions = set()
    for lam in lams:
        y = np.array([lam, 0.37])
        s = _signs(y, p)
        dy = _rhs(y, e, p, s)
        assert dy[0] == 0.37
        f = -dy[1] / d3
        assert f == pytest.approx(_backlash_f(lam, b), abs=1e-14)
        regions.add(int(np.sign(round(f, 12))))
    assert regions == {-1, 0, 1}
    # explicit points in each region
    for lam, f_exp in [(b + 0.5, 0.5), (0.0, 0.0), (0.5 * b, 0.0), (-b - 0.25, -0.25)]:
        y = np.array([lam, 0.0])
        assert -_rhs(y, e, p, _signs(y, p))[1] / d3 == pytest.approx(f_exp, abs=1e-14)


@pytest.mark.parametrize("b", [0.9, 0.35])
def test_backlash_function_continuous_at_kinks(b):
    """Both branches adjoining λ = ±b give f = 0 there: the field is continuous at the kinks."""
    p = MODEL.pack(_params(backlash=b, zeta=0.0))
    e = np.array([1.0, 0.0])
    for lam, branches in [
        (b, [(1.0, 1.0), (-1.0, 1.0)]),  # drive-side contact / dead zone
        (-b, [(-1.0, 1.0), (-1.0, -1.0)]),  # dead zone / back-side contact
    ]:
        vals = [_rhs(np.array([lam, 0.0]), e, p, s)[1] for s in branches]
        assert vals[0] == pytest.approx(0.0, abs=1e-15)
        assert vals[1] == pytest.approx(0.0, abs=1e-15)
        # slopes differ: 1 on the contact side, 0 in the dead zone
        dfs = [-_jac(np.array([lam, 0.0]), e, p, s)[1, 0] / p[1] for s in branches]
        assert sorted(dfs) == [0.0, 1.0]
        # one-sided limits close to the kink agree with the value on it
        for eps in (1e-6, -1e-6):
            y = np.array([lam + eps, 0.0])
            assert abs(_rhs(y, e, p, _signs(y, p))[1]) <= p[1] * 1e-6 * (1 + 1e-9)


def test_zero_backlash_is_linear():
    """b = 0: the dead zone vanishes and f(λ) = λ on both contact branches."""
    p = MODEL.pack(_params(backlash=0.0, zeta=0.0))
    e = np.array([1.0, 0.0])
    for lam in np.linspace(-2.0, 2.0, 17):
        y = np.array([lam, 0.0])
        assert -_rhs(y, e, p, _signs(y, p))[1] / p[1] == pytest.approx(lam, abs=1e-15)
        for s in [(1.0, 1.0), (-1.0, -1.0)]:
            assert -_rhs(y, e, p, s)[1] / p[1] == pytest.approx(lam, abs=1e-15)


# ------------------------------------------------------------------------ excitation and rhs


@pytest.mark.parametrize("tau", [0.0, 0.3, 1.7, 4.2, 11.9, -2.5])
def test_excitation_matches_formula(tau):
    p = MODEL.pack(RICH)
    kappa, force = _hand_excitation(tau, RICH)
    e = _excitation(tau, p)
    assert e[0] == pytest.approx(kappa, rel=1e-14, abs=1e-14)
    assert e[1] == pytest.approx(force, rel=1e-13, abs=1e-13)


def test_excitation_terms_separately():
    """Each kind of harmonic on its own, so that a swapped frequency cannot hide in a sum."""
    tau = 0.77
    base = dict(RICH, stiffness_harmonics=[], force_harmonics=[], error_harmonics=[])
    e = _excitation(tau, MODEL.pack(base))
    assert tuple(e) == (1.0, RICH["force_mean"])
    # force harmonics run at ωF = 2.6, not at ωh = 1.3
    prm = dict(base, force_harmonics=[[0.0, 0.0], [1.0, 0.4]])
    e = _excitation(tau, MODEL.pack(prm))
    assert e[1] - prm["force_mean"] == pytest.approx(math.cos(2 * 2.6 * tau + 0.4), rel=1e-14)
    # error harmonics run at ωh and carry the factor (r ωh)²
    prm = dict(base, error_harmonics=[[0.0, 0.0], [0.01, -0.5]])
    e = _excitation(tau, MODEL.pack(prm))
    expected = 0.01 * (2 * 1.3) ** 2 * math.cos(2 * 1.3 * tau - 0.5)
    assert e[1] - prm["force_mean"] == pytest.approx(expected, rel=1e-14)
    # stiffness harmonics at ωh
    prm = dict(base, stiffness_harmonics=[[0.0, 0.0], [0.0, 0.0], [0.1, 0.25]])
    e = _excitation(tau, MODEL.pack(prm))
    assert e[0] - 1.0 == pytest.approx(0.1 * math.cos(3 * 1.3 * tau + 0.25), rel=1e-14)


def test_omega_force_null_means_mesh_frequency():
    tau = 2.2
    prm = dict(RICH, omega_force=None)
    kappa, force = _hand_excitation(tau, prm)
    e = _excitation(tau, MODEL.pack(prm))
    assert e[1] == pytest.approx(force, rel=1e-13)
    assert e[0] == pytest.approx(kappa, rel=1e-14)


@pytest.mark.parametrize(
    "y", [(2.3, -0.4), (0.8, 1.9), (0.1, -0.2), (-0.8, 0.05), (-1.5, 0.6), (-4.0, -3.0)]
)
@pytest.mark.parametrize("tau", [0.0, 1.234, 5.5])
def test_rhs_matches_hand_calculation(y, tau):
    """dy = (λ', fm + fv + fe − 2 ζh d3 λ' − κh d3 f(λ)) with the full excitation (§1.4)."""
    p = MODEL.pack(RICH)
    lam, v = y
    kappa, force = _hand_excitation(tau, RICH)
    d3, zeta, b = RICH["d3"], RICH["zeta"], RICH["backlash"]
    expected = np.array([v, force - 2 * zeta * d3 * v - kappa * d3 * _backlash_f(lam, b)])
    y = np.array(y, float)
    dy = _rhs(y, _excitation(tau, p), p, _signs(y, p))
    np.testing.assert_allclose(dy, expected, rtol=1e-13, atol=1e-13)


# -------------------------------------------------------------------------------- Jacobian


def _central_jacobian(y, e, p, s, h=1e-6):
    n = len(y)
    out = np.empty((n, n))
    for j in range(n):
        dy = np.zeros(n)
        dy[j] = h * max(1.0, abs(y[j]))
        out[:, j] = (_rhs(y + dy, e, p, s) - _rhs(y - dy, e, p, s)) / (2 * dy[j])
    return out


@pytest.mark.parametrize(
    "s", [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0)], ids=["drive", "dead_zone", "back"]
)
def test_jacobian_vs_finite_differences_each_branch(s):
    """On a fixed branch the field is smooth in y; check at states on and off that branch."""
    p = MODEL.pack(RICH)
    rng = np.random.default_rng(12)
    for _ in range(8):
        y = rng.normal(scale=1.5, size=MODEL.dim)
        e = _excitation(rng.uniform(0, 10), p)
        jac = _jac(y, e, p, s)
        np.testing.assert_allclose(jac, _central_jacobian(y, e, p, s), rtol=1e-8, atol=1e-9)
    # and the exact values: [[0, 1], [−κh d3 f', −2 ζh d3]]
    e = np.array([1.3, 0.0])
    df = 0.0 if s == (-1.0, 1.0) else 1.0
    expected = [[0.0, 1.0], [-1.3 * 0.634 * df, -2 * 0.07 * 0.634]]
    np.testing.assert_allclose(_jac(np.array([0.1, 0.2]), e, p, s), expected, rtol=1e-15)


def test_switching_functions():
    p = MODEL.pack(RICH)
    g = np.empty(2)
    sm.switching(0.0, np.array([1.1, -7.0]), p, g)
    np.testing.assert_allclose(g, [1.1 - 0.8, 1.1 + 0.8], rtol=1e-15)


# ------------------------------------------------------------------------- d3, pack, period


def test_d3_from_pressure_and_spiral_angles():
    """d3 = cos αn cos βm (seed 000, §1.2, F_z = d3 F_n)."""
    prm = _params(d3=None, pressure_angle_deg=20.0, spiral_angle_deg=35.0)
    expected = math.cos(math.radians(20.0)) * math.cos(math.radians(35.0))
    assert expected == pytest.approx(0.769751, abs=1e-6)
    assert sm.resolve_d3(prm) == pytest.approx(expected, rel=1e-15)
    assert MODEL.pack(prm)[1] == pytest.approx(expected, rel=1e-15)
    assert MODEL.derived(prm)["d3"] == pytest.approx(expected, rel=1e-15)
    assert MODEL.cross_check(prm) is None
    # d3 enters the equation: damping and stiffness terms both scale with it
    jac = _jac(np.array([2.0, 0.0]), np.array([1.0, 0.0]), MODEL.pack(prm), (1.0, 1.0))
    assert jac[1, 0] == pytest.approx(-expected, rel=1e-15)
    assert jac[1, 1] == pytest.approx(-2 * prm["zeta"] * expected, rel=1e-15)


def test_d3_direct_default_and_conflicts():
    assert sm.resolve_d3(_params(d3=0.5)) == 0.5
    assert sm.resolve_d3(_params(d3=None)) == 1.0
    both = _params(d3=0.5, pressure_angle_deg=20.0, spiral_angle_deg=35.0)
    assert "d3" in MODEL.cross_check(both)
    one = _params(d3=None, pressure_angle_deg=20.0)
    assert MODEL.cross_check(one) is not None


def test_d3_from_right_angle_is_rejected():
    # cos(radians(90)) = 6.1e-17: must not pass as a positive d3 (no stiffness, no damping)
    prm = _params(d3=None, pressure_angle_deg=90.0, spiral_angle_deg=0.0)
    assert "d3" in MODEL.cross_check(prm)


def test_pack_layout_round_trip():
    p = MODEL.pack(RICH)
    assert p.dtype == np.float64 and p.ndim == 1
    nk, nf, ne = (
        len(RICH["stiffness_harmonics"]),
        len(RICH["force_harmonics"]),
        len(RICH["error_harmonics"]),
    )
    assert p.shape == (10 + 2 * (nk + nf + ne),)
    header = [
        RICH["zeta"],
        RICH["d3"],
        RICH["backlash"],
        RICH["force_mean"],
        RICH["omega"],
        RICH["omega_force"],
        nk,
        nf,
        ne,
        1.0,  # mean of κh (a stiffness_table may set another)
    ]
    np.testing.assert_array_equal(p[:10], header)
    pairs = p[10:].reshape(-1, 2)
    np.testing.assert_array_equal(pairs[:nk], RICH["stiffness_harmonics"])
    np.testing.assert_array_equal(pairs[nk : nk + nf], RICH["force_harmonics"])
    w = RICH["omega"]
    for r, (row, (e_r, phi)) in enumerate(
        zip(pairs[nk + nf :], RICH["error_harmonics"], strict=True), start=1
    ):
        assert row[0] == pytest.approx(e_r * (r * w) ** 2, rel=1e-15)
        assert row[1] == phi
    # no harmonics at all, and ωF null -> ωh
    bare = dict(
        RICH, stiffness_harmonics=[], force_harmonics=[], error_harmonics=[], omega_force=None
    )
    q = MODEL.pack(bare)
    assert q.shape == (10,)
    assert q[5] == RICH["omega"]
    assert tuple(q[6:9]) == (0.0, 0.0, 0.0)


def test_period_and_periodicity():
    w = 1.3
    base = _params(omega=w)
    assert MODEL.period(base) == pytest.approx(2 * math.pi / w, rel=1e-15)
    assert MODEL.periodic_excitation(base)
    # ωF = 2 ωh: common period 2π/ωh
    prm = dict(base, omega_force=2 * w)
    assert MODEL.period(prm) == pytest.approx(2 * math.pi / w, rel=1e-15)
    assert MODEL.periodic_excitation(prm)
    # ωh = 3 ωF: common period 2π/ωF
    prm = dict(base, omega_force=w / 3)
    assert MODEL.period(prm) == pytest.approx(2 * math.pi * 3 / w, rel=1e-12)
    assert MODEL.periodic_excitation(prm)
    # incommensurate: not periodic
    prm = dict(base, omega_force=w * math.sqrt(2))
    assert not MODEL.periodic_excitation(prm)
    # the excitation really repeats with the period it claims
    for prm in (dict(RICH), dict(RICH, omega_force=RICH["omega"] / 2)):
        assert MODEL.periodic_excitation(prm)
        p, T = MODEL.pack(prm), MODEL.period(prm)
        for tau in (0.1, 2.9):
            np.testing.assert_allclose(
                _excitation(tau + T, p), _excitation(tau, p), rtol=1e-12, atol=1e-12
            )


def test_default_initial_state_is_static_equilibrium():
    """λ = b + fm/d3, λ' = 0: with κ = 1 and no fluctuation the field vanishes there."""
    prm = _params(backlash=0.9)
    y0 = MODEL.default_initial_state(prm)
    np.testing.assert_allclose(y0, [0.9 + 0.5 / 0.634, 0.0], rtol=1e-15)
    p = MODEL.pack(prm)
    dy = _rhs(y0, np.array([1.0, prm["force_mean"]]), p, _signs(y0, p))
    np.testing.assert_allclose(dy, [0.0, 0.0], atol=1e-15)


def test_defaults_are_the_seed_parameters():
    """Seed 000, §2: fm = 0.5, fv amplitude 2.092, ε = 0.2, ωh = 1, ζh = 0.05, b in [0, 2]."""
    d = MODEL.defaults()
    assert d["force_mean"] == 0.5
    assert d["force_harmonics"] == [[2.092, 0.0]]
    assert d["stiffness_harmonics"] == [[0.2, 0.0]]
    assert d["omega"] == 1.0
    assert d["zeta"] == 0.05
    assert 0.0 <= d["backlash"] <= 2.0
    assert d["error_harmonics"] == []


def test_excitation_orders_in_multiples_of_the_forcing_frequency():
    """ωh alone when ωF = ωh; both, relative to 2π/period, otherwise (ωF = 2ωh: period 2π/ωh)."""
    from gearsweep.models import get_model

    model = get_model("sbg_mesh")
    params = model.defaults()
    assert model.excitation_order_list(params) == [("ωh", 1.0)]
    params.update(omega=1.0, omega_force=2.0)
    assert model.excitation_order_list(params) == [("ωh", 1.0), ("ωF", 2.0)]
    params.update(omega=2.0, omega_force=1.0)  # period 2π/ωF: ωh is its second harmonic
    assert model.excitation_order_list(params) == [("ωh", 2.0), ("ωF", 1.0)]
