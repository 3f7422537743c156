r"""The sensing study: residual heave and tool error against the sensing source.

:func:`plot_sensing_study` draws, from the rows of ``results.csv``, one column of panels per
(plant, moving sea state) and two rows: the residual heave (RMS vertical tool error / RMS
platform heave [%]) and the RMS tool error [mm], each against the sensing source on the x axis
(IMU grades from the noisiest, then the earlier IMU chain, the platform's leg encoders and the
oracle). One colour per controller: the reactive QP methods (``qp-*``) and the MPC variants
(another method is drawn only when the rows hold neither); small markers are episodes, the line
joins the geometric means over episodes (seeds, paths, sizes); both y axes are logarithmic
(values of zero are left out).

On the residual-heave panels each IMU source carries a horizontal segment at its **causal
bound** (:func:`causal_heave_bound`): the smallest RMS heave error, relative to the heave RMS,
of any real-time estimator fed that accelerometer, for the heave spectrum the episodes simulate
(:func:`redundancy.estimation.bounds.causal_bound`). A controller that compensates the
estimated heave perfectly keeps that error in the tool's vertical motion, so with IMU sensing
the residual heave cannot go below the bound by more than what the arm's own lag happens to
cancel. The platform encoders and the oracle have no such floor (about 0.2 % and 0): there the
residual heave is the controller's.

``redundancy bench`` writes the figure to ``plots/sensing.png`` when its grid has more than one
sensing value.
"""

from __future__ import annotations

import functools
import math
import os
from collections import defaultdict
from collections.abc import Sequence
from typing import Any

from matplotlib.figure import Figure

from ..episode import parse_sensing, sensing_names
from ..figures import save_figure

__all__ = ["causal_heave_bound", "plot_sensing_study", "sensing_order", "study_labels"]

BOUND_STYLE: dict[str, Any] = {"color": "black", "linestyle": "--", "linewidth": 1.2}
"""How a causal bound is drawn."""


def _float(value: Any) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        return float("nan")


def _label(row: dict[str, Any]) -> str:
    return str(row["method"]) if row["controller"] == "reactive" else str(row["controller"])


def sensing_order(names: Sequence[str]) -> list[str]:
    """The sensing names present in ``names``, in the order of the x axis.

    That of :func:`redundancy.episode.sensing_names`: the IMU grades (thesis test, legacy,
    modern, tactical), the earlier IMU chain, the platform encoders, the oracle.
    """
    present = set(names)
    return [n for n in sensing_names() if n in present]


def study_labels(rows: Sequence[dict[str, Any]]) -> list[str]:
    """The controllers of the study: reactive QP methods and MPC variants, sorted.

    Falls back to every controller of the rows when they hold none of those.
    """
    labels = {_label(r) for r in rows}
    chosen = {m for m in labels if m.startswith(("qp-", "mpc"))}
    return sorted(chosen or labels)


@functools.lru_cache(maxsize=32)
def causal_heave_bound(sea: str, sensing: str, dt: float = 0.01) -> float:
    """Causal bound of the heave estimate of an IMU sensing source [-] (``nan`` without one).

    The accelerometer's white error per sample (noise and rounding,
    :attr:`~redundancy.motion.ImuSpec.accel_sigma`) and bias drift
    (:attr:`~redundancy.motion.ImuSpec.accel_bias_drift`) of the source's IMU read at ``1 / dt``,
    on the heave spectrum of the motion record the episodes of ``sea`` take their motion from
    (:meth:`redundancy.motion.PlatformMotion.heave_spectrum`, workspace scale included; seed 0,
    the spectrum does not depend on the seed otherwise).

    Args:
        sea: Sea-state name (a JONSWAP state; any other gives ``nan``).
        sensing: A sensing name; ``imu:<grade>`` and ``imu-baseline`` have an IMU, the others
            give ``nan``.
        dt: IMU sample period, the control period [s].

    Returns:
        Heave error RMS / heave RMS [-].

    Raises:
        UnknownChoiceError: Unknown sea state or sensing name.
    """
    from ..episode.base_motion import motion_record
    from ..estimation.bounds import causal_bound
    from ..motion import Imu, sea_state

    name = parse_sensing(sensing)
    if name.kind not in ("imu", "imu-baseline") or sea_state(sea).kind != "jonswap":
        return float("nan")
    rate = 1.0 / float(dt)
    imu = Imu.grade(name.grade, rate=rate) if name.kind == "imu" else Imu.adis16350(rate=rate)
    spec = imu.spec
    record = motion_record(sea, 0)
    return causal_bound(
        record.heave_spectrum, spec.accel_sigma, float(dt), bias_drift=spec.accel_bias_drift
    )


