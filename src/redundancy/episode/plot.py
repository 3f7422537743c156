"""The figure of one episode: path, joints inside their limits, heave (matplotlib, no pyplot)."""

from __future__ import annotations

import math
import os

from matplotlib.figure import Figure

from ..figures import save_figure
from .result import EpisodeResult

__all__ = ["plot_episode"]


def plot_episode(result: EpisodeResult, path: str | os.PathLike[str] | None = None) -> Figure:
    """Time series of one :class:`~redundancy.episode.EpisodeResult`.

    Panels: the world-frame path (reference vs. actual tool, horizontal vs. vertical); the three
    joints against their limit bands (joint limits shaded, cylinder-stroke limits dashed); the
    platform heave against the tool's vertical world error.
    """
    t = result.time
    fig = Figure(figsize=(12.0, 8.0))
    grid = fig.add_gridspec(3, 2)
    ax_path = fig.add_subplot(grid[:2, 0])
    ref, tool = result.reference_world, result.tool_world
    ax_path.plot(ref[:, 0], ref[:, 2], "k--", lw=1.0, label="reference")
    ax_path.plot(tool[:, 0], tool[:, 2], "C0", lw=1.0, label="tool")
    ax_path.set_xlabel("world x [m]")
    ax_path.set_ylabel("world z [m]")
    ax_path.set_aspect("equal", adjustable="datalim")
    ax_path.legend(fontsize=8)
    sc = result.scenario
    ax_path.set_title(f"{sc.method} / {sc.plant} / {sc.trajectory} ({sc.size}) / {sc.sea_state}")
    names = ("theta1 [deg]", "theta2 [deg]", "delta [m]")
    scale = (180.0 / math.pi, 180.0 / math.pi, 1.0)
    for i in range(3):
        ax = fig.add_subplot(grid[i, 1])
        ax.axhspan(
            result.joint_lower[i] * scale[i],
            result.joint_upper[i] * scale[i],
            color="C2",
            alpha=0.12,
            label="joint limits",
        )
        for bound in (result.stroke_lower[i], result.stroke_upper[i]):
            ax.axhline(bound * scale[i], color="C3", ls="--", lw=0.8)
        ax.plot(t, result.q_command[:, i] * scale[i], "C1", lw=0.8, label="commanded")
        ax.plot(t, result.q[:, i] * scale[i], "C0", lw=1.0, label="actual")
        ax.set_ylabel(names[i])
        if i == 0:
            ax.legend(fontsize=7, loc="upper right")
        if i == 2:
            ax.set_xlabel("time [s]")
    ax_heave = fig.add_subplot(grid[2, 0])
    ax_heave.plot(t, result.heave, "C7", lw=1.0, label="platform heave (true)")
    ax_heave.plot(t, result.heave_estimate, "C4", lw=0.8, ls=":", label="heave estimate")
    vertical = result.tool_world[:, 2] - result.reference_world[:, 2]
    ax_heave.plot(t, vertical, "C0", lw=1.0, label="tool vertical error")
    ax_heave.axvline(sc.settle, color="k", lw=0.6, ls=":")
    ax_heave.set_xlabel("time [s]")
    ax_heave.set_ylabel("[m]")
    ax_heave.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig
