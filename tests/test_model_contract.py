"""The contract every registered gear model passes (gearsweep.models.base; STYLE.md point 5).

Shapes and sizes agree between the Python table and the numba functions, the parameter table
is documented and its defaults are valid, the Jacobian matches finite differences of the
right-hand side on every branch, and the generated kernel compiles and integrates.
"""

from __future__ import annotations

import importlib
import itertools

import numpy as np
import pytest

from gearsweep.models import get_model, model_names, registry_module
from gearsweep.models.base import CHOICE, HARMONICS, SCALAR, TABLE, Model

NAMES = model_names()
FUNCTIONS = ("excitation", "rhs", "jacobian", "switching", "observables")


@pytest.fixture(params=NAMES)
def model(request) -> Model:
    return get_model(request.param)


def _module(model: Model):
    return importlib.import_module(model.module)


def _setup(model: Model):
    prm = model.defaults()
    return prm, model.pack(prm)


def test_registry_is_not_empty():
    assert "sbg_mesh" in NAMES
    with pytest.raises(KeyError):
        get_model("no_such_model")


def test_sizes_declared_once(model):
    """Sizes live in the Model only; the generated kernel takes them from there."""
    from gearsweep.solvers.codegen import kernel_source

    mod = _module(model)
    assert model.name in NAMES and get_model(model.name) is model
    # MODEL lives in the registered module; the numba functions in Model.module (the same
    # module, or another model's when this one is a new parameter table for its equations)
    assert importlib.import_module(registry_module(model.name)).MODEL is model
    assert mod.MODEL is model or registry_module(model.name) != model.module
    assert model.contract_errors() == []
    for const in ("DIM", "N_EXCITATION", "N_SWITCH", "N_OBSERVABLES"):
        assert not hasattr(mod, const), f"{const} is declared in the Model, not the module"
    src = kernel_source(model, 1)
    assert f"\nDIM = {model.dim}\n" in src
    assert f"\nN_SWITCH = {model.n_switch}\n" in src
    assert f"\nN_OBSERVABLES = {len(model.observables)}\n" in src
    assert len(model.observable_units) == len(model.observables)
    assert len(model.state_names) == model.dim
    assert len(set(model.observables)) == len(model.observables)
    assert len(set(model.state_names)) == model.dim
    assert len(model.switch_kind_list()) == model.n_switch
    assert len(set(model.switch_name_list())) == model.n_switch
    for fname in FUNCTIONS:
        assert callable(getattr(mod, fname)), fname
    assert model.title and model.module


def test_parameter_table_documented(model):
    names = model.parameter_names
    assert len(set(names)) == len(names), "duplicate parameter names"
    for par in model.parameters:
        for attr in ("name", "meaning", "unit", "source"):
            value = getattr(par, attr)
            assert isinstance(value, str) and value.strip(), f"{par.name}.{attr} is empty"
        assert par.kind in (SCALAR, HARMONICS, TABLE, CHOICE), par.name
        assert (par.kind == CHOICE) == bool(par.choices), par.name
        if par.minimum is not None and par.maximum is not None:
            assert par.minimum <= par.maximum, par.name
    assert set(model.scalar_parameter_names()) <= set(names)


def test_defaults_valid(model):
    prm = model.defaults()
    assert list(prm) == model.parameter_names
    for par in model.parameters:
        assert par.check(prm[par.name]) is None, (par.name, prm[par.name])
    assert model.cross_check(prm) is None
    assert isinstance(model.derived(prm), dict)
    # defaults() hands out fresh copies
    prm2 = model.defaults()
    for par in model.parameters:
        if par.kind == HARMONICS:
            assert prm2[par.name] is not prm[par.name]


def test_check_rejects_bad_values(model):
    """Each scalar parameter's own bounds are enforced by Parameter.check."""
    for par in model.parameters:
        if par.kind == HARMONICS:
            assert par.check("nope") is not None
            assert par.check([[1.0]]) is not None
            assert par.check([[1.0, float("nan")]]) is not None
            continue
        assert par.check("x") is not None
        assert par.check(float("inf")) is not None
        assert par.check(True) is not None
        assert (par.check(None) is None) == par.nullable
        if par.minimum is not None:
            assert par.check(par.minimum - 1.0) is not None
            assert (par.check(par.minimum) is None) == (not par.exclusive_minimum)
        if par.maximum is not None:
            assert par.check(par.maximum + 1.0) is not None


def test_python_side_outputs(model):
    prm, p = _setup(model)
    assert p.dtype == np.float64 and p.ndim == 1 and np.all(np.isfinite(p))
    T = model.period(prm)
    assert np.isfinite(T) and T > 0
    assert isinstance(model.periodic_excitation(prm), bool | np.bool_)
    y0 = model.default_initial_state(prm)
    assert y0.shape == (model.dim,) and np.all(np.isfinite(y0))


