"""Registry of gear models. Each model module defines ``MODEL`` and the numba functions
listed in :mod:`gearsweep.models.base`."""

from __future__ import annotations

import importlib

from gearsweep.models.base import Model, Parameter

#: registry key -> module path; modules are imported on first use (numba import is slow)
_MODULES = {
    "sbg_mesh": "gearsweep.models.sbg_mesh",
}


def register_model(name: str, module: str) -> None:
    """Register (or replace) a model module under ``name``. The module must be importable by
    that dotted path in every worker process and define ``MODEL`` and the numba functions."""
    _MODULES[name] = module


def unregister_model(name: str) -> None:
    _MODULES.pop(name, None)


def model_names() -> list[str]:
    return sorted(_MODULES)


def get_model(name: str) -> Model:
    """The :class:`Model` registered under ``name``; KeyError if there is none."""
    if name not in _MODULES:
        raise KeyError(name)
    return importlib.import_module(_MODULES[name]).MODEL


__all__ = ["Model", "Parameter", "get_model", "model_names", "register_model", "unregister_model"]
