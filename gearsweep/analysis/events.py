"""Bifurcation events along a 1-parameter line: where they lie between the grid points, and
how a bisection on the parameter decides which side of an event a new point falls on.

Kinds (each found between two neighbouring points of a line, in the line's run order):

* ``jump``: the attractor is discontinuous: the Hausdorff distance between the neighbours'
  Poincaré sets (first Poincaré observable) exceeds ``jump_fraction`` × its range over the
  line, and stays above half of that when the bracket has shrunk to the tolerance (a steep but
  continuous change shrinks with the bracket and is dropped);
* ``hysteresis``: an interval where the forward and the backward line of one case end on
  different attractors (coexistence; its ends are the two lines' jumps);
* ``period_doubling``: the period doubles (or halves: the inverse doubling) between
  neighbours, both periodic;
* ``grazing``: the least or the greatest value of a switching function over the orbit changes
  sign between two neighbours not both chaotic: the orbit starts or stops crossing that
  surface (touching the other flank, lifting off a bearing clearance's edge);
* ``chaos_onset`` / ``chaos_end``: the classification turns chaotic or stops being chaotic
  (the LLE crosses ``analysis.classify.lle_zero_tolerance`` with no period found), in the
  ascending order of the parameter.

Every event but hysteresis is then located by bisection (gearsweep.runner.events): the point
in the middle of the bracket is computed (on a continuation line from the final state of the
bracket's earlier end, as the line itself ran) and :func:`same_side` says whether it lies on
the earlier end's side. This is the stochastic study's bisection of critical backlash values
(gearsweep.analysis.stochastic) applied to the other indicators.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gearsweep.analysis.classify import is_chaotic, motion_label
from gearsweep.records import Event

JUMP = "jump"
HYSTERESIS = "hysteresis"
PERIOD_DOUBLING = "period_doubling"
GRAZING = "grazing"
CHAOS_ONSET = "chaos_onset"
CHAOS_END = "chaos_end"
KINDS = (JUMP, HYSTERESIS, PERIOD_DOUBLING, GRAZING, CHAOS_ONSET, CHAOS_END)


@dataclass(frozen=True)
class Attractor:
    """What the event tests read from one computed point.

    ``poincare`` (n,) the stroboscopic samples of the first Poincaré observable; ``switch_range``
    (n_switch, 2) least and greatest value of each switching function over the orbit.
    """

    ok: bool
    chaotic: bool
    period: int
    poincare: np.ndarray
    switch_range: np.ndarray
    motion: int = -1

    @classmethod
    def of_record(cls, record) -> Attractor:
        """From a :class:`gearsweep.records.PointRecord`."""
        pc = np.asarray(record.poincare, float)
        first = pc[:, 0] if pc.ndim == 2 and pc.shape[1] else np.empty(0)
        return cls(
            bool(record.status == 0),
            bool(is_chaotic(record.motion)),
            int(record.period),
            first[np.isfinite(first)],
            np.asarray(record.switch_range, float).reshape(-1, 2),
            int(record.motion),
        )


def hausdorff(a: np.ndarray, b: np.ndarray) -> float:
    """Hausdorff distance between two finite point sets on the line (NaN if one is empty)."""
    if a.size == 0 or b.size == 0:
        return float("nan")
    a = np.unique(a)
    b = np.unique(b)
    d = np.abs(a[:, None] - b[None, :])
    return float(max(d.min(axis=1).max(), d.min(axis=0).max()))


@dataclass(frozen=True)
class Candidate:
    """An event bracketed by two neighbouring points of a line.

    ``first``, ``second``: flat row indices in run order (the second runs after the first on
    a continuation line); ``surface`` the switching function's index (grazing) and ``extreme``
    0 for its least, 1 for its greatest value; ``detail`` one line for the table, written in
    ascending parameter order.
    """

    kind: str
    first: int
    second: int
    detail: str
    surface: int = -1
    extreme: int = 0


def _period_text(p: int) -> str:
    return f"P{p}"


def candidates(
    rows: list[Attractor | None],
    surface_names: list[str],
    ascending: bool,
    jump_fraction: float,
    scale: float,
) -> list[Candidate]:
    """Events between the neighbours of one line, whose points ``rows`` are in run order
    (None: not computed or failed). ``ascending``: the run order is the ascending parameter
    order (independent and forward lines); ``scale`` the range of the first Poincaré
    observable over the line (jumps are measured against it)."""
    out: list[Candidate] = []
    for r in range(len(rows) - 1):
        a, b = rows[r], rows[r + 1]
        if a is None or b is None or not (a.ok and b.ok):
            continue
        lo, hi = (a, b) if ascending else (b, a)  # by parameter value
        periodic = lo.period > 0 and hi.period > 0 and not (lo.chaotic or hi.chaotic)
        doubling = periodic and (hi.period == 2 * lo.period or lo.period == 2 * hi.period)
        if doubling:
            inverse = " (inverse)" if lo.period == 2 * hi.period else ""
            text = f"{_period_text(lo.period)} → {_period_text(hi.period)}{inverse}"
            out.append(Candidate(PERIOD_DOUBLING, r, r + 1, text))
        elif not (a.chaotic or b.chaotic) and scale > 0:
            d = hausdorff(a.poincare, b.poincare)
            if np.isfinite(d) and d > jump_fraction * scale:
                text = f"{_motion_text(lo)} → {_motion_text(hi)}"
                out.append(Candidate(JUMP, r, r + 1, text))
        if lo.chaotic != hi.chaotic:
            kind = CHAOS_ONSET if hi.chaotic else CHAOS_END
            out.append(Candidate(kind, r, r + 1, f"{_motion_text(lo)} → {_motion_text(hi)}"))
        # the extremes of a chaotic orbit wander from point to point: no grazing inside chaos
        both_chaotic = a.chaotic and b.chaotic
        n = 0 if both_chaotic else min(a.switch_range.shape[0], b.switch_range.shape[0])
        for i in range(n):
            for e in (0, 1):
                ga, gb = lo.switch_range[i, e], hi.switch_range[i, e]
                if not (np.isfinite(ga) and np.isfinite(gb)) or (ga < 0) == (gb < 0):
                    continue
                name = surface_names[i] if i < len(surface_names) else f"g{i}"
                before, after = _touches(lo.switch_range[i]), _touches(hi.switch_range[i])
                if before == after:
                    continue  # the orbit crossed the surface wholly (both extremes moved)
                verb = "starts crossing" if after else "stops crossing"
                out.append(Candidate(GRAZING, r, r + 1, f"{name}: {verb}", i, e))
    return out


def _touches(rng: np.ndarray) -> bool:
    return bool(rng[0] < 0.0 < rng[1])


def _motion_text(p: Attractor) -> str:
    if p.chaotic:
        return "chaos"
    if p.period > 0:
        return _period_text(p.period)
    return motion_label(p.motion, p.period) if p.motion >= 0 else "aperiodic"


def same_side(c: Candidate, first: Attractor, second: Attractor, middle: Attractor) -> bool:
    """True if the point ``middle`` lies on the side of the bracket end ``first`` (the earlier
    in run order) for the event ``c``; False: on ``second``'s side."""
    if c.kind == PERIOD_DOUBLING:
        return middle.period == first.period and not middle.chaotic
    if c.kind in (CHAOS_ONSET, CHAOS_END):
        return middle.chaotic == first.chaotic
    if c.kind == GRAZING:
        return (middle.switch_range[c.surface, c.extreme] < 0) == (
            first.switch_range[c.surface, c.extreme] < 0
        )
    # a jump: nearer to the earlier end's attractor than to the later one's
    return hausdorff(middle.poincare, first.poincare) <= hausdorff(middle.poincare, second.poincare)


