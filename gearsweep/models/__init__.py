"""Registry of gear models. Each model module defines ``MODEL`` and the numba functions
listed in :mod:`gearsweep.models.base`. Besides the registered names, :func:`get_model` takes
the canonical name of a plug-in model (a file path or a dotted path,
:mod:`gearsweep.models.plugins`)."""

from __future__ import annotations

import importlib

from gearsweep.models.base import Model, Parameter
from gearsweep.models.plugins import ModelLoadError, canonical_name, is_plugin_spec, load_plugin

#: registry key -> module path; modules are imported on first use (numba import is slow)
_MODULES = {
    "sbg_mesh": "gearsweep.models.sbg_mesh",
    "sbg_8dof": "gearsweep.models.sbg_8dof",
    "sbg_torsional": "gearsweep.models.sbg_torsional",
    "spur_3dof": "gearsweep.models.spur_3dof",
    "straight_bevel_7dof": "gearsweep.models.straight_bevel_7dof",
    "sbg_bearings": "gearsweep.models.sbg_bearings",
}
#: canonical plug-in name -> its Model (loaded once per process)
_PLUGINS: dict[str, Model] = {}


def register_model(name: str, module: str) -> None:
    """Register (or replace) a model module under ``name``. The module must be importable by
    that dotted path in every worker process and define ``MODEL`` and the numba functions."""
    _MODULES[name] = module


def unregister_model(name: str) -> None:
    _MODULES.pop(name, None)


def registry_module(name: str) -> str:
    """The dotted path of the module that defines the registered model ``name``'s ``MODEL``
    (its numba functions may live in another: ``Model.module``, e.g. a model that gives other
    equations' parameters a new table)."""
    return _MODULES[name]


def model_names() -> list[str]:
    return sorted(_MODULES)


def get_model(name: str) -> Model:
    """The :class:`Model` registered under ``name``, or the plug-in model a canonical plug-in
    name points at; KeyError if there is none, ModelLoadError for a broken plug-in."""
    if name in _MODULES:
        return importlib.import_module(_MODULES[name]).MODEL
    if is_plugin_spec(name):
        if name not in _PLUGINS:
            _PLUGINS[name] = load_plugin(name)
        return _PLUGINS[name]
    raise KeyError(name)


__all__ = [
    "Model",
    "ModelLoadError",
    "Parameter",
    "canonical_name",
    "get_model",
    "is_plugin_spec",
    "model_names",
    "register_model",
    "registry_module",
    "unregister_model",
]
