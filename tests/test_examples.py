"""The example plug-in models (examples/models/) as proofs of the engine, each against something
exact or independent:

* Duffing (smooth, no Jacobian given: finite differences): the two-trajectory exponent agrees
  with the same estimate computed by scipy DOP853 at rtol 1e-10; the variational exponent
  agrees with the two-trajectory one; the exponent sum is −δ (Liouville).
* impact oscillator (reset surface): the two exponents sum to −2ζ + 2ν ln r, ν the measured
  impact rate (Liouville between impacts, det S = r² per impact).
* friction oscillator (moving jump surface): the variational exponent with saltation matrices
  agrees with the two-trajectory exponent on periodic and chaotic points, and disagrees when
  the surface is treated as a kink (no saltation).
* Meissner's equation (time events): the kernel's monodromy matrix equals the product of
  matrix exponentials.

Every example study also runs end to end on short settings.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from gearsweep.config import load_study
from gearsweep.models import canonical_name, get_model
from gearsweep.runner import run_study
from gearsweep.solvers.point import initial_tangents, integrate, monodromy
from gearsweep.store import open_store

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def example_model(name: str):
    return get_model(canonical_name(str(EXAMPLES / "models" / f"{name}.py")))


def _run(model, prm, **kw):
    return integrate(
        model,
        model.pack(prm),
        model.period(prm),
        model.periodic_excitation(prm),
        kw.pop("y0", model.default_initial_state(prm)),
        **kw,
    )


# ------------------------------------------------------------------------ the studies run


@pytest.mark.parametrize(
    "name", ["duffing", "impact_oscillator", "friction_oscillator", "meissner"]
)
def test_example_study_runs(name, tmp_path):
    overrides = ["solver.transient_periods=20", "solver.periods=60"]
    if name == "meissner":
        overrides = ["solver.periods=10"]
    study = load_study(EXAMPLES / f"{name}.yaml", overrides)
    report = run_study(study, tmp_path / f"{name}.h5", jobs=1, quiet=True)
    assert report.exit_code == 0 and report.n_failed == 0
    with open_store(report.store) as r:
        header = r.header()
        assert header.complete
        for line in r.lines():
            assert line.done.all() and (line.status == 0).all()
            assert np.isfinite(line.lyapunov).all()
        assert all(p.status == 0 for p in r.points())
    assert header.model == get_model(study.model.name).name


def test_physical_inputs_are_converted_and_recorded(tmp_path):
    study = load_study(
        EXAMPLES / "impact_oscillator.yaml",
        ["solver.transient_periods=5", "solver.periods=10", "sweep=null", "points=null"],
    )
    prm = study.model.params
    # ζ = c / (2 √(k m)) = 10 / (2 · 100), ω = Ω / √(k/m) = 80 / 100, d = gap k / F = 0.5
    assert prm["zeta"] == pytest.approx(0.05, rel=1e-15)
    assert prm["omega"] == pytest.approx(0.8, rel=1e-15)
    assert prm["gap"] == pytest.approx(0.5, rel=1e-15)
    assert prm["force"] == 1.0
    report = run_study(study, tmp_path / "impact.h5", jobs=1, quiet=True)
    with open_store(report.store) as r:
        h = r.header()
    assert h.physical_params["stiffness"] == 1.0e4 and h.physical_params["gap"] == 5.0e-4
    assert h.model_params["gap"] == pytest.approx(0.5, rel=1e-15)


# ------------------------------------------------------------------------------- Duffing


def _scipy_two_trajectory(prm, y0, u0, d0, periods):
    """Benettin's two-trajectory estimate of the largest exponent with DOP853 (rtol 1e-10):
    the same renormalization every forcing period as the kernel's."""
    delta, gamma, w = prm["delta"], prm["gamma"], prm["omega"]
    T = 2 * math.pi / w

    def f(t, y):
        return [y[1], gamma * math.cos(w * t) - delta * y[1] + y[0] - y[0] ** 3]

    y, z, total = np.array(y0, float), np.array(y0, float) + d0 * u0, 0.0
    for k in range(periods):
        t0, t1 = k * T, (k + 1) * T
        y = solve_ivp(f, (t0, t1), y, method="DOP853", rtol=1e-10, atol=1e-12).y[:, -1]
        z = solve_ivp(f, (t0, t1), z, method="DOP853", rtol=1e-10, atol=1e-12).y[:, -1]
        d = np.linalg.norm(z - y)
        total += math.log(d / d0)
        z = y + (z - y) * d0 / d
    return total / (periods * T)


