"""Figures of a sweep and of one episode (matplotlib, no pyplot state: safe in workers and CLIs).

* :func:`plot_error_vs_violations`: the headline figure, RMS tool error against the share of
  steps over a limit, one colour per method, one panel per plant and sea;
* :func:`plot_latency`: distributions of the per-episode median and p99 solve times;
* :func:`plot_episode` (from :mod:`redundancy.episode.plot`): one episode's time series
  (reference vs. actual, joints inside their limit bands, platform heave vs. tool heave).

Every figure follows the conventions of :mod:`redundancy.figures`: a fixed colour per method,
plain tick labels, legends outside the data, titles that name the paths, plant and sea.
"""

from __future__ import annotations

import math
import os
import textwrap
from collections import defaultdict
from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from ..episode.plot import plot_episode
from ..figures import method_colours, ordered_methods, plain_ticks, save_figure, sea_label

__all__ = [
    "ERROR_FLOOR_MM",
    "ZERO_STRIP",
    "plot_episode",
    "plot_error_vs_violations",
    "plot_latency",
]

ERROR_FLOOR_MM = 1e-3
"""Errors below this [mm] (1 um: exact tracking up to round-off) are drawn at it."""

ZERO_STRIP = 0.05
"""Half-width of the shaded strip around zero violations on the symlog axis [% of steps]."""

_LINTHRESH = 0.1  # [%] linear part of the symlog violation axis: zero is a point on it
_SHAPES = {"nominal": "o", "stretched": "^"}
_LEGEND_WIDTH = 2.4  # [in] beside the panels of the headline figure


def _horizontal_boxes() -> dict[str, Any]:
    """``boxplot`` keywords for horizontal boxes (``orientation`` from matplotlib 3.10 on)."""
    import matplotlib

    major, minor = (int(part) for part in matplotlib.__version__.split(".")[:2])
    return {"orientation": "horizontal"} if (major, minor) >= (3, 10) else {"vert": False}


_HORIZONTAL = _horizontal_boxes()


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


