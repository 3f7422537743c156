"""Summary table of a sweep: one line per (controller, method, plant, sensing), episode means.

The table's keys (:data:`SUMMARY_COLUMNS`, the header of ``summary.csv``) stay short for code;
the printed table heads each column with its unit and explains every column below it
(:data:`COLUMN_MEANINGS`), since "max error" averaged over episodes, or a violation measured
against a limit's range, is not what a reader assumes.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = [
    "COLUMN_MEANINGS",
    "LAG_FACTOR",
    "LAG_FLOOR_MM",
    "SUMMARY_COLUMNS",
    "format_lagging",
    "format_legend",
    "format_table",
    "lagging",
    "summarise",
]

LAG_FACTOR = 2.0
"""Ratio to the best reactive QP method's RMS error over which an episode lags (:func:`lagging`)."""
LAG_FLOOR_MM = 10.0
"""Excess [mm] allowed on top of :data:`LAG_FACTOR` times that error (:func:`lagging`)."""

SUMMARY_COLUMNS: tuple[str, ...] = (
    "controller",
    "method",
    "plant",
    "sensing",
    "episodes",
    "failed",
    "rms_error_mm",
    "max_error_mm",
    "residual_heave_pct",
    "violation_pct",
    "violation_max",
    "solve_us_median",
    "solve_us_p99",
    "realtime_factor",
)
"""Columns of the summary: errors in [mm], residual heave and time over limits in [%]."""

COLUMN_MEANINGS: dict[str, tuple[str, str]] = {
    "controller": ("controller", "reactive resolver or MPC variant"),
    "method": ("method", "resolution method (reactive) or the MPC variant"),
    "plant": ("plant", "kinematic (exact integration) or hydraulic"),
    "sensing": ("sensing", "what the controller knows of the base motion (IMU, platform, oracle)"),
    "episodes": ("episodes", "episodes in the group"),
    "failed": ("failed", "episodes that ended with an error (left out of the means)"),
    "rms_error_mm": ("rms err [mm]", "mean over episodes of the RMS tool error after settling"),
    "max_error_mm": (
        "max err [mm]",
        "mean of per-episode maxima of the tool error after settling",
    ),
    "residual_heave_pct": (
        "resid. heave [%]",
        "mean over moving-base episodes of RMS tool heave / RMS platform heave",
    ),
    "violation_pct": (
        "over limit [% steps]",
        "mean share of steps with the true position past a joint or stroke limit",
    ),
    "violation_max": (
        "worst excess [frac of range]",
        "largest excess past a limit, as a fraction of that limit's range (0.1 = 10 %)",
    ),
    "solve_us_median": ("call median [us]", "median of per-episode median controller call times"),
    "solve_us_p99": ("call p99 [us]", "largest per-episode 99th percentile of call times"),
    "realtime_factor": ("real-time x", "mean of simulated time / wall time of the loop"),
}
"""Printed header (with unit) and meaning of each summary column."""


def _float(value: Any) -> float:
    if value is None or value == "":
        return float("nan")
    try:
        return float(value)
    except (TypeError, ValueError):
        return float("nan")


def _nanmean(values: list[float]) -> float:
    finite = [v for v in values if math.isfinite(v)]
    return float(np.mean(finite)) if finite else float("nan")


