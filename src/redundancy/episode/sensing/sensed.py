"""What a sensing source hands the controller: :class:`SensedBase`, and helpers to build one."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["SensedBase", "forecast_rates", "freeze", "held_forecast"]


@dataclass(frozen=True)
class SensedBase:
    """The base motion as the controller knows it, on the control grid (arrays read-only).

    Attributes:
        source: The sensing name (e.g. ``"imu:legacy"``).
        pose: Estimated platform pose at the control instants ``(N, 6)`` [m, rad].
        rate: Estimated pose rate ``(N, 6)`` [m/s, rad/s] (Euler-angle rates).
        forecast: Poses the source expects at ``t_k + dt .. t_k + H dt``, made at each control
            instant ``t_k`` from what it knew then, ``(N, H, 6)`` [m, rad]; ``H = 0`` when no
            forecast was asked for. Axes a source does not forecast are held at ``pose``.
        forecast_rate: Their rates ``(N, H, 6)`` [m/s, rad/s].
        imu_report: Under IMU faults, the IMU monitor's per-sample verdicts
            (:class:`redundancy.faults.imu.ImuReport`); ``None`` without.
    """

    source: str
    pose: np.ndarray
    rate: np.ndarray
    forecast: np.ndarray
    forecast_rate: np.ndarray
    imu_report: Any = None

    @property
    def horizon(self) -> int:
        """Forecast steps per control instant."""
        return int(self.forecast.shape[1])


def freeze(
    source: str,
    pose: np.ndarray,
    rate: np.ndarray,
    forecast: np.ndarray,
    forecast_rate: np.ndarray,
) -> SensedBase:
    """A :class:`SensedBase` of contiguous, read-only copies of the arrays."""
    arrays = [np.array(a, dtype=float, order="C") for a in (pose, rate, forecast, forecast_rate)]
    for array in arrays:
        array.flags.writeable = False
    return SensedBase(source, *arrays)


def held_forecast(pose: np.ndarray, horizon: int) -> tuple[np.ndarray, np.ndarray]:
    """The pose held over ``horizon`` steps, at rest: ``(N, H, 6)`` poses and zero rates."""
    poses = np.repeat(np.asarray(pose, dtype=float)[:, None, :], horizon, axis=1)
    return poses, np.zeros_like(poses)


def forecast_rates(pose: np.ndarray, forecast: np.ndarray, dt: float) -> np.ndarray:
    """Rates ``(N, H, 6)`` of forecast paths: the derivative along each path from ``pose``.

    Second-order differences along the horizon (:func:`numpy.gradient`) of the path that
    starts at the pose of its control instant.

    Args:
        pose: Poses at the control instants ``(N, 6)``.
        forecast: Forecast poses ``(N, H, 6)`` at ``t_k + dt .. t_k + H dt``.
        dt: Control period [s].
    """
    if forecast.shape[1] == 0:
        return np.zeros_like(forecast)
    path = np.concatenate([np.asarray(pose)[:, None, :], forecast], axis=1)
    return np.gradient(path, dt, axis=1)[:, 1:]
