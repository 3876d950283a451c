"""The figure of ``gearsweep stiffness --plot``: K(φ) over two mesh periods, the phases
where two or more tooth pairs are in contact shaded (matplotlib imported here only)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from gearsweep.mesh.stiffness import MeshStiffness


def plot_mesh_stiffness(result: MeshStiffness, path: str | Path, periods: int = 2) -> Path:
    """Write the figure of ``result`` to ``path`` (format from the suffix).

    Parameters
    ----------
    result : the mesh stiffness over one period
    path : output file (.png, .pdf, .svg)
    periods : number of mesh periods drawn

    Returns
    -------
    the path written
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(result.phase)
    phase = np.concatenate([result.phase + p for p in range(periods)] + [[float(periods)]])
    k = np.concatenate([result.stiffness] * periods + [result.stiffness[:1]]) / 1e6
    count = np.concatenate([result.pairs_in_contact] * periods + [result.pairs_in_contact[:1]])
    g = result.geometry
    fig, ax = plt.subplots(figsize=(7.0, 3.6), constrained_layout=True)
    lo = int(count.min())
    for c in range(lo + 1, int(count.max()) + 1):
        ax.fill_between(
            phase,
            0,
            1,
            where=count >= c,
            step="post",
            transform=ax.get_xaxis_transform(),
            color="C1",
            alpha=0.12 * (c - lo),
            linewidth=0,
            label=f"{c} pairs in contact" if c == lo + 1 else None,
        )
    ax.step(phase, k, where="post", color="C0", linewidth=1.2, label="K(φ)")
    ax.axhline(result.mean / 1e6, color="k", linewidth=0.8, linestyle="--", label="mean")
    ax.set_xlim(0, periods)
    ax.set_xlabel("mesh phase φ [periods]")
    ax.set_ylabel("mesh stiffness [N/µm]")
    title = (
        f"{g.kind} z = {g.teeth[0]}/{g.teeth[1]}, m = {g.module * 1e3:g} mm, "
        f"b = {g.face_width * 1e3:g} mm, α = {g.pressure_angle_deg:g}°"
    )
    if g.kind == "bevel":
        title += f", β = {g.spiral_angle_deg:g}°"
    ax.set_title(title + f"; ε = {result.contact_ratio:.3f}, {n} positions", fontsize=9)
    ax.legend(loc="lower right", fontsize=8)
    path = Path(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