def summarise(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Aggregate rows of ``results.csv`` per (controller, method, plant, sensing).

    Errors and residual heave are means over the episodes (residual heave over the moving-base
    episodes only), ``violation_pct`` is the mean percentage of steps over a limit,
    ``violation_max`` the worst excess, solve times the median of the per-episode medians and
    the worst per-episode p99, ``failed`` the episodes that ended with an error.
    """
    groups: dict[tuple[str, str, str, str], list[dict[str, Any]]] = defaultdict(list)
    for row in rows:
        key = (str(row["controller"]), str(row["method"]), str(row["plant"]))
        groups[(*key, str(row.get("sensing", "")))].append(row)
    table = []
    for (controller, method, plant, sensing), members in sorted(groups.items()):
        ok = [r for r in members if not r.get("error")]

        def col(name: str, rows_: list[dict[str, Any]] = ok) -> list[float]:
            return [_float(r.get(name)) for r in rows_]

        steps = [
            _float(r.get("violation_steps")) / max(_float(r["duration"]) / _float(r["dt"]), 1.0)
            for r in ok
        ]
        table.append(
            {
                "controller": controller,
                "method": method,
                "plant": plant,
                "sensing": sensing,
                "episodes": len(members),
                "failed": len(members) - len(ok),
                "rms_error_mm": 1e3 * _nanmean(col("rms_error_m")),
                "max_error_mm": 1e3 * _nanmean(col("max_error_m")),
                "residual_heave_pct": 100.0 * _nanmean(col("residual_heave_ratio")),
                "violation_pct": 100.0 * _nanmean(steps),
                "violation_max": max(
                    [v for v in col("violation_max") if math.isfinite(v)] or [0.0]
                ),
                "solve_us_median": float(np.nanmedian(col("solve_us_median"))) if ok else math.nan,
                "solve_us_p99": max(
                    [v for v in col("solve_us_p99") if math.isfinite(v)] or [math.nan]
                ),
                "realtime_factor": _nanmean(col("realtime_factor")),
            }
        )
    return table


def format_legend(columns: Sequence[str] = SUMMARY_COLUMNS) -> str:
    """One line per column: its printed header and what it means."""
    width = max(len(COLUMN_MEANINGS.get(c, (c, ""))[0]) for c in columns)
    return "\n".join(
        f"  {COLUMN_MEANINGS.get(c, (c, ''))[0]:<{width}}  {COLUMN_MEANINGS.get(c, (c, c))[1]}"
        for c in columns
    )


def format_table(
    table: Sequence[dict[str, Any]],
    columns: Sequence[str] = SUMMARY_COLUMNS,
    *,
    legend: bool = True,
) -> str:
    """A fixed-width text table, its columns headed with their units, and a legend below.

    Args:
        table: Rows of :func:`summarise`.
        columns: Columns to show.
        legend: Append :func:`format_legend`.
    """

    def fmt(value: Any) -> str:
        if isinstance(value, float):
            if not math.isfinite(value):
                return "-"
            return f"{value:.3g}" if abs(value) < 1000 else f"{value:.0f}"
        return str(value)

    heads = [COLUMN_MEANINGS.get(c, (c, ""))[0] for c in columns]
    cells = [[fmt(row.get(c)) for c in columns] for row in table]
    widths = [max([len(h)] + [len(r[i]) for r in cells]) for i, h in enumerate(heads)]
    lines = ["  ".join(h.rjust(w) for h, w in zip(heads, widths, strict=True))]
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(v.rjust(w) for v, w in zip(r, widths, strict=True)) for r in cells]
    if legend:
        lines += ["", "columns:", format_legend(columns)]
    return "\n".join(lines)


LIMIT_KEEPING_PREFIX = "qp-"
"""Reactive methods whose names start so keep the limits (the tracking check's reference)."""


def lagging(
    rows: Sequence[dict[str, Any]],
    factor: float = LAG_FACTOR,
    floor_mm: float = LAG_FLOOR_MM,
) -> list[dict[str, Any]]:
    """Episodes that track far worse than the best reactive method on their own scenario.

    A sanity check of a sweep: every controller should track a path about as well as the
    reactive QP methods do on the same scenario (plant, path, size, sea, seed, sensing and
    the rest of the scenario's columns but the method). The reference is the best of the
    reactive methods that keep the limits (``qp-*``; the classic ones, which do not, track a
    stretched path outside the workspace better than any limited controller can), or of all
    reactive methods when the sweep has none of those. An episode whose RMS error exceeds
    ``factor`` times the reference's plus ``floor_mm`` is reported; a controller
    planning with the wrong limits, or one that has stopped following its path, shows here
    long before it shows in the means.

    Args:
        rows: Rows of ``results.csv`` (failed episodes are left out).
        factor: Allowed ratio to the best reactive method's RMS error [-].
        floor_mm: Allowed excess on top of that [mm].

    Returns:
        One dict per lagging episode: its scenario columns, ``rms_error_mm``, and the best
        reactive ``best_method`` with its ``best_mm``, worst first.
    """
    from ..episode import SCENARIO_COLUMNS

    columns = [c for c in SCENARIO_COLUMNS if c not in ("method", "controller")]
    cells: dict[tuple[str, ...], list[dict[str, Any]]] = defaultdict(list)
    for row in rows:
        if row.get("error") or not math.isfinite(_float(row.get("rms_error_m"))):
            continue
        cells[tuple(str(row.get(c, "")) for c in columns)].append(row)
    out = []
    for members in cells.values():
        reactive = [r for r in members if str(r["controller"]) == "reactive"]
        keeping = [r for r in reactive if str(r["method"]).startswith(LIMIT_KEEPING_PREFIX)]
        reference = keeping or reactive
        if not reference:
            continue
        best = min(reference, key=lambda r: _float(r["rms_error_m"]))
        best_mm = 1e3 * _float(best["rms_error_m"])
        for row in members:
            mm = 1e3 * _float(row["rms_error_m"])
            if mm > factor * best_mm + floor_mm:
                out.append(
                    {
                        **{c: row[c] for c in columns if c in row},
                        "controller": row["controller"],
                        "method": row["method"],
                        "rms_error_mm": mm,
                        "best_method": best["method"],
                        "best_mm": best_mm,
                    }
                )
    return sorted(out, key=lambda r: -r["rms_error_mm"] / max(r["best_mm"], 1e-9))


def format_lagging(
    lags: Sequence[dict[str, Any]],
    limit: int = 10,
    factor: float = LAG_FACTOR,
    floor_mm: float = LAG_FLOOR_MM,
) -> str:
    """The tracking check's lines: a verdict, then up to ``limit`` lagging episodes."""
    rule = f"{factor:g}x the best reactive QP method's RMS error + {floor_mm:g} mm on its scenario"
    if not lags:
        return f"tracking check: no episode over {rule}"
    lines = [f"tracking check: {len(lags)} episodes over {rule}:"]
    for lag in lags[:limit]:
        lines.append(
            f"  {lag['controller']}/{lag['method']} {lag.get('plant', '')} "
            f"{lag.get('trajectory', '')} {lag.get('size', '')} {lag.get('sea_state', '')} "
            f"seed {lag.get('seed', '')}: {lag['rms_error_mm']:.1f} mm vs "
            f"{lag['best_method']} {lag['best_mm']:.1f} mm"
        )
    if len(lags) > limit:
        lines.append(f"  ... and {len(lags) - limit} more")
    return "\n".join(lines)
