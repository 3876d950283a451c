"""Kernel level: the numerics that decide correctness (DESIGN.md, "Numerics that decide
correctness"), for the fixed-step RK4 with located switching crossings.

The independent reference is an event-located hybrid integration with scipy's DOP853: the
vector field is written out again here in plain Python from the seed's equation (seed 000,
§1.4), integrated on one smooth branch at a time, stopped at every crossing of λ = ±b located by
scipy's event root finder, and restarted there on the new branch. It shares no code with the
kernel or with the model's numba functions.

Parameter points used below (d3 = 0.634, other parameters the seed's §2 defaults):

* ωh = 1,   b = 0.5:  period-1 orbit, 4 crossings per period, LLE = −ζh d3 (complex multipliers)
* ωh = 1,   b = 1.85: periodic orbit with real multipliers, LLE ≈ −0.00544 (≠ −ζh d3)
* ωh = 1.3, b = 1.5:  chaotic (the window is b ≈ 1.06 … 1.96 at ωh = 1.3), LLE ≈ +0.054
* ωh = 1, fv amplitude 0.2, b = 0.9: contact is never lost, the equation is linear
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from gearsweep.models import get_model
from gearsweep.solvers import status as st
from gearsweep.solvers.point import initial_tangents, integrate, monodromy

MODEL = get_model("sbg_mesh")
D3 = 0.634
ZETA = 0.05


def _params(omega: float = 1.0, backlash: float = 0.5, **overrides) -> dict:
    prm = MODEL.defaults()
    prm.update(d3=D3, zeta=ZETA, omega=omega, backlash=backlash)
    prm.update(overrides)
    return prm


def _point(prm: dict):
    return (
        MODEL.pack(prm),
        MODEL.period(prm),
        MODEL.periodic_excitation(prm),
        MODEL.default_initial_state(prm),
    )


class HybridReference:
    """λ'' + 2 ζh d3 λ' + κh(τ) d3 f(λ) = fm + fv(τ) + fe(τ) (seed 000, §1.4), with scipy.

    ``region`` is +1 in drive-side contact (λ > b, f = λ − b), 0 in the dead zone (f = 0) and
    −1 in back-side contact (λ < −b, f = λ + b). The state may carry one tangent vector (4
    components); its equation uses the Jacobian of the current region, which is all that is
    needed because the field is continuous at λ = ±b (no saltation).
    """

    def __init__(self, prm: dict, rtol: float = 1e-13, atol: float = 1e-13):
        assert prm["backlash"] > 0.0, "b = 0 has no dead zone; integrate it without events"
        self.zeta = float(prm["zeta"])
        self.d3 = float(prm["d3"])
        self.b = float(prm["backlash"])
        self.fm = float(prm["force_mean"])
        self.w = float(prm["omega"])
        wf = prm.get("omega_force")
        self.wf = self.w if wf is None else float(wf)
        self.kh = [
            (r, float(a), float(ph))
            for r, (a, ph) in enumerate(prm["stiffness_harmonics"], start=1)
        ]
        self.fh = [
            (r, float(a), float(ph)) for r, (a, ph) in enumerate(prm["force_harmonics"], start=1)
        ]
        self.eh = [
            (r, float(a), float(ph)) for r, (a, ph) in enumerate(prm["error_harmonics"], start=1)
        ]
        self.rtol = rtol
        self.atol = atol

    def region_of(self, lam: float) -> int:
        # same convention as the kernel: on a surface (g = 0) counts as the positive side
        if lam - self.b >= 0.0:
            return 1
        if lam + self.b < 0.0:
            return -1
        return 0

    def _field(self, region: int):
        c = 2.0 * self.zeta * self.d3
        d3 = self.d3
        slope = 0.0 if region == 0 else 1.0
        offset = {1: -self.b, 0: 0.0, -1: self.b}[region]
        w, wf, kh, fh, eh, fm = self.w, self.wf, self.kh, self.fh, self.eh, self.fm

        def f(t, y):
            kappa = 1.0
            for r, a, ph in kh:
                kappa += a * math.cos(r * w * t + ph)
            force = fm
            for r, a, ph in fh:
                force += a * math.cos(r * wf * t + ph)
            for r, a, ph in eh:
                force += a * (r * w) ** 2 * math.cos(r * w * t + ph)
            k = kappa * d3 * slope
            out = [y[1], force - c * y[1] - k * (y[0] + offset)]
            if len(y) == 4:
                out += [y[3], -k * y[2] - c * y[3]]
            return out

        return f

    def _events(self, region: int):
        """Terminal events leaving ``region``, with the region entered through each."""

        def surface(shift: float, direction: int):
            def g(t, y):
                return y[0] + shift

            g.terminal = True
            g.direction = direction
            return g

        b = self.b
        if region == 1:
            return [surface(-b, -1)], [0]
        if region == -1:
            return [surface(b, 1)], [0]
        return [surface(-b, 1), surface(b, -1)], [1, -1]

    def flow(self, t0: float, t1: float, y, region: int) -> tuple[np.ndarray, int, int]:
        """State at t1 from state y at t0 in ``region``; returns (y, region, crossings)."""
        y = np.asarray(y, dtype=float)
        t = t0
        n = 0
        while True:
            events, entered = self._events(region)
            sol = solve_ivp(
                self._field(region),
                (t, t1),
                y,
                method="DOP853",
                rtol=self.rtol,
                atol=self.atol,
                events=events,
            )
            assert sol.status >= 0, sol.message
            if sol.status == 0:
                return sol.y[:, -1], region, n
            i = next(i for i, te in enumerate(sol.t_events) if len(te))
            t = float(sol.t_events[i][0])
            y = sol.y_events[i][0]
            region = entered[i]
            n += 1
            if t >= t1:
                return y, region, n

    def lyapunov(self, y0, period: float, transient: int, periods: int) -> tuple[float, int]:
        """Largest exponent (Benettin): one tangent vector, renormalized every period."""
        z = np.concatenate([np.asarray(y0, float), initial_tangents(2, 1)[:, 0]])
        region = self.region_of(z[0])
        acc = 0.0
        crossings = 0
        for k in range(transient + periods):
            z, region, n = self.flow(k * period, (k + 1) * period, z, region)
            crossings += n
            norm = math.hypot(z[2], z[3])
            z[2:] /= norm
            if k >= transient:
                acc += math.log(norm)
        return acc / (periods * period), crossings


def _slope(ns, errs) -> float:
    return -float(np.polyfit(np.log(ns), np.log(errs), 1)[0])


STEPS = [32, 64, 128, 256, 512]
# (ωh, b, periods): trajectories from the default initial state that cross the kinks
CROSSING_CASES = [(1.0, 0.5, 3), (1.3, 1.5, 2)]


def _final_errors(prm, periods, locate):
    p, T, periodic, y0 = _point(prm)
    ref = HybridReference(prm)
    y_ref, _, n_ref = ref.flow(0.0, periods * T, y0, ref.region_of(y0[0]))
    errs, events = [], []
    for n in STEPS:
        res = integrate(
            MODEL,
            p,
            T,
            periodic,
            y0,
            steps_per_period=n,
            transient_periods=0,
            periods=periods,
            exponents=0,
            locate=locate,
            rms=False,
            max_poincare=1,
        )
        assert res.status == 0, res.message
        errs.append(float(np.max(np.abs(res.final_state - y_ref))))
        events.append(res.n_events)
    return np.array(errs), events, n_ref


# ---------------------------------------------------------------------- 1. convergence order


@pytest.mark.parametrize(("omega", "b", "periods"), CROSSING_CASES)
def test_located_rk4_is_fourth_order_across_kinks(omega, b, periods):
    errs, events, n_ref = _final_errors(_params(omega, b), periods, locate=True)
    assert n_ref >= 4, "the test trajectory must cross the kinks"
    # every crossing the reference sees is located by the kernel, at every step size
    assert events == [n_ref] * len(STEPS)
    slope = _slope(STEPS, errs)
    assert 3.6 <= slope <= 4.4, (slope, errs)
    assert errs[-1] < 1e-8


@pytest.mark.parametrize(("omega", "b", "periods"), CROSSING_CASES)
def test_plain_fixed_step_loses_order(omega, b, periods):
    """Without locating, a step that straddles a kink is low order (DESIGN.md)."""
    prm = _params(omega, b)
    located, _, _ = _final_errors(prm, periods, locate=True)
    plain, events, _ = _final_errors(prm, periods, locate=False)
    assert events == [0] * len(STEPS)
    assert _slope(STEPS, plain) < 3.0, plain
    assert plain[-1] >= 100.0 * located[-1], (plain, located)


def test_zero_backlash_coincident_surfaces():
    """b = 0: both switching surfaces coincide at λ = 0 and switch together; the field is the
    smooth linear one (f = λ), so a plain DOP853 run without events is the reference."""
    prm = _params(1.0, 0.0)
    p, T, periodic, y0 = _point(prm)
    periods = 3
    c = 2 * ZETA * D3

    def field(t, y):
        kappa = 1.0 + 0.2 * math.cos(t)
        force = 0.5 + 2.092 * math.cos(t)
        return [y[1], force - c * y[1] - kappa * D3 * y[0]]

    sol = solve_ivp(field, (0.0, periods * T), y0, method="DOP853", rtol=1e-13, atol=1e-13)
    y_ref = sol.y[:, -1]
    errs = []
    for n in STEPS:
        res = integrate(
            MODEL,
            p,
            T,
            periodic,
            y0,
            steps_per_period=n,
            transient_periods=0,
            periods=periods,
            exponents=0,
            rms=False,
            max_poincare=1,
        )
        assert res.status == 0, res.message
        assert res.n_events >= 4
        errs.append(float(np.max(np.abs(res.final_state - y_ref))))
    assert 3.6 <= _slope(STEPS, errs) <= 4.4, errs
    assert errs[-1] < 1e-8


# --------------------------------------------------------------------- 2. linear invariants


def test_always_contact_exponents_are_minus_zeta_d3():
    """Contact never lost: the variational equation is a damped Hill equation; outside its
    resonance tongues both exponents are −ζh d3 (seed 000: E[LLE] = −0.0317 at σ² = 0)."""
    prm = _params(1.0, 0.9, force_harmonics=[[0.2, 0.0]])
    p, T, periodic, y0 = _point(prm)
    res = integrate(MODEL, p, T, periodic, y0, transient_periods=100, periods=1000, exponents=2)
    assert res.status == 0, res.message
    assert res.n_events == 0
    assert res.poincare[:, 0].min() > 0.9  # λ stays in drive-side contact
    np.testing.assert_allclose(res.lyapunov, [-ZETA * D3] * 2, atol=1e-4)
    assert abs(res.lyapunov.sum() + 2 * ZETA * D3) < 1e-9


@pytest.mark.parametrize(
    ("omega", "b"),
    [(1.0, 0.0), (1.0, 0.5), (1.0, 1.85), (1.3, 0.5), (1.3, 1.5), (1.3, 1.85)],
)
def test_exponent_sum_is_mean_trace(omega, b):
    """tr J = −2 ζh d3 on every branch, so λ1 + λ2 = −2 ζh d3 for any b, chaotic included."""
    prm = _params(omega, b)
    p, T, periodic, y0 = _point(prm)
    res = integrate(MODEL, p, T, periodic, y0, transient_periods=100, periods=1000, exponents=2)
    assert res.status == 0, res.message
    assert res.n_events > 0
    assert abs(res.lyapunov.sum() + 2 * ZETA * D3) < 1e-9, res.lyapunov
    if (omega, b) == (1.3, 1.5):
        assert res.lyapunov[0] > 0.03  # the sum holds on a chaotic attractor too


# ----------------------------------------------------------------- 3. Liouville, monodromy


def _on_attractor(prm, transient=20):
    p, T, periodic, y0 = _point(prm)
    res = integrate(
        MODEL,
        p,
        T,
        periodic,
        y0,
        transient_periods=transient,
        periods=1,
        exponents=0,
        rms=False,
        max_poincare=1,
    )
    assert res.status == 0
    return p, T, periodic, res.final_state


@pytest.mark.parametrize(("omega", "b"), [(1.0, 0.5), (1.0, 1.85), (1.3, 1.85)])
def test_liouville_monodromy_determinant(omega, b):
    """det M = exp(∫ tr J dτ) = exp(−2 ζh d3 T) over one period with crossings."""
    prm = _params(omega, b)
    p, T, periodic, y1 = _on_attractor(prm)
    crossing = integrate(
        MODEL,
        p,
        T,
        periodic,
        y1,
        transient_periods=0,
        periods=1,
        exponents=0,
        rms=False,
        max_poincare=1,
    )
    assert crossing.n_events >= 2
    expected = math.exp(-2 * ZETA * D3 * T)
    # RK4's determinant error is O(h⁴): ~2e-9 at 256 steps, ~1e-11 at 1024
    _, m256, s256 = monodromy(MODEL, p, T, periodic, y1, steps_per_period=256)
    _, m1024, s1024 = monodromy(MODEL, p, T, periodic, y1, steps_per_period=1024)
    assert s256 == 0 and s1024 == 0
    assert abs(np.linalg.det(m256) / expected - 1.0) < 1e-8
    assert abs(np.linalg.det(m1024) / expected - 1.0) < 1e-10


def test_monodromy_vs_finite_differences_and_scipy():
    """M from the tangent vectors = derivative of the period map y0 -> y(T), across crossings."""
    prm = _params(1.0, 0.5)
    p, T, periodic, y1 = _on_attractor(prm)
    y_T, M, status = monodromy(MODEL, p, T, periodic, y1)
    assert status == 0
    fd = np.empty((2, 2))
    delta = 1e-5
    for j in range(2):
        d = np.zeros(2)
        d[j] = delta
        plus, _, _ = monodromy(MODEL, p, T, periodic, y1 + d)
        minus, _, _ = monodromy(MODEL, p, T, periodic, y1 - d)
        fd[:, j] = (plus - minus) / (2 * delta)
    np.testing.assert_allclose(M, fd, rtol=0, atol=1e-7)
    # and against the reference's variational equation (two tangent columns)
    ref = HybridReference(prm)
    m_ref = np.empty((2, 2))
    for j in range(2):
        z, _, n = ref.flow(0.0, T, np.concatenate([y1, np.eye(2)[j]]), ref.region_of(y1[0]))
        assert n == 4
        m_ref[:, j] = z[2:]
        np.testing.assert_allclose(z[:2], y_T, rtol=0, atol=1e-7)
    np.testing.assert_allclose(M, m_ref, rtol=0, atol=1e-7)
    assert np.abs(M).max() > 0.5  # not a degenerate matrix


# ---------------------------------------------------------------- 4. LLE against scipy


def _lle_pair(prm, transient, periods):
    p, T, periodic, y0 = _point(prm)
    res = integrate(
        MODEL, p, T, periodic, y0, transient_periods=transient, periods=periods, exponents=1
    )
    assert res.status == 0, res.message
    ref = HybridReference(prm, rtol=1e-10, atol=1e-12)
    lle_ref, crossings = ref.lyapunov(y0, T, transient, periods)
    return float(res.lyapunov[0]), lle_ref, res.n_events, crossings


@pytest.mark.parametrize(("omega", "b"), [(1.0, 1.85), (1.0, 0.5)])
def test_lle_periodic_vs_scipy(omega, b):
    ours, ref, n_ours, n_ref = _lle_pair(_params(omega, b), 100, 400)
    assert n_ours == n_ref > 0
    assert ours < -1e-3 and ref < -1e-3
    assert abs(ours - ref) < 1e-6, (ours, ref)
    if b == 1.85:
        # real Floquet multipliers: the answer is not the trivial −ζh d3
        assert abs(ours + ZETA * D3) > 0.02


def test_lle_chaotic_vs_scipy():
    """Chaotic: finite-time exponents agree only statistically (the two trajectories part
    after ~100 periods); with 3000 periods the spread of one estimate is ~2 %."""
    ours, ref, _, _ = _lle_pair(_params(1.3, 1.5), 100, 3000)
    assert ours > 0.03 and ref > 0.03, (ours, ref)
    assert abs(ours - ref) <= 0.10 * abs(ref), (ours, ref)


@pytest.mark.slow
def test_lle_chaotic_vs_scipy_long():
    ours, ref, _, _ = _lle_pair(_params(1.3, 1.5), 100, 10000)
    assert ours > 0.03 and ref > 0.03, (ours, ref)
    assert abs(ours - ref) <= 0.05 * abs(ref), (ours, ref)


# ------------------------------------------------------------------------ 6. status codes


def _failed(res: object, code: int, total: int):
    assert res.status == code, (res.status, res.message)
    assert res.message == st.MESSAGES[code]
    assert np.all(np.isnan(res.lyapunov))
    assert res.periods_done < total


def test_negative_damping_runs_away_with_status():
    prm = _params(1.0, 0.5)
    p, T, periodic, y0 = _point(prm)
    p = p.copy()
    p[0] = -0.5  # ζh < 0, hand-packed past the validator
    res = integrate(MODEL, p, T, periodic, y0, transient_periods=100, periods=200, exponents=2)
    _failed(res, st.RUNAWAY, 300)


def test_nonfinite_state_reports_status():
    prm = _params(1.0, 0.5, force_harmonics=[[1e308, 0.0]])
    p, T, periodic, y0 = _point(prm)
    res = integrate(
        MODEL, p, T, periodic, y0, steps_per_period=1, transient_periods=10, periods=20, exponents=1
    )
    _failed(res, st.NONFINITE, 30)
    prm = _params(1.0, 0.5, force_mean=float("nan"))
    p, T, periodic, y0 = _point(prm)
    res = integrate(
        MODEL, p, T, periodic, np.array([1.0, 0.0]), transient_periods=1, periods=2, exponents=1
    )
    _failed(res, st.NONFINITE, 3)


def test_switch_limit_reports_status():
    prm = _params(1.0, 0.5)
    p, T, periodic, y0 = _point(prm)
    res = integrate(MODEL, p, T, periodic, y0, transient_periods=5, periods=10, max_switches=0)
    _failed(res, st.SWITCH_LIMIT, 15)
