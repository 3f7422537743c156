r"""The ``imu:<grade>`` sensing source: an IMU of a grade read by the motion reference unit.

* An IMU of the grade (:meth:`redundancy.motion.Imu.grade`, seeded from the scenario's seed
  plus :data:`IMU_SEED_OFFSET`, at the control rate) rides on the platform origin from motion
  time 0; its record covers the warm-up and the episode.
* :class:`~redundancy.estimation.MotionReferenceUnit`, given the same IMU (so its noise figures
  are the grade's; nothing is configured twice), streams over the warm-up and the episode.
  Its outputs at each control instant (from the samples up to and including that instant)
  form the pose the controller sees:

  ====================== ===============================================================
  pose coordinate        from the estimator
  ====================== ===============================================================
  x, y                   surge, sway (level, heading-following frame; the head sea keeps
                         the heading at 0, so that is the world frame)
  z                      neutral height + heave
  roll, pitch, yaw       roll, pitch, wave yaw
  ====================== ===============================================================

  Rates: surge, sway and heave rates are the estimator's; the roll, pitch and yaw rates are
  causal backward differences of its angles (its strapdown attitude integrates the gyro, so
  that is the bias-corrected gyro rate in Euler form).
* The predictor MPC's forecast is :meth:`MotionReferenceUnit.forecast`: heave, surge and pitch
  from the estimator's own wave models at ``t + dt .. t + H dt``; roll, sway and yaw (out of the
  arm's plane, or small) are held at their estimates.
* In the ``still`` sea the estimate is the neutral pose, exactly.

Cost: the estimator runs at about 20-40 us per sample (a 180 s warm-up plus a 20 s episode is
4-8 s) and a forecast adds about 1.3 ms per control step, so results are cached per process:
the estimator's state after the warm-up (with the IMU record) per (sea, seed, grade, period,
warm-up, length), and the sensed base per horizon on top of it. Controllers, plants and paths
of one sea, seed and grade share one run.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
from typing import TYPE_CHECKING

import numpy as np

from ...estimation import MotionReferenceUnit
from ...estimation.mru import MotionEstimates
from ...faults.imu import faulted_imu, imu_faults
from ...motion import Imu, ImuData
from ..base_motion import BaseTruth, true_base_motion
from .names import parse_sensing
from .sensed import SensedBase, forecast_rates, freeze, held_forecast

if TYPE_CHECKING:
    from ..scenario import Scenario

__all__ = ["IMU_SEED_OFFSET", "MRU_HORIZON", "estimated_pose", "mru_sensing"]

IMU_SEED_OFFSET = 7919
"""The IMU's seed is the scenario's seed plus this (the waves use the seed itself)."""

MRU_HORIZON = 3.0
"""Longest forecast the estimator keeps [s] (its default), or the MPC horizon if longer."""


def still_sensing(truth: BaseTruth, source: str, horizon: int) -> SensedBase:
    """The neutral pose, at rest, over the episode and its forecast."""
    n = truth.pose.shape[0]
    pose = np.tile(truth.neutral, (n, 1))
    ahead, ahead_rate = held_forecast(pose, horizon)
    return freeze(source, pose, np.zeros((n, 6)), ahead, ahead_rate)


def estimated_pose(
    est: MotionEstimates, neutral: np.ndarray, previous: np.ndarray, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """The pose and pose rate ``(N, 6)`` the estimator's outputs stand for (module table).

    Args:
        est: Estimator outputs over the episode.
        neutral: Neutral pose ``(6,)`` [m, rad].
        previous: Roll, pitch and yaw ``(3,)`` [rad] of the sample before the first (for the
            first backward difference).
        dt: Sample period [s].
    """
    pose = np.column_stack(
        [est.surge, est.sway, neutral[2] + est.heave, est.roll, est.pitch, est.yaw]
    )
    rate = np.empty_like(pose)
    rate[:, 0], rate[:, 1], rate[:, 2] = est.surge_rate, est.sway_rate, est.heave_rate
    angles = np.vstack([np.asarray(previous, dtype=float)[None, :], pose[:, 3:]])
    rate[:, 3:] = np.diff(angles, axis=0) / dt
    return pose, rate


def mru_sensing(truth: BaseTruth, scenario: Scenario, horizon: int) -> SensedBase:
    """The IMU of the scenario's grade through the motion reference unit (module docstring)."""
    name = parse_sensing(scenario.sensing)
    if truth.still:
        return still_sensing(truth, name.name, horizon)
    n = truth.pose.shape[0]
    return _sensed(
        truth.state.name, scenario.seed, name.grade, truth.dt, n, float(scenario.warmup), horizon,
        imu_faults(scenario),
    )