def _ok(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    return [r for r in rows if not r.get("error")]


def _wrap(text: str, width_in: float, fontsize: float) -> str:
    """Wrap ``text`` to a figure ``width_in`` [in] wide at ``fontsize`` [pt]."""
    chars = max(20, int(width_in * 72.0 / (0.55 * fontsize)))
    return "\n".join(textwrap.wrap(text, chars))


def _grid_words(rows: Sequence[dict[str, Any]]) -> str:
    """``"paths circle, square (nominal, stretched); 12 episodes"`` for a title."""
    paths = ", ".join(sorted({str(r.get("trajectory", "?")) for r in rows})) or "none"
    sizes = [s for s in _SHAPES if any(str(r.get("size", "nominal")) == s for r in rows)]
    seeds = len({r.get("seed") for r in rows})
    seed_words = f", {seeds} seeds" if seeds > 1 else ""
    return f"paths {paths} ({', '.join(sizes) or 'nominal'}){seed_words}; {len(rows)} episodes"


def plot_error_vs_violations(
    rows: Sequence[dict[str, Any]], path: str | os.PathLike[str] | None = None
) -> Figure:
    """RMS tool error [mm] against time over limits [%], per method (the headline figure).

    One panel per plant (columns) and sea state (rows), one colour per method; small markers
    are episodes, large ones the method's mean (geometric for the error) per path size
    (circle: nominal, triangle: stretched), joined by a line, so the move from nominal to
    stretched paths shows where each method pays: in error (up) or in violations (right).
    Errors below 1 um are drawn at 1 um. The violation axis is symmetric-log, linear below
    0.1 %, so episodes with no violation sit on the shaded strip at zero. The legend is
    outside the panels, on the right.

    Args:
        rows: Rows of ``results.csv`` (dicts, as :func:`redundancy.bench.read_csv` gives).
        path: Also save the figure there (see :func:`redundancy.figures.save_figure`).
    """
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    ok = _ok(rows)
    plants = sorted({str(r["plant"]) for r in ok}) or ["kinematic"]
    seas = sorted({str(r["sea_state"]) for r in ok}) or ["still"]
    width = 5.2 * len(plants) + _LEGEND_WIDTH
    fig = Figure(figsize=(width, 4.2 * len(seas) + 0.8), layout="constrained")
    axes = fig.subplots(len(seas), len(plants), squeeze=False)
    labels = ordered_methods(_label(r) for r in ok)
    colours = method_colours(labels)
    x_max = 1.0
    y_range: dict[int, list[float]] = defaultdict(list)
    for i, sea in enumerate(seas):
        for j, plant in enumerate(plants):
            ax = axes[i, j]
            groups: dict[tuple[str, str], list[tuple[float, float]]] = defaultdict(list)
            for r in ok:
                if str(r["plant"]) != plant or str(r["sea_state"]) != sea:
                    continue
                n_steps = max(_float(r["duration"]) / _float(r["dt"]), 1.0)
                x = 100.0 * _float(r["violation_steps"]) / n_steps
                y = max(1e3 * _float(r["rms_error_m"]), ERROR_FLOOR_MM)
                if math.isfinite(x) and math.isfinite(y):
                    groups[(_label(r), str(r.get("size", "nominal")))].append((x, y))
                    x_max = max(x_max, x)
                    y_range[id(ax)].append(y)
            ax.axvspan(-ZERO_STRIP, ZERO_STRIP, color="#2ca02c", alpha=0.12, lw=0, zorder=0)
            for method in labels:
                means = []
                for size, marker in _SHAPES.items():
                    points = groups.get((method, size))
                    if not points:
                        continue
                    pts = np.asarray(points)
                    ax.scatter(
                        pts[:, 0], pts[:, 1], s=14, alpha=0.35, color=colours[method],
                        marker=marker, lw=0,
                    )
                    means.append(np.array([pts[:, 0].mean(), np.exp(np.log(pts[:, 1]).mean())]))
                    ax.scatter(
                        *means[-1], s=90, color=colours[method], marker=marker,
                        edgecolor="black", zorder=3,
                    )
                if len(means) == 2:
                    ax.plot(*np.asarray(means).T, color=colours[method], lw=1.2, alpha=0.8)
            ax.set_title(f"{plant} plant, {sea_label(sea)}", fontsize=10)
            ax.grid(True, which="major", alpha=0.3)
            if i == len(seas) - 1:
                ax.set_xlabel("time over a joint or stroke limit [% of steps]")
            if j == 0:
                ax.set_ylabel("RMS tool error after settling [mm]")
    from matplotlib.ticker import SymmetricalLogLocator

    for ax in axes.flat:
        ax.set_xscale("symlog", linthresh=_LINTHRESH, linscale=0.6)
        ys = y_range.get(id(ax)) or [ERROR_FLOOR_MM]
        ax.set_ylim(min(ys) / 2.0, max(max(ys) * 2.0, 4.0 * min(ys)))
        ax.set_yscale("log")
        ax.set_xlim(-0.6 * _LINTHRESH, max(1.0, 1.6 * x_max))
        ax.xaxis.set_major_locator(SymmetricalLogLocator(linthresh=_LINTHRESH, base=10))
        plain_ticks(ax)
    handles: list[Any] = [
        Line2D([], [], color=colours[m], marker="s", ms=8, ls="", label=m) for m in labels
    ]
    handles += [
        Line2D(
            [], [], color="white", markeredgecolor="black", marker=mk, ms=9, ls="",
            label=f"{size} path: mean",
        )
        for size, mk in _SHAPES.items()
    ]
    handles.append(Line2D([], [], color="black", marker="o", ms=4, alpha=0.35, ls="",
                          label="one episode"))
    handles.append(Patch(color="#2ca02c", alpha=0.12, label="no violation (x = 0)"))
    handles.append(Line2D([], [], ls="", label=f"errors < {ERROR_FLOOR_MM:g} mm drawn at it"))
    fig.legend(handles=handles, loc="outside right upper", fontsize=8, frameon=False)
    panels = width - _LEGEND_WIDTH  # the title spans the panels, not the legend beside them
    fig.suptitle(
        _wrap(f"Tracking error against limit violations: {_grid_words(ok)}", panels, 11),
        x=0.5 * panels / width,
        fontsize=11,
    )
    return _save(fig, path)


def plot_latency(
    rows: Sequence[dict[str, Any]], path: str | os.PathLike[str] | None = None
) -> Figure:
    """Box plots of the per-episode median and p99 controller call times [us] per method.

    One panel per plant; one row per method in its colour, the median boxes filled, the p99
    boxes hatched.

    Args:
        rows: Rows of ``results.csv``.
        path: Also save the figure there.
    """
    from matplotlib.patches import Patch

    ok = [r for r in _ok(rows) if math.isfinite(_float(r.get("solve_us_median")))]
    plants = sorted({str(r["plant"]) for r in ok}) or ["kinematic"]
    labels = ordered_methods(_label(r) for r in ok)
    colours = method_colours(labels)
    width = 4.6 * len(plants) + 2.2
    fig = Figure(figsize=(width, 0.45 * max(len(labels), 3) + 1.8), layout="constrained")
    axes = fig.subplots(1, len(plants), squeeze=False, sharey=True)[0]
    for ax, plant in zip(axes, plants, strict=True):
        pos = np.arange(len(labels), dtype=float)
        for k, method in enumerate(labels):
            members = [r for r in ok if r["plant"] == plant and _label(r) == method]
            if not members:
                continue
            boxes = ((0.18, "solve_us_median", None), (-0.18, "solve_us_p99", "///"))
            for offset, key, hatch in boxes:
                values = [_float(r[key]) for r in members]
                box = ax.boxplot(
                    [values], positions=[pos[k] + offset], widths=0.3, patch_artist=True,
                    manage_ticks=False, **_HORIZONTAL,
                )
                for patch in box["boxes"]:
                    patch.set_facecolor(colours[method] if hatch is None else "white")
                    patch.set_edgecolor(colours[method])
                    patch.set_alpha(0.8)
                    if hatch:
                        patch.set_hatch(hatch)
                for part in ("whiskers", "caps", "medians"):
                    for line in box[part]:
                        line.set_color("black" if part == "medians" else colours[method])
        ax.set_yticks(pos)
        ax.set_yticklabels(labels)
        ax.set_ylim(-0.6, len(labels) - 0.4)
        ax.invert_yaxis()
        ax.set_xscale("log")
        plain_ticks(ax, "x")
        ax.set_xlabel("controller call time [us]")
        ax.set_title(f"{plant} plant", fontsize=10)
        ax.grid(True, axis="x", which="major", alpha=0.3)
    handles = [
        Patch(facecolor="#555555", edgecolor="black", label="median call of an episode"),
        Patch(facecolor="white", edgecolor="black", hatch="///", label="p99 call of an episode"),
    ]
    fig.legend(handles=handles, loc="outside lower center", ncols=2, fontsize=8, frameon=False)
    seas = ", ".join(sea_label(s) for s in sorted({str(r["sea_state"]) for r in ok}))
    fig.suptitle(
        _wrap(f"Controller latency per method: {_grid_words(ok)}; {seas or 'no episode'}",
              width, 11),
        fontsize=11,
    )
    return _save(fig, path)
