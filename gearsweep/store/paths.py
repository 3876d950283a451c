"""The files of one store ``<store>``: the store itself and the ones beside it during a run."""

from __future__ import annotations

from pathlib import Path


def _beside(path: Path, suffix: str) -> Path:
    path = Path(path)
    return path.with_name(path.name + suffix)


def partial_path(path: Path) -> Path:
    """``<store>.partial``: the store while its run is unfinished (opens at any moment)."""
    return _beside(path, ".partial")


def journal_path(path: Path) -> Path:
    """``<store>.partial.journal``: finished stochastic tasks of the unfinished run."""
    return _beside(path, ".partial.journal")


def tmp_path(path: Path) -> Path:
    """``<store>.partial.tmp``: the partial store while it is being created."""
    return _beside(path, ".partial.tmp")


def finishing_path(path: Path) -> Path:
    """``<store>.finishing``: the finished store before its final rename."""
    return _beside(path, ".finishing")


def lock_path(path: Path) -> Path:
    return _beside(path, ".lock")
