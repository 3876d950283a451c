"""Cached kernels load without numba's registry refresh (gearsweep.jit.LAZY_REFRESH): the same
numbers as with the refresh, the registries really are left unloaded, and a compile after a
load still works (numba refreshes the context for every compile)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

from gearsweep.jit import LAZY_REFRESH
from gearsweep.models import get_model
from gearsweep.solvers.point import short_run

SCRIPT = textwrap.dedent("""\
    import json, sys
    import numpy as np
    from gearsweep.jit import LAZY_REFRESH
    from gearsweep.models import get_model
    from gearsweep.solvers.point import integrate
    model = get_model("sbg_mesh")
    prm = {**model.defaults(), "backlash": 1.9, "d3": 1.0}
    res = integrate(model, model.pack(prm), model.period(prm), True,
                    model.default_initial_state(prm), steps_per_period=128,
                    transient_periods=20, periods=60, exponents=1, max_poincare=8)
    registries = "numba.np.linalg" in sys.modules
    from numba import njit
    norm = njit(lambda x: np.linalg.norm(x))(np.array([3.0, 4.0]))  # compiles: refreshes
    print(json.dumps(dict(patched=LAZY_REFRESH, registries_after_load=registries, norm=norm,
                          lle=res.lyapunov.tolist(), state=res.final_state.tolist(),
                          events=res.n_events, status=res.status)))
    """)


def _run(lazy: bool) -> dict:
    env = {**os.environ, "GEARSWEEP_LAZY_REFRESH": "1" if lazy else "0"}
    out = subprocess.run(
        [sys.executable, "-c", SCRIPT], capture_output=True, text=True, env=env, timeout=600
    )
    assert out.returncode == 0, out.stderr[-2000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_cached_kernel_loads_without_refresh_and_gives_the_same_numbers():
    assert LAZY_REFRESH  # numba 0.68's method is the one the patch was written for
    model = get_model("sbg_mesh")
    prm = model.defaults()
    short_run(model, prm, model.default_initial_state(prm), 1)  # compiled or loaded: cached
    lazy, full = _run(True), _run(False)
    assert lazy["patched"] and not full["patched"]
    assert not lazy["registries_after_load"]  # the refresh was skipped
    assert full["registries_after_load"]
    assert lazy["norm"] == full["norm"] == 5.0  # a compile after the load refreshed
    assert lazy["status"] == full["status"] == 0
    assert lazy["events"] == full["events"] > 0
    assert lazy["lle"] == full["lle"] and lazy["state"] == full["state"]  # bit for bit
