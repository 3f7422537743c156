"""Summary table of a sweep: one line per (controller, method, plant), averaged over episodes."""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = ["SUMMARY_COLUMNS", "format_table", "summarise"]

SUMMARY_COLUMNS: tuple[str, ...] = (
    "controller",
    "method",
    "plant",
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
    """Aggregate rows of ``results.csv`` per (controller, method, plant).

    Errors and residual heave are means over the episodes (residual heave over the moving-base
    episodes only), ``violation_pct`` is the mean percentage of steps over a limit,
    ``violation_max`` the worst excess, solve times the median of the per-episode medians and
    the worst per-episode p99, ``failed`` the episodes that ended with an error.
    """
    groups: dict[tuple[str, str, str], list[dict[str, Any]]] = defaultdict(list)
    for row in rows:
        groups[(str(row["controller"]), str(row["method"]), str(row["plant"]))].append(row)
    table = []
    for (controller, method, plant), members in sorted(groups.items()):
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


def format_table(table: Sequence[dict[str, Any]], columns: Sequence[str] = SUMMARY_COLUMNS) -> str:
    """A fixed-width text table."""

    def fmt(value: Any) -> str:
        if isinstance(value, float):
            if not math.isfinite(value):
                return "-"
            return f"{value:.3g}" if abs(value) < 1000 else f"{value:.0f}"
        return str(value)

    cells = [[fmt(row.get(c)) for c in columns] for row in table]
    widths = [max([len(c)] + [len(r[i]) for r in cells]) for i, c in enumerate(columns)]
    lines = ["  ".join(c.rjust(w) for c, w in zip(columns, widths, strict=True))]
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(v.rjust(w) for v, w in zip(r, widths, strict=True)) for r in cells]
    return "\n".join(lines)
