"""Motion classification of one parameter point from its Poincaré samples and LLE.

Motion classification: period-k from the recurrence of the stroboscopic samples
within a tolerance, chaos from a positive largest Lyapunov exponent, quasi-periodic where the
exponent is ~0 and no period is found, diverged where the response grew without bound (the
kernel's RUNAWAY status: a result about the model, not a numerical failure). The largest
exponent of a forced periodic orbit is negative, not zero (time is not a state), so a periodic
point is recognised by its samples.
"""

from __future__ import annotations

import json

import numpy as np

from gearsweep.solvers.status import RUNAWAY

FAILED = 0
PERIODIC = 1
QUASI_PERIODIC = 2
CHAOTIC = 3
UNCLASSIFIED = 4
DIVERGED = 5

MOTION_NAMES = {
    FAILED: "failed",
    PERIODIC: "periodic",
    QUASI_PERIODIC: "quasi_periodic",
    CHAOTIC: "chaotic",
    UNCLASSIFIED: "unclassified",
    DIVERGED: "diverged",
}
MOTION_CODES_JSON = json.dumps({str(k): v for k, v in MOTION_NAMES.items()})


def is_chaotic(motion) -> np.ndarray | bool:
    """The one definition of a chaotic point: its motion code is ``CHAOTIC``.

    Shading, chaotic intervals and the chaotic index (seed 000 §3) all use this test, so they
    agree wherever :func:`classify` has been applied (a positive LLE alone is not enough: it
    must exceed ``lle_zero_tolerance`` and no period may have been detected).

    Parameters
    ----------
    motion : int or (...) int array of motion codes

    Returns
    -------
    bool for a scalar, else (...) bool array
    """
    arr = np.asarray(motion)
    out = arr == CHAOTIC
    return bool(out) if arr.ndim == 0 else out


def detect_period(samples: np.ndarray, tolerance: float, max_period: int) -> int:
    """Smallest k <= max_period with x[i + k] == x[i] (within tolerance) for every sample i.

    Parameters
    ----------
    samples : (n, n_obs) stroboscopic samples, oldest first (NaN rows are dropped)
    tolerance : relative tolerance; the scale is max(1, max |x|)
    max_period : largest period looked for, in forcing periods

    Returns 0 when no period is found or fewer than 2k samples are available for period k.
    """
    x = np.asarray(samples, dtype=float)
    if x.ndim == 1:
        x = x[:, None]
    x = x[np.all(np.isfinite(x), axis=1)]
    n = x.shape[0]
    if n < 2:
        return 0
    tol = tolerance * max(1.0, float(np.max(np.abs(x))))
    for k in range(1, min(max_period, n // 2) + 1):
        if np.max(np.abs(x[k:] - x[:-k])) <= tol:
            return k
    return 0


def classify(
    status: int,
    lle: float,
    samples: np.ndarray,
    period_tolerance: float = 1e-6,
    max_period: int = 32,
    lle_zero_tolerance: float = 2e-3,
) -> tuple[int, int]:
    """(motion code, period) of one point.

    ``lle`` is the largest Lyapunov exponent per unit time (NaN when not computed). A periodic
    recurrence wins over the exponent; without one, LLE > tolerance is chaotic, |LLE| <=
    tolerance quasi-periodic, and a negative LLE without a detected period (a period above
    ``max_period`` or a slow transient) is left unclassified. A point whose state grew past
    the runaway limit (status RUNAWAY) is diverged; any other status is a failure.
    """
    if status == RUNAWAY:
        return DIVERGED, 0
    if status != 0:
        return FAILED, 0
    k = detect_period(samples, period_tolerance, max_period)
    if k > 0:
        return PERIODIC, k
    if not np.isfinite(lle):
        return UNCLASSIFIED, 0
    if lle > lle_zero_tolerance:
        return CHAOTIC, 0
    if abs(lle) <= lle_zero_tolerance:
        return QUASI_PERIODIC, 0
    return UNCLASSIFIED, 0


def intervals(values: np.ndarray, motion: np.ndarray, period: np.ndarray) -> list[dict]:
    """Contiguous runs of equal (motion, period) along the sorted parameter values.

    Returns a list of dicts {start, stop, motion, period, points}; start/stop are the first
    and last parameter values of the run.
    """
    order = np.argsort(values, kind="stable")
    v, m, p = np.asarray(values)[order], np.asarray(motion)[order], np.asarray(period)[order]
    runs: list[dict] = []
    for i in range(len(v)):
        key = (int(m[i]), int(p[i]))
        if runs and (runs[-1]["motion"], runs[-1]["period"]) == key:
            runs[-1]["stop"] = float(v[i])
            runs[-1]["points"] += 1
        else:
            runs.append(
                {
                    "start": float(v[i]),
                    "stop": float(v[i]),
                    "motion": key[0],
                    "period": key[1],
                    "points": 1,
                }
            )
    return runs


def motion_label(motion: int, period: int) -> str:
    if motion == PERIODIC:
        return f"period-{period}"
    return MOTION_NAMES.get(int(motion), str(motion)).replace("_", "-")
