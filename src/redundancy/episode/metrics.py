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
    "ExcursionEvent",
    "cylinder_extensions",
    "episode_metrics",
    "excursion_events",
    "excursions",
    "plant_report",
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
    "joint_excursion_time_s",
    "joint_excursion_depth",
    "stroke_excursion_time_s",
    "stroke_excursion_depth_m",
    "end_stop_force_max_n",
    "valve_saturation_time_s",
    "pump_overload_time_s",
    "pump_peak_ratio",
)
"""Metric names of an episode, in the column order of ``results.csv``.

The plant report (the last eight): time [s] with a true joint past its limit and the deepest
excursion as a fraction of that joint's range; time with a piston past a stroke end and the
deepest penetration [m]; the largest end-stop force [N] (control instants); time with any valve
amplifier saturated (plant steps); time in control periods whose supply flow exceeded the
pump's capacity at some plant step; the largest supply flow over the capacity (plant steps;
on the kinematic plant the commanded demand).
"""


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
    result.excursions = excursion_events(result, arm, cylinders)
    report = plant_report(result, arm, cylinders, pump_flow)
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
        **report,
    }


@dataclass(frozen=True)
class ExcursionEvent:
    """One contiguous run of control instants with a true position past a limit.

    Attributes:
        limit: ``"theta2 upper"``, ``"stroke of cylinder 3 lower"``, ...
        start_s: Time of the first instant past the limit [s].
        duration_s: Length of the run [s] (instants times the control period).
        depth: Largest excess past the limit [rad or m].
        unit: ``"rad"`` or ``"m"``.
        end_stop_force_n: Largest end-stop force during the run [N] (stroke ends on the
            hydraulic plant; 0 otherwise).
    """

    limit: str
    start_s: float
    duration_s: float
    depth: float
    unit: str
    end_stop_force_n: float = 0.0

    def as_dict(self) -> dict[str, object]:
        """The fields as a plain dict (for JSON)."""
        return dict(self.__dict__)


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """``(start, stop)`` index pairs of the runs of True in a boolean series."""
    padded = np.concatenate([[False], mask, [False]]).astype(np.int8)
    edges = np.flatnonzero(np.diff(padded))
    return list(zip(edges[0::2].tolist(), edges[1::2].tolist(), strict=True))


def excursion_events(
    result: EpisodeResult, arm: PlanarArm, cylinders: CylinderSet
) -> list[ExcursionEvent]:
    """Every excursion of ``result.q`` past a joint limit or a stroke end, in time order.

    A sample is past a limit when its excess exceeds
    :data:`redundancy.metrics.VIOLATION_TOLERANCE`.
    """
    dt = result.scenario.dt
    time = result.time
    events: list[ExcursionEvent] = []
    lower, upper = np.asarray(arm.lower, dtype=float), np.asarray(arm.upper, dtype=float)
    ext = cylinder_extensions(cylinders, result.q)
    force = result.end_stop_force
    series = []
    for i, joint in enumerate(arm.joints):
        unit = "rad" if joint.kind == "revolute" else "m"
        series.append((f"{joint.name} lower", lower[i] - result.q[:, i], unit, None))
        series.append((f"{joint.name} upper", result.q[:, i] - upper[i], unit, None))
    for i, cyl in enumerate(cylinders.cylinders):
        f = None if force is None else force[:, i]
        series.append((f"stroke of {cyl.name} lower", -ext[:, i], "m", f))
        series.append((f"stroke of {cyl.name} upper", ext[:, i] - cylinders.stroke[i], "m", f))
    for name, excess, unit, f in series:
        for a, b in _runs(excess > _m.VIOLATION_TOLERANCE):
            events.append(
                ExcursionEvent(
                    name, float(time[a]), float((b - a) * dt), float(excess[a:b].max()), unit,
                    0.0 if f is None else float(f[a:b].max()),
                )
            )
    return sorted(events, key=lambda e: (e.start_s, e.limit))


def plant_report(
    result: EpisodeResult, arm: PlanarArm, cylinders: CylinderSet, pump_flow: np.ndarray
) -> dict[str, float]:
    """The plant-report metrics (the last eight of :data:`METRIC_NAMES`).

    Args:
        result: The episode's time series.
        arm: The arm (joint limits).
        cylinders: Its cylinders (strokes, pump capacity).
        pump_flow: Supply flow per control step ``(N,)`` [m^3/s] (used where the plant did
            not report its per-period peak).
    """
    dt = result.scenario.dt
    lower, upper = np.asarray(arm.lower, dtype=float), np.asarray(arm.upper, dtype=float)
    joint_excess = np.maximum(np.maximum(lower - result.q, result.q - upper), 0.0)
    joint_over = (joint_excess > _m.VIOLATION_TOLERANCE).any(axis=1)
    ext = cylinder_extensions(cylinders, result.q)
    stroke_excess = np.maximum(np.maximum(-ext, ext - cylinders.stroke), 0.0)
    stroke_over = (stroke_excess > _m.VIOLATION_TOLERANCE).any(axis=1)
    capacity = float(cylinders.supply.pump_flow)
    peak = np.abs(pump_flow) if result.pump_peak is None else np.abs(result.pump_peak)
    nan = float("nan")
    return {
        "joint_excursion_time_s": float(np.count_nonzero(joint_over) * dt),
        "joint_excursion_depth": float(np.max(joint_excess / (upper - lower))),
        "stroke_excursion_time_s": float(np.count_nonzero(stroke_over) * dt),
        "stroke_excursion_depth_m": float(np.max(stroke_excess)),
        "end_stop_force_max_n": (
            nan if result.end_stop_force is None else float(np.max(result.end_stop_force))
        ),
        "valve_saturation_time_s": (
            nan if result.saturation is None
            else float(np.sum(np.max(result.saturation, axis=1)) * dt)
        ),
        "pump_overload_time_s": float(np.count_nonzero(peak > capacity * (1.0 + 1e-9)) * dt),
        "pump_peak_ratio": float(np.max(peak) / capacity),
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
