"""Plug-in models: a model module outside the package, named by ``model.name``.

Two spellings (docs/models.md, "Plug-in models"):

* a Python file, ``./models/duffing.py`` (relative to the study file, or absolute): loaded
  under a module name derived from its absolute path (``gearsweep_plugin_<stem>_<hash>``), so
  that the generated kernel imports it by that name in every worker process;
* a dotted path, ``mypkg.gears`` or ``mypkg.gears:MY_MODEL``: an importable module (on
  ``sys.path`` in every worker) and the attribute holding the :class:`Model` (``MODEL`` by
  default).

A spec is resolved to a *canonical name* (the absolute file path, or the dotted path) which
:func:`gearsweep.models.get_model` takes; the resolved study holds that name. Everything that
can be wrong with a plug-in before compiling (missing file, syntax error, an exception while
importing it, no ``MODEL``, missing functions, inconsistent sizes) raises
:class:`ModelLoadError` naming the file and what is missing.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import re
import sys
from pathlib import Path
from types import ModuleType

from gearsweep.models.base import RESET, Model

#: functions every model module defines
REQUIRED_FUNCTIONS = ("excitation", "rhs", "observables")
_DOTTED = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*(:[A-Za-z_][A-Za-z0-9_]*)?")


class ModelLoadError(Exception):
    """A plug-in model that cannot be used; ``source`` is the file (or dotted path)."""

    def __init__(self, source: str, reason: str):
        super().__init__(f"{source}: {reason}")
        self.source = source
        self.reason = reason


def is_plugin_spec(name: str) -> bool:
    """Whether ``name`` names a plug-in (a ``.py`` file or a dotted path) rather than a
    registered model."""
    return name.endswith(".py") or "/" in name or "." in name or ":" in name


def is_file_spec(name: str) -> bool:
    return name.endswith(".py") or "/" in name


def canonical_name(spec: str, base_dir: str | Path | None = None) -> str:
    """The name :func:`load_plugin` takes: a file spec made absolute (relative to
    ``base_dir``, default the working directory), a dotted path as it is."""
    if is_file_spec(spec):
        path = Path(spec).expanduser()
        if not path.is_absolute():
            path = Path(base_dir or ".") / path
        return str(path.resolve())
    return spec


def _module_name(path: Path) -> str:
    stem = re.sub(r"[^A-Za-z0-9_]", "_", path.stem)
    digest = hashlib.sha1(str(path).encode()).hexdigest()[:10]
    return f"gearsweep_plugin_{stem}_{digest}"


def _import_file(path: Path) -> ModuleType:
    if not path.exists():
        raise ModelLoadError(str(path), "no such file")
    if not path.is_file():
        raise ModelLoadError(str(path), "is not a file")
    name = _module_name(path)
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:  # pragma: no cover - a .py file always has one
        raise ModelLoadError(str(path), "cannot be loaded as a Python module")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except SyntaxError as exc:
        del sys.modules[name]
        raise ModelLoadError(str(path), f"syntax error at line {exc.lineno}: {exc.msg}") from None
    except Exception as exc:
        del sys.modules[name]
        raise ModelLoadError(
            str(path), f"importing it raised {type(exc).__name__}: {exc}"
        ) from None
    return module


def _import_dotted(spec: str) -> tuple[ModuleType, str]:
    if not _DOTTED.fullmatch(spec):
        raise ModelLoadError(spec, "is neither a .py file nor a dotted module path (pkg.mod:NAME)")
    module_name, _, attr = spec.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        raise ModelLoadError(spec, f"module not found ({exc})") from None
    except SyntaxError as exc:
        raise ModelLoadError(
            f"{exc.filename or spec}", f"syntax error at line {exc.lineno}: {exc.msg}"
        ) from None
    except Exception as exc:
        raise ModelLoadError(spec, f"importing it raised {type(exc).__name__}: {exc}") from None
    return module, attr or "MODEL"


def check_contract(module: ModuleType, model: object, source: str) -> Model:
    """The module's model if it satisfies the contract, else ModelLoadError naming what is
    missing."""
    if not isinstance(model, Model):
        raise ModelLoadError(
            source,
            "MODEL must be a gearsweep.models.base.Model instance (see docs/models.md), "
            f"got {type(model).__name__}",
        )
    errors = model.contract_errors()
    missing = [f for f in REQUIRED_FUNCTIONS if not callable(getattr(module, f, None))]
    if isinstance(model.n_switch, int) and model.n_switch > 0:
        if not callable(getattr(module, "switching", None)):
            missing.append("switching")
    if RESET in model.switch_kind_list() and not callable(getattr(module, "reset", None)):
        missing.append("reset")
    if missing:
        errors.insert(0, f"does not define the function(s) {', '.join(missing)}")
    if errors:
        raise ModelLoadError(source, "; ".join(errors) + " (the model contract: docs/models.md)")
    return model


def load_plugin(name: str) -> Model:
    """The :class:`Model` of a canonical plug-in name (see :func:`canonical_name`)."""
    if is_file_spec(name):
        path = Path(name)
        module = _import_file(path)
        attr = "MODEL"
        source = str(path)
    else:
        module, attr = _import_dotted(name)
        source = getattr(module, "__file__", None) or name
    if not hasattr(module, attr):
        raise ModelLoadError(
            source,
            f"defines no {attr} (a gearsweep.models.base.Model instance; the model contract: "
            "docs/models.md)",
        )
    model = check_contract(module, getattr(module, attr), source)
    # the generated kernel imports the functions from the module under the name it has here
    model.module = module.__name__
    return model
