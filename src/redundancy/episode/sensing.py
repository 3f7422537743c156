"""What the controller is told about the base motion: estimated pose, rates and forecasts.

A sensing source turns the true motion of an episode (:class:`~.base_motion.BaseTruth`) into a
:class:`SensedBase`: the pose and pose rate the controller uses on the control grid, and, for
the predictor MPC, forecasts of heave, roll and pitch over its horizon. Sources are looked up by
name in :data:`SENSING_SOURCES`; today there is one, ``"imu"``:

* an ADIS16350-like IMU (:meth:`redundancy.motion.Imu.adis16350`, seeded from the scenario's
  seed) rides on the platform from motion time 0;
* the complementary filter estimates roll and pitch; the vertical acceleration (eq. 4.1) from
  the specific force and that attitude drives the heave Kalman filter
  (:class:`~redundancy.estimation.HeaveEstimator`), which also gives the heave rate and the
  model forecast of the heave; on-line AR predictors
  (:class:`~redundancy.estimation.HeavePredictor`) forecast roll and pitch;
* surge, sway and yaw are not estimated (the horizontal acceleration carries g times the
  attitude error, about 0.09 m/s^2 RMS against 0.39 m/s^2 of surge acceleration in the moderate
  sea, which double integration turns into an error larger than the surge itself) and stay at
  neutral, so the surge the platform makes stays in the tool error of every controller alike;
* roll and pitch rates are causal backward differences of the estimates;
* in the ``still`` sea the estimate is exactly the neutral pose.

The estimators are the slow part of an episode and do not depend on the controller, the plant
or the path, so a source's result is cached per (sea, seed, period, length, warm-up, horizon).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .._validation import check_choice
from ..estimation import (
    ComplementaryFilter,
    HeaveEstimator,
    HeavePredictor,
    vertical_acceleration,
)
from ..motion import GRAVITY, Imu, SeaState
from .base_motion import BaseTruth, true_base_motion
from .scenario import Scenario

__all__ = ["DEFAULT_SENSING", "SENSING_SOURCES", "SensedBase", "sense_base"]

IMU_SEED_OFFSET = 7919
"""The IMU's noise seed is the scenario's seed plus this (the waves use the seed itself)."""


@dataclass(frozen=True)
class SensedBase:
    """The base motion as the controller knows it, on the control grid (arrays read-only).

    Attributes:
        source: Name of the sensing source.
        pose: Estimated platform pose ``(N, 6)`` [m, rad].
        rate: Estimated pose rate ``(N, 6)`` [m/s, rad/s].
        forecast: Forecasts of (heave above neutral [m], roll [rad], pitch [rad]) over
            ``t + dt .. t + H dt`` made at each control instant, ``(N, H, 3)``; ``H = 0``
            when no forecast was asked for.
        warmup_heave: Heave estimates during the warm-up, before episode time 0, ``(W,)`` [m].
    """

    source: str
    pose: np.ndarray
    rate: np.ndarray
    forecast: np.ndarray
    warmup_heave: np.ndarray


SensingSource = Callable[[BaseTruth, Scenario, int], SensedBase]
"""``source(truth, scenario, horizon) -> SensedBase``: a source reads what it needs from the
scenario (the seed and warm-up today; a sensor grade when the scenario gets one)."""


def _imu_sensing(truth: BaseTruth, scenario: Scenario, horizon: int) -> SensedBase:
    """The IMU and estimator chain of the module docstring."""
    n = truth.pose.shape[0]
    return _cached_imu(
        truth.state.name, scenario.seed, truth.dt, n, float(scenario.warmup), int(horizon)
    )


@functools.lru_cache(maxsize=16)
def _cached_imu(sea: str, seed: int, dt: float, n: int, warmup: float, horizon: int) -> SensedBase:
    truth = true_base_motion(sea, seed, dt, n, warmup)
    if truth.motion_source is None:
        zero = np.zeros((n, 6))
        return _frozen("imu", truth.pose.copy(), zero, np.zeros((n, horizon, 3)), np.zeros(0))
    n_warm = int(round(warmup / dt))
    total = n_warm + n
    imu = Imu.adis16350(rate=1.0 / dt, seed=seed + IMU_SEED_OFFSET)
    data = imu.measure(truth.motion_source, np.arange(total) * dt)
    attitude = np.asarray(ComplementaryFilter(dt).run(data.gyro, data.accel), dtype=float)
    acc_vertical = vertical_acceleration(data.accel, attitude, gravity=GRAVITY).tolist()
    heave_filter = _wave_estimator(truth.state, dt)
    heave = np.empty(total)
    heave_rate = np.empty(total)
    forecast = np.zeros((n, horizon, 3))
    tilt_predictors = [HeavePredictor(dt, horizon) for _ in range(2)] if horizon else []
    for i, az in enumerate(acc_vertical):
        heave[i] = heave_filter.update(az)
        heave_rate[i] = heave_filter.velocity
        if horizon:
            for predictor, angle in zip(tilt_predictors, attitude[i].tolist(), strict=True):
                predictor.update(angle)
            if i >= n_warm:
                forecast[i - n_warm, :, 0] = heave_filter.forecast(horizon)
                for axis, predictor in enumerate(tilt_predictors, start=1):
                    forecast[i - n_warm, :, axis] = predictor.predict()
    pose = np.tile(truth.neutral, (total, 1))
    pose[:, 2] += heave
    pose[:, 3:5] = attitude
    rate = np.zeros_like(pose)
    rate[1:] = np.diff(pose, axis=0) / dt
    rate[:, 2] = heave_rate
    return _frozen("imu", pose[n_warm:], rate[n_warm:], forecast, heave[:n_warm])


def _wave_estimator(state: SeaState, dt: float) -> HeaveEstimator:
    """The wave-motion estimator for the platform's heave.

    Irregular seas: the adaptive JONSWAP-shaped Kalman filter, which needs no knowledge of the
    sea state. A regular sea is outside that model's family; there the narrow oscillator model
    is tuned to the wave's frequency, as a regular-wave test rig knows it (thesis sec. 4.2).
    """
    if state.kind == "regular":
        return HeaveEstimator(
            dt, model="oscillator", damping=0.003, frequency=state.frequency, adapt=False
        )
    return HeaveEstimator(dt)


def _frozen(
    source: str, pose: np.ndarray, rate: np.ndarray, forecast: np.ndarray, warmup: np.ndarray
) -> SensedBase:
    arrays = [np.ascontiguousarray(a) for a in (pose, rate, forecast, warmup)]
    for array in arrays:
        array.flags.writeable = False
    return SensedBase(source, *arrays)


SENSING_SOURCES: dict[str, SensingSource] = {"imu": _imu_sensing}
"""Sensing sources by name."""

DEFAULT_SENSING = "imu"
"""The source episodes use."""


def sense_base(
    truth: BaseTruth,
    scenario: Scenario,
    *,
    horizon: int = 0,
    source: str = DEFAULT_SENSING,
) -> SensedBase:
    """The base motion as ``source`` reports it to the controller.

    Args:
        truth: The episode's true base motion.
        scenario: The episode's scenario (seed, warm-up).
        horizon: Forecast steps wanted per control instant (0: none).
        source: A name from :data:`SENSING_SOURCES`.

    Raises:
        UnknownChoiceError: Unknown source (the valid ones are listed).
    """
    check_choice("sensing", source, SENSING_SOURCES)
    return SENSING_SOURCES[source](truth, scenario, int(horizon))
