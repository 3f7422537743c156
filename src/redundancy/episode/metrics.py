"""The metrics of an episode from its time series (definitions in :mod:`redundancy.metrics`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import metrics as _m
from ..actuators import CylinderSet
from ..arm import PlanarArm
from .result import EpisodeResult

__all__ = [
    "METRIC_NAMES",
    "Excursion",
    "cylinder_extensions",
    "episode_metrics",
    "excursions",
    "pump_demand",
]

METRIC_NAMES: tuple[str, ...] = (
    "rms_error_m",
    "max_error_m",
    "out_of_plane_rms_m",
    "residual_heave_ratio",
    "violation_steps",
    "violation_max",
    "violation_time_s",
    "joint_violation_steps",
    "stroke_violation_steps",
    "cmd_violation_steps",
    "cmd_violation_max",
    "saturation_fraction",
    "peak_pump_flow_ratio",
    "relaxed_steps",
    "failed_steps",
    "solve_us_median",
    "solve_us_p99",
    "realtime_factor",
    "heave_error_rms_m",
    "surge_error_rms_m",
    "pitch_error_rms_rad",
)
"""Metric names of an episode, in the column order of ``results.csv``."""


def cylinder_extensions(cylinders: CylinderSet, q: np.ndarray) -> np.ndarray:
    """Piston positions in their strokes ``(N, 3)`` [m] at joint positions ``q`` ``(N, 3)``."""
    out = np.empty_like(q)
    for i, cyl in enumerate(cylinders.cylinders):
        out[:, i] = np.asarray(cyl.length(q[:, i])) - cyl.retracted_length
    return out


def pump_demand(cylinders: CylinderSet, q: np.ndarray, qdot: np.ndarray) -> np.ndarray:
    """Supply flow ``(N,)`` [m^3/s] that joint velocities ``qdot`` need at ``q`` (both ``(N, 3)``).

    Rod sides are tied to the supply: an extending cylinder takes ``(A1 - A2) xdot``, a
    retracting one ``-A2 xdot`` (sec. 3.3).
    """
    rates = np.empty_like(q)
    for i, cyl in enumerate(cylinders.cylinders):
        rates[:, i] = cyl.length_rate(q[:, i])
    v = rates * qdot
    a1, a2 = cylinders.piston_area, cylinders.annulus_area
    return np.where(v >= 0.0, (a1 - a2) * v, -a2 * v).sum(axis=1)


def _over(values: np.ndarray, lower: object, upper: object) -> np.ndarray:
    """Per sample: any component beyond ``[lower, upper]`` by more than the tolerance."""
    excess = np.maximum(np.asarray(lower) - values, values - np.asarray(upper))
    return (excess > _m.VIOLATION_TOLERANCE).any(axis=1)


def episode_metrics(
    result: EpisodeResult,
    arm: PlanarArm,
    cylinders: CylinderSet,
    *,
    pump_flow: np.ndarray,
    out_of_plane: np.ndarray,
) -> dict[str, float]:
    """The metrics of an episode's time series, under :data:`METRIC_NAMES`.

    Errors are taken after the settling time; limit violations over the whole episode (a
    transient over a limit is still over it), of the true positions and, separately, of the
    commands; solve times over every controller call; the estimation errors (heave, surge,
    pitch) of the pose the controller was given, after the settling time.

    Args:
        result: The episode's time series.
        arm: The arm (joint limits).
        cylinders: Its cylinders (strokes, supply).
        pump_flow: Supply flow per control step ``(N,)`` [m^3/s].
        out_of_plane: Out-of-plane tool error per control step ``(N,)`` [m].
    """
    sc = result.scenario
    dt = sc.dt
    settled = _m.settled_mask(result.time, sc.settle)
    rms_error, max_error = _m.error_statistics(result.error_plane[settled])
    vertical_error = (result.tool_world - result.reference_world)[settled, 2]
    heave_ratio = _m.residual_heave_ratio(vertical_error, result.heave[settled])
    joints = _m.limit_violations(result.q, arm.lower, arm.upper, dt)
    ext = cylinder_extensions(cylinders, result.q)
    strokes = _m.limit_violations(ext, 0.0, cylinders.stroke, dt)
    any_over = _over(result.q, arm.lower, arm.upper) | _over(ext, 0.0, cylinders.stroke)
    cmd_joints = _m.limit_violations(result.q_command, arm.lower, arm.upper, dt)
    cmd_ext = cylinder_extensions(cylinders, result.q_command)
    cmd_strokes = _m.limit_violations(cmd_ext, 0.0, cylinders.stroke, dt)
    cmd_over = _over(result.q_command, arm.lower, arm.upper) | _over(
        cmd_ext, 0.0, cylinders.stroke
    )
    median, p99 = _m.latency_statistics(result.solve_time)
    saturation = (
        _m.saturation_fraction(result.valve_command)
        if result.valve_command is not None
        else float("nan")
    )
    status = result.status
    estimation = _estimation_errors(result, settled)
    return {
        "rms_error_m": rms_error,
        "max_error_m": max_error,
        "out_of_plane_rms_m": float(np.sqrt(np.mean(out_of_plane[settled] ** 2))),
        "residual_heave_ratio": heave_ratio,
        "violation_steps": int(np.count_nonzero(any_over)),
        "violation_max": max(joints.max_excess, strokes.max_excess),
        "violation_time_s": float(np.count_nonzero(any_over) * dt),
        "joint_violation_steps": joints.steps,
        "stroke_violation_steps": strokes.steps,
        "cmd_violation_steps": int(np.count_nonzero(cmd_over)),
        "cmd_violation_max": max(cmd_joints.max_excess, cmd_strokes.max_excess),
        "saturation_fraction": saturation,
        "peak_pump_flow_ratio": float(np.max(np.abs(pump_flow)) / cylinders.supply.pump_flow),
        "relaxed_steps": int(np.count_nonzero(np.isin(status, ["TASK_RELAXED", "LIMITED"]))),
        "failed_steps": int(np.count_nonzero(status == "FAILED")),
        "solve_us_median": median,
        "solve_us_p99": p99,
        "realtime_factor": float(sc.duration / max(result.wall_time, 1e-9)),
        **estimation,
    }


def _estimation_errors(result: EpisodeResult, settled: np.ndarray) -> dict[str, float]:
    """RMS errors of the pose the controller was given, after settling (``nan`` if unknown).

    A source that does not estimate surge (the ``imu-baseline`` chain) holds it at neutral, so
    its error is the surge; the ``oracle`` source's errors are zero.
    """
    names = ("heave_error_rms_m", "surge_error_rms_m", "pitch_error_rms_rad")
    if result.platform_pose is None or result.platform_pose_estimate is None:
        return dict.fromkeys(names, float("nan"))
    error = (result.platform_pose_estimate - result.platform_pose)[settled]
    return {
        name: float(np.sqrt(np.mean(error[:, axis] ** 2)))
        for name, axis in zip(names, (2, 0, 4), strict=True)
    }


@dataclass(frozen=True)
class Excursion:
    """How far one limit was passed during an episode.

    Attributes:
        limit: What was limited, e.g. ``"theta2"`` or ``"stroke of cylinder 3"``.
        unit: ``"rad"`` or ``"m"``.
        excess: Largest excess past the limit [unit].
        fraction: ``excess`` over the limit's range [-].
        steps: Steps past the limit (by more than the tolerance).
    """

    limit: str
    unit: str
    excess: float
    fraction: float
    steps: int


def excursions(
    positions: np.ndarray, arm: PlanarArm, cylinders: CylinderSet, dt: float
) -> list[Excursion]:
    """The joint and stroke limits that ``positions`` ``(N, 3)`` passed, worst first.

    Args:
        positions: Joint positions (true or commanded) [rad, rad, m].
        arm: The arm (joint limits).
        cylinders: Its cylinders (strokes).
        dt: Control period [s].
    """
    lower, upper = np.asarray(arm.lower, dtype=float), np.asarray(arm.upper, dtype=float)
    joints = _m.limit_violations(positions, lower, upper, dt)
    strokes = _m.limit_violations(
        cylinder_extensions(cylinders, positions), 0.0, cylinders.stroke, dt
    )
    out = []
    for i, joint in enumerate(arm.joints):
        if joints.per_column_steps[i]:
            excess = float(joints.per_column_excess[i])
            unit = "rad" if joint.kind == "revolute" else "m"
            out.append(
                Excursion(
                    joint.name, unit, excess, excess / (upper[i] - lower[i]),
                    int(joints.per_column_steps[i]),
                )
            )
    for i, cyl in enumerate(cylinders.cylinders):
        if strokes.per_column_steps[i]:
            excess = float(strokes.per_column_excess[i])
            out.append(
                Excursion(
                    f"stroke of {cyl.name}", "m", excess, excess / float(cylinders.stroke[i]),
                    int(strokes.per_column_steps[i]),
                )
            )
    return sorted(out, key=lambda e: -e.fraction)