def test_duffing_two_trajectory_matches_scipy():
    """A short run from a point on the attractor: the kernel's two-trajectory exponent (RK4,
    fixed step) and the same estimate by DOP853 agree. The separation is 1e-5 so that the
    adaptive integrator's own error (1e-10 relative) is small against it."""
    model = example_model("duffing")
    prm = model.defaults()
    assert prm["gamma"] == 0.3
    warm = _run(model, prm, steps_per_period=200, transient_periods=100, periods=1, exponents=2)
    y0 = warm.final_state
    periods, d0 = 20, 1e-5
    kern = _run(
        model,
        prm,
        y0=y0,
        steps_per_period=400,
        transient_periods=0,
        periods=periods,
        exponents=1,
        method="two_trajectory",
        separation=d0,
    )
    assert kern.status == 0
    u0 = initial_tangents(2, 1)[:, 0]
    ref = _scipy_two_trajectory(prm, y0, u0, d0, periods)
    assert abs(kern.lyapunov[0] - ref) < 2e-4, (kern.lyapunov[0], ref)
    assert kern.lyapunov[0] > 0.05  # a chaotic point: the test is not of a contracting orbit


def test_duffing_variational_with_fd_jacobian_matches_two_trajectory():
    """No Jacobian given: the variational equation uses finite differences; both exponents
    agree with the independent two-trajectory estimate, and their sum is −δ (Liouville)."""
    model = example_model("duffing")
    prm = model.defaults()
    kw = dict(steps_per_period=128, transient_periods=100, periods=400)
    var = _run(model, prm, exponents=2, **kw)
    pair = _run(model, prm, exponents=1, method="two_trajectory", **kw)
    assert var.status == pair.status == 0
    assert var.lyapunov[0] > 0.1
    assert abs(var.lyapunov[0] - pair.lyapunov[0]) < 1e-4
    assert abs(var.lyapunov.sum() + prm["delta"]) < 1e-6


# ---------------------------------------------------------------------- impact oscillator


@pytest.mark.parametrize("omega", [0.6, 0.8, 1.2, 1.6])
def test_impact_exponent_sum_is_liouville_plus_restitution(omega):
    """λ1 + λ2 = −2ζ + 2ν ln r: between impacts the flow contracts areas by −2ζ, each impact
    by det S = r². Without the saltation matrix the sum would be −2ζ."""
    model = example_model("impact_oscillator")
    prm = {**model.defaults(), "omega": omega}
    T = model.period(prm)
    periods = 1000
    res = _run(
        model, prm, steps_per_period=128, transient_periods=200, periods=periods, exponents=2
    )
    assert res.status == 0, res.message
    nu = res.n_events_analysed / (periods * T)
    assert nu > 0.1  # it does impact
    predicted = -2 * prm["zeta"] + 2 * nu * math.log(prm["restitution"])
    assert abs(res.lyapunov.sum() - predicted) < 1e-6, (res.lyapunov.sum(), predicted)
    assert abs(predicted + 2 * prm["zeta"]) > 0.05  # the restitution term is not negligible


# --------------------------------------------------------------------- friction oscillator

#: sweep points of examples/friction_oscillator.yaml: periodic (0.22, 0.4) and chaotic (0.3)
FRICTION_POINTS = [0.22, 0.30, 0.40]


@pytest.fixture(scope="module")
def friction_without_saltation(tmp_path_factory):
    """The friction model with its jump surface declared a kink: the engine flips the branch
    but leaves the tangent vectors alone (what it would do without saltation matrices)."""
    text = (EXAMPLES / "models" / "friction_oscillator.py").read_text()
    text, n = re.subn(r'switch_kinds=\["jump"\]', 'switch_kinds=["kink"]', text)
    assert n == 1
    path = tmp_path_factory.mktemp("nosalt") / "friction_no_saltation.py"
    path.write_text(text)
    return get_model(canonical_name(str(path)))


