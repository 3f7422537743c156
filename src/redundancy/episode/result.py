"""The time series and metrics of one episode: :class:`EpisodeResult`."""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from .scenario import Scenario

if TYPE_CHECKING:  # matplotlib is imported only when a figure is drawn
    from matplotlib.figure import Figure

__all__ = ["EpisodeResult"]


@dataclass
class EpisodeResult:
    """Time series and metrics of one episode (arrays have one row per control step).

    Attributes:
        scenario: The scenario that was run.
        time: Control instants ``t_k`` [s], ``(N,)``.
        reference_world: World-frame reference ``p*_world(t_k)`` [m], ``(N, 3)``.
        tool_world: True world-frame tool point [m], ``(N, 3)``.
        error_plane: In-plane tool error ``f(q) - p*`` in the arm frame [m], ``(N, 2)``.
        q: True joint positions at ``t_k``, ``(N, 3)``.
        q_command: Commanded positions for ``t_k + dt``, ``(N, 3)``.
        qdot_command: Commanded joint velocities, ``(N, 3)``.
        heave: True platform heave [m], ``(N,)``.
        heave_estimate: Heave the controller was given [m], ``(N,)``.
        solve_time: Controller call times [s], ``(N,)``.
        status: Controller status names, ``(N,)`` (strings).
        valve_command: Valve commands in [-1, 1], ``(N, 3)`` (hydraulic plant only).
        joint_lower, joint_upper: Joint limits used for violations.
        stroke_lower, stroke_upper: Joint-space stroke limits (for plots).
        metrics: The metrics, under :data:`redundancy.episode.METRIC_NAMES`.
        wall_time: Wall time of the closed loop [s].
        platform_pose: True platform pose ``(N, 6)`` [m, rad], or ``None``.
        platform_pose_estimate: The pose the controller was given ``(N, 6)``, or ``None``.
        saturation: Fraction of each control period's plant steps with each valve amplifier
            saturated ``(N, 3)`` (hydraulic plant only).
        pump_peak: Largest supply flow within each control period ``(N,)`` [m^3/s]
            (hydraulic plant only).
        end_stop_force: End-stop contact force at the end of each period ``(N, 3)`` [N]
            (hydraulic plant only).
        excursions: Every excursion of the true state past a joint limit or a stroke end
            (:class:`redundancy.episode.metrics.ExcursionEvent`), filled with the metrics.
        events: Under faults (or with the monitors on), what each fault did and every false
            alarm (:class:`redundancy.faults.FaultEvent`: onset, detected at, cleared at,
            degraded mode).
    """

    scenario: Scenario
    time: np.ndarray
    reference_world: np.ndarray
    tool_world: np.ndarray
    error_plane: np.ndarray
    q: np.ndarray
    q_command: np.ndarray
    qdot_command: np.ndarray
    heave: np.ndarray
    heave_estimate: np.ndarray
    solve_time: np.ndarray
    status: np.ndarray
    valve_command: np.ndarray | None
    joint_lower: np.ndarray
    joint_upper: np.ndarray
    stroke_lower: np.ndarray
    stroke_upper: np.ndarray
    metrics: dict[str, float] = field(default_factory=dict)
    wall_time: float = 0.0
    platform_pose: np.ndarray | None = None
    platform_pose_estimate: np.ndarray | None = None
    saturation: np.ndarray | None = None
    pump_peak: np.ndarray | None = None
    end_stop_force: np.ndarray | None = None
    excursions: list = field(default_factory=list)
    events: list = field(default_factory=list)

    def row(self) -> dict[str, Any]:
        """Scenario fields followed by the metrics: one row of ``results.csv``."""
        return {**self.scenario.as_dict(), **self.metrics}

    def metrics_json(self) -> str:
        """The scenario and metrics as one line of JSON (``nan`` written as ``null``).

        After the metrics, ``"excursions"`` lists every excursion of the true state past a
        joint limit or stroke end: limit, start [s], duration [s], depth [rad or m] and, for
        a stroke end, the largest end-stop force [N]; under faults, ``"events"`` lists
        :attr:`events`.
        """
        clean = {
            k: (None if isinstance(v, float) and not math.isfinite(v) else v)
            for k, v in self.row().items()
        }
        clean["excursions"] = [event.as_dict() for event in self.excursions]
        if self.events:
            clean["events"] = [event.as_dict() for event in self.events]
        return json.dumps(clean, sort_keys=False)

    def plot(self, path: str | os.PathLike[str] | None = None) -> Figure:
        """Plot the time series (see :func:`redundancy.episode.plot.plot_episode`)."""
        from .plot import plot_episode

        return plot_episode(self, path)
