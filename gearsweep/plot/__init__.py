"""Figures from result stores (read only): ``render`` and the ``KINDS`` registry.

Each kind is ``function(store: h5py.File, out_dir: Path, fmt: str) -> list[Path]``; it writes
the figures that fit the store and returns [] when none do.  Figures are drawn on
``matplotlib.figure.Figure`` objects (Agg/PDF/SVG canvases), never through pyplot.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from pathlib import Path

import h5py

from gearsweep import SCHEMA_VERSION
from gearsweep.plot import bifurcation, phase, rms, stochastic
from gearsweep.plot._common import FORMATS, chaotic_spans, check_format, check_schema, study_name

KINDS: dict[str, Callable[[h5py.File, Path, str], list[Path]]] = {
    "bifurcation": bifurcation.render,
    "rms": rms.render,
    "phase": phase.render,
    "critical_variance": stochastic.render_critical_variance,
    "chaotic_index": stochastic.render_chaotic_index,
    "lle_histograms": stochastic.render_lle_histograms,
}

__all__ = ["FORMATS", "KINDS", "chaotic_spans", "render", "resolve_kinds"]


def resolve_kinds(kinds: str | Iterable[str] | None) -> list[str]:
    """The kind names to render (all of ``KINDS`` for None); ValueError for unknown ones."""
    if kinds is None:
        return list(KINDS)
    if isinstance(kinds, str):
        kinds = [kinds]
    names: list[str] = []
    for kind in kinds:
        name = str(kind).strip()
        if name not in KINDS:
            raise ValueError(f"unknown figure kind {kind!r}; known kinds: {', '.join(KINDS)}")
        if name not in names:
            names.append(name)
    return names


def render(
    store_path: str | Path,
    out_dir: str | Path | None = None,
    fmt: str = "png",
    kinds: str | Iterable[str] | None = None,
) -> list[Path]:
    """Render every figure kind that fits the store (or only ``kinds``).

    ``out_dir`` defaults to ``<store's parent>/<study>/`` and is created when a figure is
    written.  ``fmt`` is one of png, pdf, svg.  Returns the written paths (possibly []).
    """
    fmt = check_format(fmt)
    names = resolve_kinds(kinds)
    store_path = Path(store_path)
    with h5py.File(store_path, "r") as store:
        check_schema(store, SCHEMA_VERSION, store_path)
        if out_dir is None:
            out_dir = store_path.parent / study_name(store, store_path)
        out_dir = Path(out_dir)
        paths: list[Path] = []
        for name in names:
            paths.extend(KINDS[name](store, out_dir, fmt))
    return paths