def _mru_horizon(horizon: int, dt: float) -> float:
    return max(MRU_HORIZON, horizon * dt)


@functools.lru_cache(maxsize=4)
def _warm(
    sea: str, seed: int, grade: str, dt: float, n: int, warmup: float, mru_horizon: float
) -> tuple[ImuData, MotionReferenceUnit, np.ndarray, int]:
    """The IMU record, the estimator after the warm-up, its last angles, the warm-up length."""
    truth = true_base_motion(sea, seed, dt, n, warmup)
    n_warm = int(round(truth.offset / dt))
    imu = Imu.grade(grade, seed=seed + IMU_SEED_OFFSET, rate=1.0 / dt)
    data = imu.measure(truth.motion_source, np.arange(n_warm + n) * dt)
    mru = MotionReferenceUnit(dt, grade=imu, horizon=mru_horizon)
    last = np.zeros(3)
    if n_warm:
        warm = mru.run(data.gyro[:n_warm], data.accel[:n_warm])
        last = np.array([warm.roll[-1], warm.pitch[-1], warm.yaw[-1]])
    return data, mru, last, n_warm


@functools.lru_cache(maxsize=4)
def _sensed(
    sea: str, seed: int, grade: str, dt: float, n: int, warmup: float, horizon: int,
    faults: tuple = (),
) -> SensedBase:
    truth = true_base_motion(sea, seed, dt, n, warmup)
    data, warm, last, n_warm = _warm(sea, seed, grade, dt, n, warmup, _mru_horizon(horizon, dt))
    mru = copy.deepcopy(warm)  # the cached warm state stays as it was
    gyro, accel = data.gyro[n_warm:], data.accel[n_warm:]
    report = None
    if faults:  # the IMU faults, and the monitor that hands bad samples on as dropouts
        gyro, accel, report = faulted_imu(gyro, accel, faults, warm.spec, dt, seed)
    if horizon == 0:
        est = mru.run(gyro, accel)
        ahead_mean = np.zeros((n, 0, 3))
    else:
        outputs = []
        ahead_mean = np.empty((n, horizon, 3))
        for k in range(n):
            outputs.append(mru.update(gyro[k], accel[k]))
            ahead_mean[k] = mru.forecast(horizon).mean
        est = _stack(outputs)
    pose, rate = estimated_pose(est, truth.neutral, last, dt)
    ahead, _ = held_forecast(pose, horizon)
    ahead[:, :, 2] = truth.neutral[2] + ahead_mean[:, :, 0]
    ahead[:, :, 0] = ahead_mean[:, :, 1]
    ahead[:, :, 4] = ahead_mean[:, :, 2]
    name = f"imu:{grade}"
    sensed = freeze(name, pose, rate, ahead, forecast_rates(pose, ahead, dt))
    return sensed if report is None else dataclasses.replace(sensed, imu_report=report)


def _stack(outputs: list) -> MotionEstimates:
    """Per-sample :class:`MotionEstimate` objects as one :class:`MotionEstimates`."""
    fields = MotionEstimates.__dataclass_fields__
    return MotionEstimates(
        **{f: np.array([getattr(o, f) for o in outputs]) for f in fields}
    )
