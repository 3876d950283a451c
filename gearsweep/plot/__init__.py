"""Figures from result stores: :func:`render` and the :data:`KINDS` registry.

One figure kind per module, each with ``render(reader, out_dir, fmt) -> list[Path]`` (the
figures that fit the store; [] when none does) and a ``figure(...)`` function on typed
records. Stores are read only through :func:`gearsweep.store.open_store`; the shared layers
(style, saving, labels, chaos shading, failed markers, Poincaré dots …) are in
:mod:`gearsweep.plot.layers`. Figures are drawn on ``matplotlib.figure.Figure`` objects
(Agg/PDF/SVG canvases), never through pyplot.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from contextlib import nullcontext
from pathlib import Path

from gearsweep.plot import (
    bifurcation,
    bifurcation_classes,
    chaotic_index,
    critical_variance,
    indicators,
    lle_histograms,
    maps,
    phase,
    rms,
    scalogram,
    spectrum,
    waterfall,
)
from gearsweep.plot.layers import FORMATS, chaotic_spans, check_format
from gearsweep.store import StoreReader, open_store

#: figure kind -> its render function, in the order :func:`render` writes them
KINDS: dict[str, Callable[[StoreReader, Path, str], list[Path]]] = {
    "bifurcation": bifurcation.render,
    "bifurcation_classes": bifurcation_classes.render,
    "chaos_indicators": indicators.render,
    "rms": rms.render,
    "waterfall": waterfall.render,
    "map": maps.render,
    "phase": phase.render,
    "spectrum": spectrum.render,
    "scalogram": scalogram.render,
    "critical_variance": critical_variance.render,
    "chaotic_index": chaotic_index.render,
    "lle_histograms": lle_histograms.render,
}

__all__ = [
    "FORMATS",
    "KINDS",
    "chaotic_spans",
    "default_out_dir",
    "kind_summaries",
    "render",
    "resolve_kinds",
]


def kind_summaries() -> dict[str, str]:
    """{kind: the first sentence of its module's docstring} (``gearsweep plot --kind list``)."""
    import sys

    out = {}
    for name, func in KINDS.items():
        doc = (sys.modules[func.__module__].__doc__ or "").strip()
        first = doc.split("\n\n", 1)[0].replace("\n", " ")
        out[name] = first.split(": ", 1)[-1] if first.startswith("``") else first
    return out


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


def default_out_dir(reader: StoreReader) -> Path:
    """``<store folder>/<study>/`` (the store's file stem when it names no study)."""
    header = reader.header()
    folder = Path(header.path).parent
    name = Path(header.study.strip()).name if header.study else ""
    if not name:
        name = Path(header.path).name.removesuffix(".partial").rsplit(".", 1)[0] or "study"
    return folder / name


def render(
    store: str | Path | StoreReader,
    out_dir: str | Path | None = None,
    fmt: str = "png",
    kinds: str | Iterable[str] | None = None,
) -> list[Path]:
    """Render every figure kind that fits the store (or only ``kinds``).

    Parameters
    ----------
    store : path of a store (a finished one, or the ``.partial`` of an unfinished run), or an
        open :class:`~gearsweep.store.StoreReader` (left open)
    out_dir : folder of the figures, created when one is written; default
        :func:`default_out_dir`
    fmt : png, pdf or svg
    kinds : names of :data:`KINDS` (None: all)

    Returns
    -------
    the written paths, possibly []
    """
    fmt = check_format(fmt)
    names = resolve_kinds(kinds)
    opened = nullcontext(store) if isinstance(store, StoreReader) else open_store(store)
    with opened as reader:
        out = Path(out_dir) if out_dir is not None else default_out_dir(reader)
        paths: list[Path] = []
        for name in names:
            paths.extend(KINDS[name](reader, out, fmt))
    return paths
