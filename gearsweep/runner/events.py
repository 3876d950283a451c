"""The bifurcation events of a study's sweep lines (``analysis.events``): candidates between
neighbouring grid points from the written rows, then one bisection task per candidate on the
pool, then the hysteresis intervals between the forward and backward lines of each case.

A bisection computes the middle of its bracket as the line did: an independent line from the
study's initial state, a continuation line from the final state of the bracket's earlier end
in run order, moving that end (and its state) when the new point falls on its side. So an
event of a forward line is located on the branch the forward line followed, which is what
makes the two ends of a hysteresis loop come out as two different jumps. The results depend
only on the rows and the study, not on the workers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gearsweep.analysis.classify import is_chaotic
from gearsweep.analysis.events import (
    JUMP,
    PERIOD_DOUBLING,
    Attractor,
    Candidate,
    candidates,
    hausdorff,
    hysteresis,
    same_side,
)
from gearsweep.config import Study
from gearsweep.models import get_model
from gearsweep.records import Event, EventTable
from gearsweep.runner import interrupt
from gearsweep.runner.plan import LinePlan, parameter_labels
from gearsweep.runner.tasks import compute_point


@dataclass(frozen=True)
class EventSearch:
    """Bisection of one candidate event of one line (a pool task).

    ``start`` and ``end``: the bracket's swept values in run order, with their attractors;
    ``assignments`` the line's other parameter values (a case's overrides); ``y_start`` the
    final state at ``start`` (continuation lines) or None (independent: the initial state).
    """

    study: Study
    line: str
    candidate: Candidate
    start: float
    end: float
    first: Attractor
    second: Attractor
    assignments: tuple[tuple[str, float | None], ...]
    y_start: tuple[float, ...] | None
    tolerance: float
    scale: float
    surface: str

    def run(self) -> Event:
        model = get_model(self.study.model.name)
        parameter = self.study.sweep.parameter
        a, b = self.start, self.end
        fa, fb = self.first, self.second
        y = None if self.y_start is None else np.asarray(self.y_start, float)
        evaluations = 0
        located = True
        limit = 2 + math.ceil(math.log2(max(abs(b - a) / self.tolerance, 1.0)))
        while abs(b - a) > self.tolerance:
            interrupt.check()
            if evaluations >= limit:
                located = False
                break
            m = 0.5 * (a + b)
            params, solver = self.study.settings_at({**dict(self.assignments), parameter: m})
            record, _, _ = compute_point(model, self.study, params, solver, y)
            evaluations += 1
            if record.status != 0:
                located = False
                break
            mid = Attractor.of_record(record)
            if same_side(self.candidate, fa, fb, mid):
                a, fa = m, mid
                if y is not None:
                    y = np.asarray(record.final_state, float)
            else:
                b, fb = m, mid
        size = hausdorff(fa.poincare, fb.poincare) / self.scale if self.scale > 0 else math.nan
        kind, detail = self.candidate.kind, self.candidate.detail
        if kind == JUMP and not size > 0.5 * self.study.analysis.events.jump_fraction:
            kind = ""  # continuous: the change shrank with the bracket
        elif kind == PERIOD_DOUBLING and size > self.study.analysis.events.jump_fraction:
            kind, detail = JUMP, f"{detail} (with a jump)"
        return Event(
            self.line,
            kind,
            detail,
            min(a, b),
            max(a, b),
            evaluations,
            located,
            float(size),
            self.surface,
        )

    def failed(self, message: str) -> Event:
        return Event(
            self.line,
            self.candidate.kind,
            f"{self.candidate.detail} (not located: {message})",
            min(self.start, self.end),
            max(self.start, self.end),
        )


def _attractors(writer, line: LinePlan) -> list[Attractor | None]:
    """The line's rows in run order as attractors (None: not done or failed)."""
    g = line.group
    done = writer.column(g, "done").astype(bool).ravel()
    status = writer.column(g, "status")
    motion = writer.column(g, "motion")
    period = writer.column(g, "period")
    poincare = writer.column(g, "poincare")
    ranges = writer.column(g, "switch_range")
    out: list[Attractor | None] = []
    for i in range(line.n):
        if not done[i] or status[i] != 0:
            out.append(None)
            continue
        first = poincare[i, :, 0] if poincare.shape[2] else np.empty(0)
        out.append(
            Attractor(
                True,
                bool(is_chaotic(motion[i])),
                int(period[i]),
                first[np.isfinite(first)],
                np.asarray(ranges[i], float),
                int(motion[i]),
            )
        )
    return out