@pytest.mark.parametrize("force", FRICTION_POINTS)
def test_friction_saltation_vs_two_trajectory(force):
    """With saltation the variational exponent agrees with the independent two-trajectory one
    to 1e-4 (both follow the same orbit)."""
    model = example_model("friction_oscillator")
    prm = {**model.defaults(), "force": force}
    kw = dict(steps_per_period=200, transient_periods=100, periods=400)
    var = _run(model, prm, exponents=1, **kw)
    pair = _run(model, prm, exponents=1, method="two_trajectory", **kw)
    assert var.status == pair.status == 0, (var.message, pair.message)
    assert var.n_events_analysed > 10 * 400  # reversals on every belt period
    assert abs(var.lyapunov[0] - pair.lyapunov[0]) < 1e-4, (var.lyapunov, pair.lyapunov)


@pytest.mark.slow  # its own kernel: a compile of ~30 s for one contrast
@pytest.mark.parametrize("force", FRICTION_POINTS)
def test_friction_without_saltation_is_off(force, friction_without_saltation):
    """Declared a kink instead of a jump, the variational exponent misses the jump of the
    friction force at each reversal and is off the two-trajectory one by more than 0.01."""
    model = example_model("friction_oscillator")
    prm = {**model.defaults(), "force": force}
    kw = dict(steps_per_period=200, transient_periods=100, periods=400)
    pair = _run(model, prm, exponents=1, method="two_trajectory", **kw)
    kink = _run(friction_without_saltation, prm, exponents=1, **kw)
    assert pair.status == kink.status == 0, (pair.message, kink.message)
    assert abs(kink.lyapunov[0] - pair.lyapunov[0]) > 0.01, (kink.lyapunov, pair.lyapunov)


def test_friction_example_has_periodic_and_chaotic_points():
    model = example_model("friction_oscillator")
    lle = []
    for force in FRICTION_POINTS:
        res = _run(
            model,
            {**model.defaults(), "force": force},
            steps_per_period=200,
            transient_periods=100,
            periods=400,
        )
        lle.append(res.lyapunov[0])
    assert lle[0] < -0.05 and lle[1] > 0.1 and lle[2] < -0.05, lle


#: stick-slip without the belt vibration (V = 0, μN = 0.4): periodic (F = 0.6) and chaotic
#: (F = 0.8), both with sticking phases
STICK_SLIP = [(0.6, "periodic"), (0.8, "chaotic")]


@pytest.mark.parametrize(("force", "kind"), STICK_SLIP)
def test_sticking_is_integrated_as_filippov_sliding(force, kind):
    """Without the belt vibration the mass sticks at velocity reversals (Filippov sliding on
    x' = 0): the engine holds x' = 0 (to 1e-12) and x constant while the other forces stay
    within the friction force, |F cos ωτ − αx − βx³| ≤ μN, and releases the mass where they
    reach it (to the force change of one step); the variational LLE (saltation into the
    surface, the sliding field's Jacobian) agrees with the two-trajectory one to 1e-5."""
    model = example_model("friction_oscillator")
    prm = {**model.defaults(), "belt_amplitude": 0.0, "mu": 0.4, "force": force}
    n, per = 256, 60
    T = model.period(prm)
    res = _run(model, prm, steps_per_period=n, transient_periods=0, periods=per, history_stride=1)
    assert res.status == 0, res.message
    x, v = res.history[:, 0], res.history[:, 1]
    t = (np.arange(x.size) + 1) * T / n
    other = force * np.cos(prm["omega"] * t) - prm["alpha"] * x - prm["beta"] * x**3
    stuck = np.abs(v) < 1e-12
    assert 0.02 < stuck.mean() < 0.5, stuck.mean()
    assert np.all(np.abs(other[stuck]) <= prm["mu"] * (1 + 1e-9))
    edges = np.flatnonzero(np.diff(stuck.astype(int)))
    releases = [i + 1 for i in edges if stuck[i]]
    step_change = force * prm["omega"] * T / n
    assert releases
    for i in releases:
        run_start = i - 1
        while run_start > 0 and stuck[run_start - 1]:
            run_start -= 1
        assert np.ptp(x[run_start:i]) < 1e-12
        assert abs(other[i]) > prm["mu"] - 2 * step_change, (i, other[i])
    kw = dict(steps_per_period=n, transient_periods=100, periods=300)
    var = _run(model, prm, exponents=1, **kw)
    pair = _run(model, prm, exponents=1, method="two_trajectory", **kw)
    assert var.status == pair.status == 0
    assert abs(var.lyapunov[0] - pair.lyapunov[0]) < 1e-5, (var.lyapunov, pair.lyapunov)
    assert (var.lyapunov[0] > 0.05) == (kind == "chaotic"), var.lyapunov


