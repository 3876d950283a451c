"""The engine is not tied to the 2-state seed-000 model: a 4-state model with two switching
surfaces, registered at test time, against scipy and the trace invariant."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from gearsweep.models import get_model, register_model, unregister_model
from gearsweep.solvers.point import integrate

PARAMS = {"zeta": 0.05, "k2": 2.0, "backlash": 0.3, "force": 1.5, "omega": 1.2}


@pytest.fixture(scope="module")
def model():
    register_model("coupled_backlash_test", "coupled_backlash_model")
    yield get_model("coupled_backlash_test")
    unregister_model("coupled_backlash_test")


def _scipy_final_state(y0, t_end, b):
    """Event-located reference: DOP853 restarted at every crossing of |x1 - x2| = b."""
    z, k2, F, w = PARAMS["zeta"], PARAMS["k2"], PARAMS["force"], PARAMS["omega"]

    def f_branch(d, branch):
        return (d - b) if branch > 0 else (d + b) if branch < 0 else 0.0

    def branch_of(d):
        return 1 if d > b else -1 if d < -b else 0

    t, y = 0.0, np.array(y0, float)
    branch = branch_of(y[0] - y[2])
    while t < t_end:

        def rhs(tt, yy, br=branch):
            f = f_branch(yy[0] - yy[2], br)
            return [
                yy[1],
                -2 * z * yy[1] - yy[0] - f + F * np.cos(w * tt),
                yy[3],
                -2 * z * yy[3] - k2 * yy[2] + f,
            ]

        up = lambda tt, yy: yy[0] - yy[2] - b  # noqa: E731
        lo = lambda tt, yy: yy[0] - yy[2] + b  # noqa: E731
        up.terminal = lo.terminal = True
        # only the crossings that leave the current branch (so a restart on a surface does
        # not stop again at once)
        up.direction = -1 if branch == 1 else 1
        lo.direction = 1 if branch == -1 else -1
        sol = solve_ivp(
            rhs, (t, t_end), y, method="DOP853", rtol=1e-13, atol=1e-13, events=[up, lo]
        )
        t, y = float(sol.t[-1]), sol.y[:, -1]
        if sol.status == 1:
            if len(sol.t_events[0]):
                branch = 0 if branch == 1 else 1
            else:
                branch = 0 if branch == -1 else -1
    return y


def test_four_state_model_matches_scipy(model):
    T = 2 * np.pi / PARAMS["omega"]
    y0 = np.array([0.5, 0.0, -0.2, 0.1])
    ref = _scipy_final_state(y0, 6 * T, PARAMS["backlash"])
    errs = []
    for n in (128, 256, 512):
        r = integrate(
            model,
            model.pack(PARAMS),
            T,
            True,
            y0,
            steps_per_period=n,
            transient_periods=0,
            periods=6,
            exponents=4,
        )
        assert r.status == 0 and r.n_events >= 6
        errs.append(np.max(np.abs(r.final_state - ref)))
    assert errs[-1] < 5e-8, errs
    slope = np.polyfit(np.log([128, 256, 512]), np.log(errs), 1)[0]
    assert -4.4 < slope < -3.6, (errs, slope)


def test_four_state_exponent_sum_is_trace(model):
    T = 2 * np.pi / PARAMS["omega"]
    r = integrate(
        model,
        model.pack(PARAMS),
        T,
        True,
        np.zeros(4),
        steps_per_period=512,
        transient_periods=50,
        periods=200,
        exponents=4,
    )
    assert r.status == 0 and r.n_events > 100
    np.testing.assert_allclose(r.lyapunov.sum(), -4 * PARAMS["zeta"], atol=1e-8)