def _panels(rows: Sequence[dict[str, Any]]) -> list[tuple[str, str]]:
    pairs = {(str(r["plant"]), str(r["sea_state"])) for r in rows if r["sea_state"] != "still"}
    return sorted(pairs) or [("kinematic", "moderate")]


def plot_sensing_study(
    rows: Sequence[dict[str, Any]], path: str | os.PathLike[str] | None = None
) -> Figure:
    """Residual heave [%] and RMS tool error [mm] against the sensing source (module notes).

    Args:
        rows: Rows of ``results.csv`` (dicts; values may be strings). Rows of the still sea
            and failed episodes are left out.
        path: File to save the figure to (format from the extension), or ``None``.

    Returns:
        The figure.
    """
    from matplotlib import colormaps

    moving = [r for r in rows if r.get("sea_state") != "still" and not r.get("error")]
    labels = study_labels(moving)
    kept = [r for r in moving if _label(r) in labels]
    order = sensing_order([str(r.get("sensing", "")) for r in kept])
    x_of = {name: i for i, name in enumerate(order)}
    panels = _panels(kept)
    fig = Figure(
        figsize=(max(5.0, 1.0 + 1.1 * len(order)) * len(panels), 8.0), layout="constrained"
    )
    axes = fig.subplots(2, len(panels), squeeze=False, sharex="col")
    cmap = colormaps["tab10" if len(labels) <= 10 else "tab20"]
    colours = {m: cmap(i % cmap.N) for i, m in enumerate(labels)}
    metrics = (("residual_heave_ratio", 100.0, "residual heave [%]"),
               ("rms_error_m", 1e3, "RMS tool error [mm]"))
    for j, (plant, sea) in enumerate(panels):
        here = [r for r in kept if str(r["plant"]) == plant and str(r["sea_state"]) == sea]
        for i, (column, scale, title) in enumerate(metrics):
            ax = axes[i, j]
            for label in labels:
                values: dict[str, list[float]] = defaultdict(list)
                for r in here:
                    v = scale * _float(r.get(column))
                    if _label(r) == label and math.isfinite(v) and v > 0.0:
                        values[str(r["sensing"])].append(v)
                xs = [x_of[s] for s in order if values[s]]
                if not xs:
                    continue
                for s in order:
                    ax.scatter([x_of[s]] * len(values[s]), values[s], s=10, alpha=0.35,
                               color=colours[label])
                means = [math.exp(sum(map(math.log, values[s])) / len(values[s]))
                         for s in order if values[s]]
                ax.plot(xs, means, marker="o", color=colours[label], label=label)
            if column == "residual_heave_ratio":
                _draw_bounds(ax, sea, order, here)
            ax.set_yscale("log")
            ax.set_ylabel(title)
            ax.grid(True, which="both", alpha=0.3)
        bottom = axes[1, j]
        bottom.set_xticks(range(len(order)), order, rotation=30, ha="right")
        bottom.set_xlim(-0.6, max(len(order) - 0.4, 0.6))
        bottom.set_xlabel("sensing")
        axes[0, j].set_title(f"{plant} plant, {sea} sea")
        axes[0, j].legend(fontsize=8, loc="best")
    fig.suptitle("Sensing study: what the controller knows of the base motion")
    if path is not None:
        save_figure(fig, path)
    return fig


def _draw_bounds(ax: Any, sea: str, order: Sequence[str], rows: Sequence[dict[str, Any]]) -> None:
    """The causal bound [%] of each IMU source of ``order``, as a segment over its column."""
    dts = {_float(r.get("dt")) for r in rows}
    dt = next(iter(dts)) if len(dts) == 1 and all(map(math.isfinite, dts)) else 0.01
    labelled = False
    for x, name in enumerate(order):
        bound = causal_heave_bound(sea, name, dt)
        if not math.isfinite(bound) or bound <= 0.0:
            continue
        ax.hlines(100.0 * bound, x - 0.35, x + 0.35, label=None if labelled else "causal bound",
                  **BOUND_STYLE)
        labelled = True
