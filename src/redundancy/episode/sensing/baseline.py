"""The ``imu-baseline`` sensing source: the earlier IMU chain, kept as a baseline.

The chain episodes used before the motion reference unit (same numbers):

* an ADIS16350-like IMU (:meth:`redundancy.motion.Imu.adis16350`: accelerometer noise
  0.05 m/s^2, gyro 0.2 deg/s per 100 Hz sample; the ``imu`` column reads ``adis16350``),
  seeded from the scenario's seed plus :data:`~.mru.IMU_SEED_OFFSET`, rides on the platform
  from motion time 0;
* the complementary filter estimates roll and pitch; the vertical acceleration (eq. 4.1) from
  the specific force and that attitude drives the heave Kalman filter
  (:class:`~redundancy.estimation.HeaveEstimator`), which also gives the heave rate and the
  model forecast of the heave; on-line AR predictors
  (:class:`~redundancy.estimation.HeavePredictor`) forecast roll and pitch;
* surge, sway and yaw are not estimated and stay at neutral (so the surge the platform makes
  stays in the tool error of every controller alike: the gap the motion reference unit closes);
* roll and pitch rates are causal backward differences of the estimates;
* in the ``still`` sea the estimate is exactly the neutral pose.

Results are cached per process per (sea, seed, period, length, warm-up, horizon).
"""

from __future__ import annotations

import dataclasses
import functools
from typing import TYPE_CHECKING

import numpy as np

from ...estimation import (
    ComplementaryFilter,
    HeaveEstimator,
    HeavePredictor,
    vertical_acceleration,
)
from ...faults.imu import faulted_imu, imu_faults
from ...motion import GRAVITY, Imu, SeaState
from ..base_motion import BaseTruth, true_base_motion
from .mru import IMU_SEED_OFFSET, still_sensing
from .sensed import SensedBase, forecast_rates, freeze, held_forecast

if TYPE_CHECKING:
    from ..scenario import Scenario

__all__ = ["NAME", "baseline_sensing"]

NAME = "imu-baseline"
"""The sensing name of this source."""


def baseline_sensing(truth: BaseTruth, scenario: Scenario, horizon: int) -> SensedBase:
    """The earlier IMU and estimator chain (module docstring)."""
    if truth.still:
        return still_sensing(truth, NAME, horizon)
    n = truth.pose.shape[0]
    return _sensed(
        truth.state.name, scenario.seed, truth.dt, n, float(scenario.warmup), int(horizon),
        imu_faults(scenario),
    )


@functools.lru_cache(maxsize=4)
def _sensed(
    sea: str, seed: int, dt: float, n: int, warmup: float, horizon: int, faults: tuple = ()
) -> SensedBase:
    truth = true_base_motion(sea, seed, dt, n, warmup)
    n_warm = int(round(warmup / dt))
    total = n_warm + n
    imu = Imu.adis16350(rate=1.0 / dt, seed=seed + IMU_SEED_OFFSET)
    data = imu.measure(truth.motion_source, np.arange(total) * dt)
    gyro, accel, report = data.gyro, data.accel, None
    if faults:  # the IMU faults, and the monitor that hands bad samples on as dropouts
        gyro, accel = np.array(gyro, dtype=float), np.array(accel, dtype=float)
        gyro[n_warm:], accel[n_warm:], report = faulted_imu(
            gyro[n_warm:], accel[n_warm:], faults, imu.spec, dt, seed
        )
    attitude = np.asarray(ComplementaryFilter(dt).run(gyro, accel), dtype=float)
    acc_vertical = vertical_acceleration(accel, attitude, gravity=GRAVITY).tolist()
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
    pose, rate = pose[n_warm:], rate[n_warm:]
    ahead, _ = held_forecast(pose, horizon)
    ahead[:, :, 2] = truth.neutral[2] + forecast[:, :, 0]
    ahead[:, :, 3:5] = forecast[:, :, 1:]
    sensed = freeze(NAME, pose, rate, ahead, forecast_rates(pose, ahead, dt))
    return sensed if report is None else dataclasses.replace(sensed, imu_report=report)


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
