"""The golden small study (tests/data/golden_small.yaml): a refactor must not move a number.

The expected numbers (tests/data/golden_small.json) were written by this module's
``write_golden`` from a run of the same study. Periodic points must agree to 1e-10 (the
kernel is deterministic; the tolerance only absorbs a different libm); chaotic points, whose
exponents amplify any rounding, must keep their class and their LLE to 5 %. Regenerate on
purpose only: ``.venv/bin/python tests/test_golden.py``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from gearsweep.analysis.classify import is_chaotic
from gearsweep.config import load_study
from gearsweep.runner import run_study
from gearsweep.store import open_store

DATA = Path(__file__).parent / "data"
STUDY = DATA / "golden_small.yaml"
GOLDEN = DATA / "golden_small.json"


def numbers(store: Path) -> dict:
    """The numbers the golden file keeps, as plain lists."""
    with open_store(store) as r:
        lines = {x.name: x for x in r.lines()}
        (point,) = r.points()
        sto = r.stochastic()
    out: dict = {
        "lines": {},
        "point": {
            "lyapunov": point.lyapunov.tolist(),
            "motion": int(point.motion),
            "period": int(point.period),
        },
    }
    for name, x in lines.items():
        out["lines"][name] = {
            k: getattr(x, k).tolist()
            for k in ("values", "motion", "period", "status", "lyapunov", "rms")
        }
    for method in ("monte_carlo", "quadrature"):
        rec = getattr(sto, method)
        out[method] = {
            k: getattr(rec, k).tolist()
            for k in ("chaotic_index", "lle_mean", "lle_std", "critical_variance")
        }
    out["critical_values"] = sto.critical_values.tolist()
    out["curve"] = {
        "monte_carlo": sto.curve.variance_monte_carlo.tolist(),
        "quadrature": sto.curve.variance_quadrature.tolist(),
    }
    return out


def _compact(obj, indent: str = "") -> str:
    """JSON with every list of numbers on one line (readable diffs of the golden file)."""
    if isinstance(obj, dict):
        inner = ",\n".join(
            f"{indent} {json.dumps(k)}: {_compact(v, indent + ' ')}" for k, v in obj.items()
        )
        return "{\n" + inner + f"\n{indent}}}"
    return json.dumps(obj)


def write_golden(tmp: Path) -> None:
    store = run_study(load_study(STUDY), tmp / "golden.h5", jobs=1, quiet=True).store
    GOLDEN.write_text(_compact(numbers(store)) + "\n")


def test_golden_small_study(tmp_path):
    got = numbers(run_study(load_study(STUDY), tmp_path / "g.h5", jobs=1, quiet=True).store)
    want = json.loads(GOLDEN.read_text())
    for name, line in want["lines"].items():
        g = got["lines"][name]
        for key in ("values", "motion", "period", "status"):
            assert g[key] == line[key], f"{name}/{key}"
        chaotic = np.asarray(is_chaotic(np.asarray(line["motion"])))
        lle_g, lle_w = np.asarray(g["lyapunov"]), np.asarray(line["lyapunov"])
        np.testing.assert_allclose(
            lle_g[~chaotic], lle_w[~chaotic], rtol=1e-10, atol=1e-13, err_msg=f"{name}/lyapunov"
        )
        np.testing.assert_allclose(
            lle_g[chaotic, 0], lle_w[chaotic, 0], rtol=0.05, err_msg=f"{name}/lyapunov (chaotic)"
        )
        np.testing.assert_allclose(
            np.asarray(g["rms"])[~chaotic], np.asarray(line["rms"])[~chaotic], rtol=1e-10
        )
    assert got["point"]["motion"] == want["point"]["motion"]
    np.testing.assert_allclose(got["point"]["lyapunov"], want["point"]["lyapunov"], rtol=1e-10)
    for method in ("monte_carlo", "quadrature"):
        for key, value in want[method].items():
            np.testing.assert_allclose(
                got[method][key], value, rtol=1e-8, atol=1e-12, err_msg=f"{method}/{key}"
            )
    np.testing.assert_allclose(got["critical_values"], want["critical_values"], rtol=1e-10)
    for method, value in want["curve"].items():
        np.testing.assert_allclose(got["curve"][method], value, rtol=1e-8)


if __name__ == "__main__":
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        write_golden(Path(d))
    print(f"wrote {GOLDEN}", file=sys.stderr)
