"""Running a study: plan, tasks, worker pool, the sweep and stochastic drivers.

Data flow (one way, no module imports one above it): :mod:`plan` (study -> lines, store
groups, worker count) and :mod:`tasks` (what a worker computes, typed results) ->
:mod:`pool` (where tasks run; worker deaths, interruption) -> :mod:`sweep` and
:mod:`stochastic` (what to compute and what to write) -> :mod:`run` (``run_study``).
"""

from gearsweep.runner.plan import default_jobs, sweep_lines
from gearsweep.runner.pool import RunError
from gearsweep.runner.run import RunReport, count_failed, run_study

__all__ = ["RunError", "RunReport", "count_failed", "default_jobs", "run_study", "sweep_lines"]
