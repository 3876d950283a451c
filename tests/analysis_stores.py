"""Small real studies for the analysis views (spectra, the 0–1 test, cases, maps), run by the
real runner into real stores: the figures and tables of issue-8 kinds are tested on what the
writer writes, not on hand-made files.

Use the session fixtures ``cases_store`` and ``map_store`` (tests/conftest.py); each runs its
study once per test session (a few seconds once the kernel is cached).
"""

from __future__ import annotations

from pathlib import Path

from gearsweep.config import resolve_study
from gearsweep.runner import run_study

MODEL = {
    "name": "sbg_mesh",
    "params": {
        "zeta": 0.05,
        "d3": 1.0,
        "stiffness_harmonics": [[0.2, 0.0]],
        "force_mean": 0.5,
        "force_harmonics": [[2.092, 0.0]],
        "error_harmonics": [],
        "omega": 1.0,
        "backlash": 0.9,
    },
}
SOLVER = {"steps_per_period": 128, "transient_periods": 200, "periods": 400}

#: two damping cases on one backlash axis, both directions, spectra and 0–1 at every point
CASES_STUDY = {
    "study": "views_cases",
    "model": MODEL,
    "solver": SOLVER,
    "analysis": {
        "zero_one": True,
        "spectrum": {"sweep": True, "observables": ["mesh_displacement", "mesh_velocity"]},
    },
    "sweep": {
        "parameter": "backlash",
        "values": {"start": 1.5, "stop": 2.0, "num": 11},
        "direction": "both",
        "cases": [{"name": "ζ = 0.05", "zeta": 0.05}, {"name": "ζ = 0.04", "zeta": 0.04}],
    },
    "points": [{"backlash": 0.9}, {"backlash": 1.9}],
}

#: a 4 × 6 map of backlash × mesh frequency, continuation along each row
MAP_STUDY = {
    "study": "views_map",
    "model": MODEL,
    "solver": SOLVER,
    "analysis": {"zero_one": True},
    "sweep": {
        "parameter": "backlash",
        "values": {"start": 1.5, "stop": 2.0, "num": 6},
        "direction": "forward",
        "map": {"parameter": "omega", "values": [0.9, 0.95, 1.0, 1.05]},
    },
}


def run(raw: dict, out: Path) -> Path:
    """Run the study ``raw`` in-process into ``out``; the store's path."""
    report = run_study(resolve_study(raw), out, jobs=1, quiet=True, overwrite=True)
    assert report.exit_code == 0, report
    return report.store
