"""The located sub-steps' RK4 trial, inlined or called (``Model.substep_calls``).

The large built-in models call one compiled copy of the trial instead of inlining it at the
four sites of the sub-steps (numba's compile time, measured before the RK4 stages became one
loop: straight_bevel_7dof 245 s inlined, 105 s called). The two kernels do the same
floating-point operations in the same order, so their numbers are the same to the last bit.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from gearsweep.models import get_model, model_names
from gearsweep.solvers.codegen import kernel_module, kernel_source

CALLED = {"straight_bevel_7dof", "sbg_8dof", "sbg_bearings"}  # measured: benchmarks/README.md


@pytest.mark.parametrize("name", model_names())
def test_the_large_built_in_models_call_the_trial(name):
    model = get_model(name)
    called = name in CALLED
    assert model.substep_calls is called
    assert f"\nSUBSTEP_CALLS = {called}\n" in kernel_source(model, 1)
    other = dataclasses.replace(model, substep_calls=not called)
    assert f"\nSUBSTEP_CALLS = {not called}\n" in kernel_source(other, 1)


def test_both_kernels_of_a_model_keep_their_files(tmp_path, monkeypatch):
    """Loading one kind does not delete the other's generated file as a stale one."""
    from gearsweep.solvers import codegen

    monkeypatch.setenv("GEARSWEEP_KERNEL_DIR", str(tmp_path))
    monkeypatch.setattr(codegen, "_loaded", {})  # as a new process: files are written anew
    mesh = get_model("sbg_mesh")
    inlined = kernel_module(mesh, 1)
    called = kernel_module(dataclasses.replace(mesh, substep_calls=True), 1)
    assert inlined is not called
    assert not inlined.SUBSTEP_CALLS and called.SUBSTEP_CALLS
    files = sorted(p.name for p in tmp_path.glob("kernel_*.py"))
    assert len(files) == 2, files
    assert any("_c_" in f for f in files) and any("_c_" not in f for f in files)
    kernel_module(mesh, 1)  # loaded again: still both
    assert len(list(tmp_path.glob("kernel_*.py"))) == 2


@pytest.mark.slow
def test_called_trial_gives_the_inlined_numbers_to_the_last_bit():
    """sbg_mesh at b = 1.9 (contact lost and regained several times a period: 2 to 4 located
    events per period, each with its regula falsi trials): both kernels, bit for bit."""
    from gearsweep.solvers.point import integrate

    mesh = get_model("sbg_mesh")
    prm = {**mesh.defaults(), "backlash": 1.9}
    out = []
    for model in (mesh, dataclasses.replace(mesh, substep_calls=True)):
        out.append(
            integrate(
                model,
                model.pack(prm),
                model.period(prm),
                model.periodic_excitation(prm),
                model.default_initial_state(prm),
                steps_per_period=128,
                transient_periods=50,
                periods=200,
                exponents=1,
                max_poincare=50,
            )
        )
    inl, cal = out
    assert inl.status == cal.status == 0
    assert inl.n_events == cal.n_events > 200
    for field in ("final_state", "tangent", "lyapunov", "poincare", "rms", "switch_range"):
        a, b = getattr(inl, field), getattr(cal, field)
        assert np.array_equal(a, b), (field, a, b)
