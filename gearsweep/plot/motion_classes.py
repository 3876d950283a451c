"""Motion classes in figures: one key, colour and label per class (period-k, quasi-periodic,
chaotic, diverged, failed), shared by the class-coloured bifurcation diagrams, the class
strips under the LLE curves and the class maps of two-parameter studies.

The classes come from :func:`gearsweep.analysis.classify.classify` (the one definition of
chaos: no period found and LLE above ``analysis.classify.lle_zero_tolerance``).
"""

from __future__ import annotations

import numpy as np

from gearsweep.analysis.classify import CHAOTIC, DIVERGED, FAILED, PERIODIC, QUASI_PERIODIC

#: colours of period-1, -2, -3, … (colour-blind friendly, distinct in greyscale order)
PERIOD_COLORS = (
    "#1f4e8c",  # 1
    "#2ca02c",  # 2
    "#e6a817",  # 3
    "#17becf",  # 4
    "#8c564b",  # 5
    "#e377c2",  # 6
    "#7f7f7f",  # 7
    "#bcbd22",  # 8
)
#: periods above this share one colour ("period ≥ 9")
LONG_PERIOD = len(PERIOD_COLORS) + 1
LONG_PERIOD_COLOR = "#f5b97a"
QUASI_PERIODIC_COLOR = "#ff7f0e"
CHAOTIC_COLOR = "#9d2bb5"
FAILED_COLOR = "#d62728"
DIVERGED_COLOR = "#111111"
PENDING_COLOR = "#ffffff"
UNCLASSIFIED_COLOR = "#c7c7c7"

#: key of rows not computed yet
PENDING = -1


def class_key(motion, period) -> np.ndarray:
    """(…) int class keys: k ≥ 1 period-k (periods ≥ :data:`LONG_PERIOD` share
    ``LONG_PERIOD``), 0 failed, -2 quasi-periodic, -3 chaotic, -4 unclassified, -5 diverged
    (an unbounded response)."""
    motion = np.asarray(motion)
    period = np.asarray(period)
    key = np.full(np.broadcast(motion, period).shape, -4, dtype=int)
    periodic = motion == PERIODIC
    key[periodic] = np.minimum(
        np.maximum(np.broadcast_to(period, key.shape)[periodic], 1), LONG_PERIOD
    )
    key[motion == QUASI_PERIODIC] = -2
    key[motion == CHAOTIC] = -3
    key[motion == FAILED] = 0
    key[motion == DIVERGED] = -5
    return key


def key_color(key: int) -> str:
    if key >= LONG_PERIOD:
        return LONG_PERIOD_COLOR
    if key >= 1:
        return PERIOD_COLORS[key - 1]
    return {
        0: FAILED_COLOR,
        -2: QUASI_PERIODIC_COLOR,
        -3: CHAOTIC_COLOR,
        -5: DIVERGED_COLOR,
        PENDING: PENDING_COLOR,
    }.get(key, UNCLASSIFIED_COLOR)


def key_label(key: int) -> str:
    if key >= LONG_PERIOD:
        return f"period ≥ {LONG_PERIOD}"
    if key >= 1:
        return f"period-{key}"
    return {
        0: "failed",
        -2: "quasi-periodic",
        -3: "chaotic",
        -5: "diverged (unbounded)",
        PENDING: "not computed",
    }.get(key, "unclassified")


def legend_order(keys) -> list[int]:
    """The distinct keys in legend order: period-1, -2, …, quasi-periodic, chaotic,
    unclassified, diverged, failed, not computed."""
    present = sorted({int(k) for k in np.ravel(keys)})
    periods = [k for k in present if k >= 1]
    rest = [k for k in (-2, -3, -4, -5, 0, PENDING) if k in present]
    return periods + rest


# ------------------------------------------------------------------------------ sweep lines


def line_keys(line) -> np.ndarray:
    """(n,) class keys of a sweep line's rows (:class:`~gearsweep.store.LineData`), in sweep
    order: failed rows 0, rows not computed yet :data:`PENDING`."""
    key = class_key(line.motion, line.period)
    key[line.failed] = 0
    key[~np.asarray(line.done, dtype=bool)] = PENDING
    return key


def class_handles(keys, marker: str | None = None, ms: float = 5.0) -> list:
    """Legend entries of the classes present in ``keys``, in :func:`legend_order`: filled
    squares, or markers ``marker`` (e.g. "o" for Poincaré dots)."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    out = []
    for k in legend_order(keys):
        if marker is None:
            out.append(Patch(facecolor=key_color(k), edgecolor="0.5", lw=0.4, label=key_label(k)))
        else:
            out.append(
                Line2D(
                    [],
                    [],
                    ls="none",
                    marker=marker,
                    ms=ms,
                    mew=0,
                    color=key_color(k),
                    label=key_label(k),
                )
            )
    return out


def disagree(line) -> np.ndarray:
    """(n,) rows where the two chaos indicators disagree: chaotic by the motion class (no
    period and LLE above the tolerance, :func:`~gearsweep.analysis.classify.is_chaotic`) but
    not by the 0–1 test (K > :data:`~gearsweep.analysis.zero_one.ZERO_ONE_CHAOTIC`), or the
    other way round (:attr:`gearsweep.store.LineData.indicators_disagree`)."""
    return line.indicators_disagree