@pytest.mark.slow  # the only user of this example's 2-tangent kernel (a compile of ~30 s)
def test_stuck_for_good_has_a_minus_infinite_exponent():
    """When the mass sticks for good (F = 0.2 < μN = 0.5) the motion lies on the surface: the
    direction across it is gone and its exponent is −∞; the one along it (the stuck position)
    is neutral, so the largest exponent tends to 0 as the analysed time grows."""
    model = example_model("friction_oscillator")
    prm = {**model.defaults(), "belt_amplitude": 0.0, "mu": 0.5, "force": 0.2}
    res = _run(model, prm, steps_per_period=128, transient_periods=20, periods=200, exponents=2)
    assert res.status == 0
    assert abs(res.lyapunov[0]) < 1e-9 and res.lyapunov[1] == -np.inf, res.lyapunov


# ----------------------------------------------------------------------- Meissner equation


@pytest.mark.parametrize(("omega", "zeta"), [(1.7, 0.0), (2.0, 0.05), (1.3, 0.02)])
def test_meissner_monodromy_is_product_of_exponentials(omega, zeta):
    """Stiffness a + b on the first and last quarter period, a − b between: M = e^{A₊T/4}
    e^{A₋T/2} e^{A₊T/4}. The time events are located (two per period); without locating them
    the error is of order h."""
    model = example_model("meissner")
    prm = {**model.defaults(), "omega": omega, "zeta": zeta}
    T = model.period(prm)
    a, b = prm["a"], prm["b"]
    A_plus = np.array([[0.0, 1.0], [-(a + b), -2 * zeta]])
    A_minus = np.array([[0.0, 1.0], [-(a - b), -2 * zeta]])
    exact = expm(A_plus * T / 4) @ expm(A_minus * T / 2) @ expm(A_plus * T / 4)
    y0 = np.array([1.0, 0.0])
    _, M, status = monodromy(model, model.pack(prm), T, True, y0, steps_per_period=250)
    assert status == 0
    np.testing.assert_allclose(M, exact, rtol=0, atol=1e-8)
    multipliers = np.sort_complex(np.linalg.eigvals(M))
    np.testing.assert_allclose(multipliers, np.sort_complex(np.linalg.eigvals(exact)), atol=1e-8)
    res = _run(
        model,
        prm,
        y0=y0,
        steps_per_period=250,
        transient_periods=0,
        periods=3,
        exponents=2,
        rms=False,
    )
    assert res.n_events == 6
    plain = _run(
        model,
        prm,
        y0=y0,
        steps_per_period=250,
        transient_periods=0,
        periods=1,
        exponents=2,
        rms=False,
        locate=False,
    )
    located = _run(
        model,
        prm,
        y0=y0,
        steps_per_period=250,
        transient_periods=0,
        periods=1,
        exponents=2,
        rms=False,
    )
    assert np.abs(located.final_state - exact @ y0).max() < 1e-8
    assert np.abs(plain.final_state - exact @ y0).max() > 1e-5


def test_models_doc_shows_the_current_duffing_example():
    """docs/models.md quotes examples/models/duffing.py whole as the contract's example."""
    doc = (EXAMPLES.parent / "docs" / "models.md").read_text()
    assert (EXAMPLES / "models" / "duffing.py").read_text() in doc


def test_faster_numba_inlining_is_in_place():
    """gearsweep.jit patches one statement of numba's IR inliner (compile time 44 s -> 18 s for
    the seed-000 kernel); with another numba version the patch may not apply (then compiles are
    slower, results the same). This test says when that happens."""
    import numba

    import gearsweep.jit as jit

    if not numba.__version__.startswith("0.68."):
        pytest.skip(f"the patch was written against numba 0.68; this is {numba.__version__}")
    assert jit.FASTER_INLINING


def test_observables_read_the_excitation():
    """Duffing's third observable is the forcing γ cos ωτ, read from the excitation values: at
    the Poincaré samples (τ = kT) it is γ."""
    model = example_model("duffing")
    prm = model.defaults()
    res = _run(
        model,
        prm,
        steps_per_period=64,
        transient_periods=0,
        periods=5,
        exponents=2,
        observables=[0, 2],
        max_poincare=5,
    )
    np.testing.assert_allclose(res.poincare[:, 1], prm["gamma"], rtol=1e-12)
    assert res.rms[1] == pytest.approx(prm["gamma"] / math.sqrt(2), rel=1e-3)
