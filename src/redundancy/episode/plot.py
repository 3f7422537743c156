"""The figure of one episode: path, joints inside their limits, heave (matplotlib, no pyplot)."""

from __future__ import annotations

import math
import os

from matplotlib.figure import Figure

from ..figures import plain_ticks, save_figure, sea_label
from .result import EpisodeResult

__all__ = ["plot_episode"]

_COLOURS = {
    "reference": "black",
    "tool": "#1f77b4",
    "commanded": "#ff7f0e",
    "joint limits": "#2ca02c",
    "stroke limits": "#d62728",
    "platform heave": "#555555",
    "heave estimate": "#9467bd",
    "settle": "black",
}


def _title(result: EpisodeResult) -> str:
    sc = result.scenario
    who = sc.method if sc.controller == "reactive" else f"{sc.controller} (MPC)"
    m = result.metrics
    words = [
        f"{who}, {sc.plant} plant, {sc.trajectory} ({sc.size}) in {sea_label(sc.sea_state)}, "
        f"seed {sc.seed}"
    ]
    facts = []
    if math.isfinite(m.get("rms_error_m", math.nan)):
        facts.append(f"RMS error {1e3 * m['rms_error_m']:.3g} mm")
    if math.isfinite(m.get("residual_heave_ratio", math.nan)):
        facts.append(f"residual heave {100 * m['residual_heave_ratio']:.3g} %")
    if "violation_steps" in m:
        facts.append(f"{int(m['violation_steps'])} steps over a limit")
    if facts:
        words.append(", ".join(facts) + f" (after {sc.settle:g} s settling)")
    return "\n".join(words)


def plot_episode(result: EpisodeResult, path: str | os.PathLike[str] | None = None) -> Figure:
    """Time series of one :class:`~redundancy.episode.EpisodeResult`.

    Panels: the world-frame path (reference vs. actual tool, horizontal vs. vertical); the three
    joints against their limit bands (joint limits shaded, cylinder-stroke limits dashed); the
    platform heave, the heave the controller was given and the tool's vertical world error.
    The title names the controller, plant, path and sea and gives the episode's headline
    metrics; one legend below the panels names every line drawn.

    Args:
        result: The episode.
        path: Also save the figure there (see :func:`redundancy.figures.save_figure`).
    """
    t = result.time
    sc = result.scenario
    fig = Figure(figsize=(12.0, 8.6), layout="constrained")
    grid = fig.add_gridspec(3, 2, width_ratios=(1.0, 1.25))
    ax_path = fig.add_subplot(grid[:2, 0])
    ref, tool = result.reference_world, result.tool_world
    ax_path.plot(ref[:, 0], ref[:, 2], color=_COLOURS["reference"], ls="--", lw=1.0,
                 label="reference (world)")
    ax_path.plot(tool[:, 0], tool[:, 2], color=_COLOURS["tool"], lw=1.0, label="tool (true)")
    ax_path.set_xlabel("world x [m]")
    ax_path.set_ylabel("world z [m]")
    ax_path.set_aspect("equal", adjustable="datalim")
    ax_path.set_title("tool path in the world frame", fontsize=10)
    plain_ticks(ax_path)
    names = ("theta1 [deg]", "theta2 [deg]", "delta [m]")
    scale = (180.0 / math.pi, 180.0 / math.pi, 1.0)
    joint_axes = []
    for i in range(3):
        ax = fig.add_subplot(grid[i, 1], sharex=joint_axes[0] if joint_axes else None)
        joint_axes.append(ax)
        ax.axhspan(
            result.joint_lower[i] * scale[i],
            result.joint_upper[i] * scale[i],
            color=_COLOURS["joint limits"],
            alpha=0.12,
            label="joint limits (band)",
        )
        for k, bound in enumerate((result.stroke_lower[i], result.stroke_upper[i])):
            ax.axhline(
                bound * scale[i], color=_COLOURS["stroke limits"], ls="--", lw=0.8,
                label="cylinder stroke limits" if k == 0 else "_nolegend_",
            )
        ax.plot(t, result.q_command[:, i] * scale[i], color=_COLOURS["commanded"], lw=0.8,
                label="joint commanded")
        ax.plot(t, result.q[:, i] * scale[i], color=_COLOURS["tool"], lw=1.0,
                label="joint actual")
        ax.set_ylabel(names[i])
        plain_ticks(ax)
        if i < 2:
            ax.tick_params(labelbottom=False)
        else:
            ax.set_xlabel("time [s]")
    joint_axes[0].set_title("joints against their limits", fontsize=10)
    ax_heave = fig.add_subplot(grid[2, 0])
    ax_heave.plot(t, result.heave, color=_COLOURS["platform heave"], lw=1.0,
                  label="platform heave (true)")
    ax_heave.plot(t, result.heave_estimate, color=_COLOURS["heave estimate"], lw=0.8, ls=":",
                  label="heave given to the controller")
    vertical = result.tool_world[:, 2] - result.reference_world[:, 2]
    ax_heave.plot(t, vertical, color=_COLOURS["tool"], lw=1.0, ls="-.",
                  label="tool vertical error (world)")
    ax_heave.axvline(sc.settle, color=_COLOURS["settle"], lw=0.8, ls=(0, (1, 3)),
                     label="end of settling")
    ax_heave.set_xlabel("time [s]")
    ax_heave.set_ylabel("heave, vertical error [m]")
    ax_heave.set_title("heave and the tool's vertical error", fontsize=10)
    plain_ticks(ax_heave)
    handles, labels = [], []
    for ax in (ax_path, *joint_axes, ax_heave):
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            if label not in labels:
                handles.append(handle)
                labels.append(label)
    fig.legend(handles, labels, loc="outside lower center", ncols=5, fontsize=8, frameon=False)
    fig.suptitle(_title(result), fontsize=11)
    if path is not None:
        save_figure(fig, path)
    return fig