def _scale(rows: list[Attractor | None]) -> float:
    pts = [r.poincare for r in rows if r is not None and r.poincare.size]
    if not pts:
        return 0.0
    allp = np.concatenate(pts)
    return float(allp.max() - allp.min())


def _tolerance(study: Study, values: np.ndarray) -> float:
    tol = study.analysis.events.tolerance
    if tol is not None:
        return float(tol)
    spacing = float(np.min(np.abs(np.diff(values)))) if len(values) > 1 else 1.0
    return spacing / 32.0


def event_tasks(study: Study, lines: list[LinePlan], writer) -> tuple[list, dict]:
    """(bisection tasks, {line group: (values ascending, attractors ascending, scale)})."""
    model = get_model(study.model.name)
    names = model.switch_name_list()
    cfg = study.analysis.events
    tasks: list = []
    seen: dict[str, tuple] = {}
    for line in lines:
        if line.rows is not None:
            continue  # maps: events are along 1-parameter lines
        rows = _attractors(writer, line)
        values = np.asarray(line.values, float)
        ascending = bool(len(values) < 2 or values[-1] > values[0])
        order = np.argsort(values, kind="stable")
        scale = _scale(rows)
        seen[line.group] = (values[order], [rows[i] for i in order], scale, line)
        tol = _tolerance(study, values)
        found = candidates(rows, names, ascending, cfg.jump_fraction, scale)
        for c in found[: cfg.max_events]:
            assignment = line.assignments(study, c.first)[:-1]  # all but the swept value
            y0 = None
            if line.continuation:
                y0 = tuple(float(v) for v in writer.final_state(line.group, c.first))
            tasks.append(
                EventSearch(
                    study,
                    line.group,
                    c,
                    float(values[c.first]),
                    float(values[c.second]),
                    rows[c.first],
                    rows[c.second],
                    assignment,
                    y0,
                    tol,
                    scale,
                    names[c.surface] if c.surface >= 0 else "",
                )
            )
    return tasks, seen


def find_events(study: Study, lines: list[LinePlan], writer, pool, progress=None) -> EventTable:
    """Every event of the study's sweep lines: candidates, bisections on ``pool``, hysteresis.
    The table is sorted by line (in ``lines`` order), then by value."""
    tasks, seen = event_tasks(study, lines, writer)
    results: dict[int, Event] = {}
    index = {id(t): k for k, t in enumerate(tasks)}

    def collect(task, event) -> list:
        results[index[id(task)]] = event
        if progress is not None:
            progress(max(1, event.evaluations))
        return []

    if tasks:
        pool.run(tasks, collect)
    events = [results[k] for k in sorted(results) if results[k].kind]
    cfg = study.analysis.events
    by_case: dict[int, dict[str, tuple]] = {}
    for entry in seen.values():
        line = entry[3]
        by_case.setdefault(line.case_index, {})[line.direction] = entry
    for lines_of_case in by_case.values():
        if "forward" not in lines_of_case or "backward" not in lines_of_case:
            continue
        fv, frows, fscale, fline = lines_of_case["forward"]
        _, brows, bscale, _ = lines_of_case["backward"]
        name = fline.group.rsplit("/", 1)[0] + "/both"
        name = name.removeprefix("sweep/")
        events += hysteresis(fv, frows, brows, cfg.jump_fraction, max(fscale, bscale), name)
    rank = {line.group.removeprefix("sweep/"): k for k, line in enumerate(lines)}
    for e in events:
        e.line = e.line.removeprefix("sweep/")
    events.sort(key=lambda e: (rank.get(e.line, len(rank)), e.line, e.lower, e.kind))
    tolerance = {
        line.group.removeprefix("sweep/"): _tolerance(study, np.asarray(line.values, float))
        for line in lines
        if line.rows is None
    }
    _, unit = parameter_labels(get_model(study.model.name), study.sweep.parameter)
    return EventTable(events, study.sweep.parameter, unit, tolerance, cfg.jump_fraction)
