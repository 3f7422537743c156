"""Figures of a sweep and of one episode (matplotlib, no pyplot state: safe in workers and CLIs).

* :func:`plot_error_vs_violations`: the headline figure, RMS tool error against the share of
  steps over a limit, one colour per method, one panel per plant;
* :func:`plot_latency`: distributions of the per-episode median and p99 solve times;
* :func:`plot_episode` (from :mod:`redundancy.episode.plot`): one episode's time series
  (reference vs. actual, joints inside their limit bands, platform heave vs. tool heave).
"""

from __future__ import annotations

import math
import os
from collections import defaultdict
from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from ..episode.plot import plot_episode
from ..figures import save_figure

__all__ = ["ERROR_FLOOR_MM", "plot_episode", "plot_error_vs_violations", "plot_latency"]

ERROR_FLOOR_MM = 1e-3
"""Errors below this [mm] (1 um: exact tracking up to round-off) are drawn at it."""


def _float(value: Any) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        return float("nan")


def _save(fig: Figure, path: str | os.PathLike[str] | None) -> Figure:
    if path is not None:
        save_figure(fig, path)
    return fig


def _label(row: dict[str, Any]) -> str:
    return row["method"] if row["controller"] == "reactive" else row["controller"]


def plot_error_vs_violations(
    rows: Sequence[dict[str, Any]], path: str | os.PathLike[str] | None = None
) -> Figure:
    """RMS tool error [mm] against time over limits [%], per method (the headline figure).

    One panel per plant (columns) and sea state (rows), one colour per method; small markers
    are episodes, large ones the method's mean (geometric for the error) per path size
    (circle: nominal, triangle: stretched), joined by a line, so the move from nominal to
    stretched paths shows where each method pays: in error (up) or in
    violations (right). Errors below 1 um are drawn at 1 um. The x axis is symmetric-log so
    that zero violations stay on the plot.
    """
    from matplotlib import colormaps
    from matplotlib.lines import Line2D

    plants = sorted({str(r["plant"]) for r in rows}) or ["kinematic"]
    seas = sorted({str(r["sea_state"]) for r in rows}) or ["still"]
    fig = Figure(figsize=(6.0 * len(plants), 4.6 * len(seas)))
    axes = fig.subplots(len(seas), len(plants), squeeze=False)
    labels = sorted({_label(r) for r in rows})
    cmap = colormaps["tab10" if len(labels) <= 10 else "tab20"]
    colours = {m: cmap(i % cmap.N) for i, m in enumerate(labels)}
    shapes = {"nominal": "o", "stretched": "^"}
    panels = [
        (axes[i, j], plant, sea) for i, sea in enumerate(seas) for j, plant in enumerate(plants)
    ]
    for ax, plant, sea in panels:
        groups: dict[tuple[str, str], list[tuple[float, float]]] = defaultdict(list)
        for r in rows:
            if str(r["plant"]) != plant or str(r["sea_state"]) != sea or r.get("error"):
                continue
            n_steps = max(_float(r["duration"]) / _float(r["dt"]), 1.0)
            x = 100.0 * _float(r["violation_steps"]) / n_steps
            y = max(1e3 * _float(r["rms_error_m"]), ERROR_FLOOR_MM)
            if math.isfinite(x) and math.isfinite(y):
                groups[(_label(r), str(r.get("size", "nominal")))].append((x, y))
        for method in labels:
            means = []
            for size, marker in shapes.items():
                points = groups.get((method, size))
                if not points:
                    continue
                pts = np.asarray(points)
                ax.scatter(
                    pts[:, 0], pts[:, 1], s=12, alpha=0.3, color=colours[method], marker=marker
                )
                means.append(np.array([pts[:, 0].mean(), np.exp(np.log(pts[:, 1]).mean())]))
                ax.scatter(
                    *means[-1],
                    s=90,
                    color=colours[method],
                    marker=marker,
                    edgecolor="black",
                    zorder=3,
                )
            if len(means) == 2:
                ax.plot(*np.asarray(means).T, color=colours[method], lw=1.0, alpha=0.7)
        ax.set_xscale("symlog", linthresh=0.1)
        ax.set_yscale("log")
        ax.set_xlabel("time over a joint or stroke limit [%]")
        ax.set_ylabel(f"RMS tool error after settling [mm] (floor {ERROR_FLOOR_MM:g})")
        ax.set_title(f"{plant} plant, {sea} sea: error vs. limit violations")
        ax.grid(True, which="both", alpha=0.3)
        present = [m for m in labels if any(k[0] == m for k in groups)]
        handles = [Line2D([], [], color=colours[m], marker="s", ls="", label=m) for m in present]
        handles += [
            Line2D([], [], color="gray", marker=mk, ls="", label=f"mean, {size}")
            for size, mk in shapes.items()
        ]
        if present:
            ax.legend(handles=handles, fontsize=8, loc="best")
    return _save(fig, path)


def plot_latency(
    rows: Sequence[dict[str, Any]], path: str | os.PathLike[str] | None = None
) -> Figure:
    """Box plots of the per-episode median and p99 controller call times [us] per method."""
    groups: dict[str, dict[str, list[float]]] = defaultdict(lambda: {"median": [], "p99": []})
    for r in rows:
        if r.get("error"):
            continue
        key = f"{_label(r)} ({r['plant'][:4]})"
        groups[key]["median"].append(_float(r["solve_us_median"]))
        groups[key]["p99"].append(_float(r["solve_us_p99"]))
    names = sorted(groups)
    fig = Figure(figsize=(max(6.0, 0.9 * len(names) + 2), 4.5))
    ax = fig.subplots()
    if names:
        pos = np.arange(len(names))
        ax.boxplot(
            [groups[n]["median"] for n in names],
            positions=pos - 0.18,
            widths=0.3,
            patch_artist=True,
            boxprops=dict(facecolor="C0", alpha=0.5),
        )
        ax.boxplot(
            [groups[n]["p99"] for n in names],
            positions=pos + 0.18,
            widths=0.3,
            patch_artist=True,
            boxprops=dict(facecolor="C3", alpha=0.5),
        )
        ax.set_xticks(pos)
        ax.set_xticklabels(names, rotation=30, ha="right", fontsize=8)
        ax.set_yscale("log")
    ax.set_ylabel("controller call time [us] (blue: median, red: p99 per episode)")
    ax.set_title("controller latency per method")
    ax.grid(True, axis="y", which="both", alpha=0.3)
    return _save(fig, path)