def test_numba_functions_shapes_and_finiteness(model):
    mod = _module(model)
    prm, p = _setup(model)
    y = model.default_initial_state(prm) + 0.1
    e = np.full(model.n_excitation, np.nan)
    mod.excitation(0.3, p, e)
    assert np.all(np.isfinite(e))
    g = np.full(model.n_switch, np.nan)
    mod.switching(0.3, y, p, g)
    assert np.all(np.isfinite(g))
    s = np.where(g >= 0.0, 1.0, -1.0)
    dy = np.full(model.dim, np.nan)
    mod.rhs(y, e, p, s, dy)
    assert np.all(np.isfinite(dy))
    jac = np.full((model.dim, model.dim), np.nan)
    mod.jacobian(y, e, p, s, jac)
    assert np.all(np.isfinite(jac))
    out = np.full(len(model.observables), np.nan)
    mod.observables(0.3, y, e, p, out)
    assert np.all(np.isfinite(out))


def test_excitation_periodic_when_claimed(model):
    mod = _module(model)
    prm, p = _setup(model)
    if not model.periodic_excitation(prm):
        pytest.skip("defaults are not periodic")
    T = model.period(prm)
    for tau in (0.0, 0.37 * T, 0.91 * T):
        e0 = np.empty(model.n_excitation)
        e1 = np.empty(model.n_excitation)
        mod.excitation(tau, p, e0)
        mod.excitation(tau + 3 * T, p, e1)
        np.testing.assert_allclose(e1, e0, rtol=1e-11, atol=1e-11)


def test_jacobian_vs_finite_differences(model):
    """At random states, times and branches (every sign pattern when there are few)."""
    mod = _module(model)
    prm, p = _setup(model)
    rng = np.random.default_rng(2024)
    y_ref = model.default_initial_state(prm)
    if model.n_switch <= 4:
        branches = [
            np.array(s, float) for s in itertools.product((1.0, -1.0), repeat=model.n_switch)
        ]
    else:
        branches = [rng.choice([-1.0, 1.0], size=model.n_switch) for _ in range(16)]
    T = model.period(prm)

    def f(y, e, s):
        dy = np.empty(model.dim)
        mod.rhs(y, e, p, s, dy)
        return dy

    for s in branches:
        for _ in range(5):
            y = y_ref + rng.normal(scale=1.0 + np.abs(y_ref), size=model.dim)
            e = np.empty(model.n_excitation)
            mod.excitation(rng.uniform(0.0, T), p, e)
            jac = np.empty((model.dim, model.dim))
            mod.jacobian(y, e, p, s, jac)
            fd = np.empty_like(jac)
            for j in range(model.dim):
                d = np.zeros(model.dim)
                d[j] = 1e-6 * max(1.0, abs(y[j]))
                fd[:, j] = (f(y + d, e, s) - f(y - d, e, s)) / (2 * d[j])
            scale = max(1.0, np.abs(jac).max())
            np.testing.assert_allclose(
                jac, fd, rtol=1e-6, atol=1e-7 * scale, err_msg=f"branch {s}, state {y}"
            )


#: models up to this many states run the contract integration with a full set of tangent
#: vectors (the kernel their own tests use); larger ones with one, the kernel of their studies
#: (each kernel variant compiles for ~30 s, and make test compiles every variant it meets)
FULL_TANGENTS_UP_TO = 6


def _contract_tangents(model: Model) -> int:
    return model.dim if model.dim <= FULL_TANGENTS_UP_TO else 1


def test_kernel_compiles_and_integrates(model):
    from gearsweep.solvers.codegen import kernel_module
    from gearsweep.solvers.point import integrate

    kern = kernel_module(model.name)
    assert hasattr(kern, "integrate_point")
    prm, p = _setup(model)
    T = model.period(prm)
    res = integrate(
        model,
        p,
        T,
        model.periodic_excitation(prm),
        model.default_initial_state(prm),
        steps_per_period=64,
        transient_periods=5,
        periods=10,
        exponents=_contract_tangents(model),
        max_poincare=8,
    )
    assert res.status == 0, res.message
    assert res.periods_done == 15
    assert res.final_state.shape == (model.dim,) and np.all(np.isfinite(res.final_state))
    k = _contract_tangents(model)
    assert res.lyapunov.shape == (k,) and np.all(np.isfinite(res.lyapunov))
    assert res.poincare.shape == (8, len(model.observables))
    assert np.all(np.isfinite(res.poincare))
    assert res.rms.shape == (len(model.observables),) and np.all(res.rms >= 0)
    # tangent vectors come back orthonormal after the last renormalization
    np.testing.assert_allclose(res.tangent.T @ res.tangent, np.eye(k), atol=1e-12)
