"""``chaos_indicators``: the two chaos indicators of a sweep side by side, for stores with the
0–1 test (``analysis.zero_one``).

Top panel: the largest Lyapunov exponent λ1 vs the swept parameter, one line per sweep line,
with the LLE = 0 line. Bottom panel: K of the 0–1 test (Gottwald & Melbourne, on the Poincaré
samples of the first observable) vs the parameter with the threshold K = 0.5
(:data:`~gearsweep.analysis.zero_one.ZERO_ONE_CHAOTIC`). Points where the indicators disagree
(chaotic motion class, :func:`~gearsweep.analysis.classify.is_chaotic`, but K ≤ 0.5, or the
other way round; :func:`~gearsweep.plot.motion_classes.disagree`) are open red circles on
both panels, counted in the title and the legend. Failed points are red crosses at the
bottom; rows not computed yet are left out. File ``chaos_indicators.<fmt>``.
"""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from gearsweep.analysis.zero_one import ZERO_ONE_CHAOTIC
from gearsweep.plot.layers import (
    CHAOS_RULE,
    Sweep,
    finish_sweep,
    fmt_value,
    line_handles,
    new_figure,
    no_data_text,
    plot_rows,
    plural,
    save_figure,
    style,
    wrap_parts,
)
from gearsweep.plot.motion_classes import disagree
from gearsweep.store import StoreReader

STEM = "chaos_indicators"
#: (width, height) in inches
FIGSIZE = (7.0, 5.6)
DISAGREE_COLOR = "#d62728"
DISAGREE_MARK = {
    "ls": "none",
    "marker": "o",
    "ms": 7.0,
    "mfc": "none",
    "mew": 1.2,
    "mec": DISAGREE_COLOR,
}
THRESHOLD_STYLE = {"color": "0.2", "lw": 0.9, "ls": (0, (5, 2.5))}


def disagree_text(n: int) -> str:
    """'LLE and 0–1 disagree: 3 points'."""
    return f"LLE and 0–1 disagree: {plural(n, 'point')}"


def n_disagree(sweep: Sweep) -> int:
    """Points of every line where the two indicators disagree."""
    return int(sum(disagree(ln).sum() for ln in sweep.lines))


def zero_one_label(sweep: Sweep) -> str:
    """'K (0–1 test on λ)': the 0–1 test runs on the first Poincaré observable."""
    return f"K (0–1 test on {sweep.observable_symbol(0)})"


def figure(sweep: Sweep) -> Figure:
    """The chaos-indicators figure (not saved) of lines with the 0–1 test.

    Parameters
    ----------
    sweep : sweep lines whose ``zero_one_test`` is set (:meth:`Sweep.read`, filtered)

    Returns
    -------
    the figure: ``fig.axes`` = [λ1 panel, K panel]
    """
    with style():
        fig = new_figure(FIGSIZE)
        ax_lle, ax_k = fig.subplots(2, 1, sharex=True)
        if sweep.has_lyapunov:
            plot_rows(ax_lle, sweep, lambda ln: ln.lle if ln.lyapunov.shape[1] else None)
            ax_lle.axhline(0.0, color="0.25", lw=0.8, ls="--", zorder=2)
        else:
            no_data_text(ax_lle, "no Lyapunov exponents in this store")
        ax_lle.set_ylabel(sweep.lle_label())
        plot_rows(ax_k, sweep, lambda ln: ln.zero_one if ln.zero_one_test else None)
        ax_k.axhline(ZERO_ONE_CHAOTIC, zorder=2, **THRESHOLD_STYLE)
        ax_k.set_ylabel(zero_one_label(sweep))
        lo, hi = ax_k.get_ylim()
        ax_k.set_ylim(min(lo, -0.05), max(hi, 1.05))
        ax_lle.tick_params(labelbottom=False)

        n_off = 0
        for line in sweep.lines:
            off = disagree(line)
            n_off += int(off.sum())
            if not off.any():
                continue
            x = line.values[off]
            ax_lle.plot(x, line.lle[off], zorder=5, **DISAGREE_MARK)
            ax_k.plot(x, line.zero_one[off], zorder=5, **DISAGREE_MARK)

        handles = line_handles(sweep)
        handles.append(
            Line2D(
                [],
                [],
                label=f"K = {fmt_value(ZERO_ONE_CHAOTIC)} (0–1 threshold)",
                **THRESHOLD_STYLE,
            )
        )
        handles.append(Line2D([], [], label=disagree_text(n_off), **DISAGREE_MARK))
        finish_sweep(fig, ax_k, sweep, handles)
        rules = [
            f"LLE: chaotic = {CHAOS_RULE}",
            f"0–1 test: chaotic = K > {fmt_value(ZERO_ONE_CHAOTIC)}",
            f"they disagree at {plural(n_off, 'point')}",
        ]
        fig.suptitle(f"{sweep.title()}\n{wrap_parts(rules, 90)}")
    return fig


def render(reader: StoreReader, out_dir: Path, fmt: str) -> list[Path]:
    """Write ``chaos_indicators.<fmt>``; [] when no sweep line of the store has the 0–1
    test."""
    sweep = Sweep.read(reader)
    if sweep is None:
        return []
    lines = [ln for ln in sweep.lines if ln.zero_one_test]
    if not lines:
        return []
    return [save_figure(figure(Sweep(lines, sweep.study, sweep.model)), out_dir, STEM, fmt)]
