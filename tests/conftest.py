"""Shared test helpers."""

from __future__ import annotations

import errno
import os

import pytest


def fill_disk_after(monkeypatch, writes: int) -> None:
    """Make ``os.pwrite`` (how the store writes rows) fail with ENOSPC after ``writes`` calls,
    as a disk that fills up during a run; ``monkeypatch.undo()`` frees the space."""
    real = os.pwrite
    calls = [0]

    def filling(fd, data, offset):
        calls[0] += 1
        if calls[0] > writes:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(fd, data, offset)

    monkeypatch.setattr(os, "pwrite", filling)


@pytest.fixture(scope="session")
def cases_store(tmp_path_factory):
    """A real store of tests.analysis_stores.CASES_STUDY (cases, spectra, 0–1 test)."""
    from analysis_stores import CASES_STUDY, run

    return run(CASES_STUDY, tmp_path_factory.mktemp("views") / "cases.h5")


@pytest.fixture(scope="session")
def map_store(tmp_path_factory):
    """A real store of tests.analysis_stores.MAP_STUDY (a two-parameter map)."""
    from analysis_stores import MAP_STUDY, run

    return run(MAP_STUDY, tmp_path_factory.mktemp("views") / "map.h5")