def hysteresis(
    values: np.ndarray,
    forward: list[Attractor | None],
    backward: list[Attractor | None],
    jump_fraction: float,
    scale: float,
    line: str,
) -> list[Event]:
    """Intervals where the forward and the backward line (both given by ascending ``values``)
    end on different attractors: Poincaré sets further apart than half of ``jump_fraction``
    × ``scale`` (a class or period label alone does not count: near a bifurcation the two
    lines may label one attractor differently). One event per run of disagreeing points."""
    differ = np.zeros(len(values), dtype=bool)
    for j, (f, b) in enumerate(zip(forward, backward, strict=True)):
        if f is None or b is None or not (f.ok and b.ok) or (f.chaotic and b.chaotic):
            continue
        d = hausdorff(f.poincare, b.poincare)
        differ[j] = bool(np.isfinite(d) and d > 0.5 * jump_fraction * scale)
    events = []
    j = 0
    while j < len(values):
        if not differ[j]:
            j += 1
            continue
        k = j
        while k + 1 < len(values) and differ[k + 1]:
            k += 1
        f, b = forward[j], backward[j]
        text = f"forward {_motion_text(f)}, backward {_motion_text(b)}; {k - j + 1} points"
        # the coexistence reaches past the disagreeing grid points, up to the neighbours
        lower = 0.5 * (values[j - 1] + values[j]) if j > 0 else values[j]
        upper = 0.5 * (values[k] + values[k + 1]) if k + 1 < len(values) else values[k]
        events.append(Event(line, HYSTERESIS, text, float(lower), float(upper), 0, True))
        j = k + 1
    return events
