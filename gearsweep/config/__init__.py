"""Study files: read the YAML, apply ``--set`` overrides, validate once, fill in every default.

The resolved study is a tree of frozen dataclasses (:class:`Study`, :class:`Solver`,
:class:`Sweep`, ...) that the rest of gearsweep reads without further checks; grids are
:class:`Grid` and model parameters :class:`Params`. :func:`dump_study` writes a study back as
YAML (the text ``gearsweep validate`` prints and the store keeps as ``config_yaml``), which
:func:`resolve_study` reads back to an equal study.

Design. Each section is declared once, as a dataclass whose fields are its keys
(:mod:`gearsweep.config._schema`): ``key(default, check, doc)`` gives the YAML default, the
validator and the one-line meaning, and the field order is the key order of the file, of the
dump and of the checks. One generic resolver rejects unknown keys, fills defaults, runs the
checks and builds the frozen section; the same declarations generate the reference in
``docs/study-file.md`` (:func:`study_file_reference`).

Every problem is a :class:`ConfigError` whose text is one paragraph naming the file, the key
path (``sweep.values.start``, ``points[1].backlash``), ``(from --set)`` when an override wrote
the key, the offending value and what would be valid, with ``Did you mean `x`?`` for a
near-miss name; the command line turns it into exit code 2.

Modules: ``_yaml`` (loader, dumper), ``_messages`` (:class:`ConfigError`, the message
context), ``_checks`` (validators), ``_schema`` (the declarative mechanism), one module per
section (``model``, ``solver``, ``analysis``, ``sweep``, ``stochastic``, ``points``, ``run``),
``study`` (top level, loading, dumping), ``overrides`` (``--set``), ``resources`` (the memory
estimate), ``grid``, ``params``, ``reference`` and ``docs`` (the generated reference).
"""

from gearsweep.config._messages import ConfigError
from gearsweep.config.analysis import Analysis, Classify, Lyapunov, Poincare
from gearsweep.config.grid import Grid
from gearsweep.config.model import ModelSection
from gearsweep.config.params import Params
from gearsweep.config.reference import study_file_reference
from gearsweep.config.resources import estimate_bytes
from gearsweep.config.run import Run
from gearsweep.config.solver import Solver
from gearsweep.config.stochastic import CriticalVariance, Quadrature, Stochastic, Verification
from gearsweep.config.study import Study, dump_study, load_study, resolve_study
from gearsweep.config.sweep import Sweep

__all__ = [
    "Analysis",
    "Classify",
    "ConfigError",
    "CriticalVariance",
    "Grid",
    "Lyapunov",
    "ModelSection",
    "Params",
    "Poincare",
    "Quadrature",
    "Run",
    "Solver",
    "Stochastic",
    "Study",
    "Sweep",
    "Verification",
    "dump_study",
    "estimate_bytes",
    "load_study",
    "resolve_study",
    "study_file_reference",
]
