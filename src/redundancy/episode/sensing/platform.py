r"""The ``platform`` sensing source: the motion platform's own leg encoders.

* The pose and its rate are the readings of :class:`redundancy.motion.PlatformSensor` (its
  defaults: 1 kHz controller, 2-tick latency, 2 um encoder resolution and noise, the
  Savitzky-Golay velocity over 20 ticks) at the control instants, seeded from the scenario's
  seed plus :data:`PLATFORM_SEED_OFFSET`: the leg lengths, noisy and quantised, through the
  Stewart platform's forward kinematics. The reading at ``t`` is the pose of 2 ms earlier
  (the sensor stamps the tick it sampled); the controller is told the reading and its rate
  brought forward over that age (:func:`sensed_now`). Without that, the delay alone (0.37 mm
  of heave RMS in the moderate sea) cost the predictor MPC 3.65 % residual heave on the held
  point on the kinematic plant, against 0.65 % with no delay, and qp-dls 1.95 % against
  1.33 %; brought forward, the pose errs by about 3 um RMS there and both figures are those
  of no delay to within 0.02 % (seed 0).
* The predictor MPC's forecast: an on-line autoregressive predictor
  (:class:`~redundancy.estimation.HeavePredictor`, its defaults: order 64 on a 10 Hz grid,
  recursive least squares with forgetting) per in-plane coordinate (heave above the neutral
  height, surge, pitch), fed the readings from :data:`PREDICTOR_WARMUP` seconds before the
  episode on; roll, sway and yaw are held at their readings. It knows nothing of the sea: it
  fits the past the sensor saw. (Its forecast error on the moderate sea is about 8 / 17 / 19 /
  39 % of the heave RMS at 0.1 / 0.25 / 0.5 / 1 s, against a linear prediction bound of 0.4 /
  6 / 12 / 29 % from the same noise-free past, see
  :func:`~redundancy.estimation.bounds.prediction_bound`.)
* In the ``still`` sea the reading is the neutral pose, exactly (the encoders are not
  simulated at rest).

The warm-up readings feed only the predictor, which uses the poses, not the velocities, so they
come from the same sensor with the shortest velocity window (the poses of a tick do not depend
on the window). Results are cached per process per (sea, seed, period, warm-up, length,
horizon).
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING

import numpy as np

from ...estimation import HeavePredictor
from ...estimation.join import join_profiles
from ...motion import PlatformSensor
from ..base_motion import BaseTruth, true_base_motion
from .mru import still_sensing
from .sensed import SensedBase, forecast_rates, freeze, held_forecast

if TYPE_CHECKING:
    from ..scenario import Scenario

__all__ = [
    "FORECAST_AXES",
    "NAME",
    "PLATFORM_SEED_OFFSET",
    "PREDICTOR_WARMUP",
    "platform_readings",
    "platform_sensing",
    "sensed_now",
]

NAME = "platform"
"""The sensing name of this source."""

PLATFORM_SEED_OFFSET = 104729
"""The encoders' noise seed is the scenario's seed plus this."""

PREDICTOR_WARMUP = 60.0
"""Readings the forecast's predictors see before the episode starts [s] (at most the warm-up)."""

FORECAST_AXES: tuple[int, ...] = (0, 2, 4)
"""Pose coordinates the predictor MPC's forecast predicts: surge, heave, pitch."""
JOIN_TIME = 0.1
"""Time [s] over which the predictor's path is joined to the reading brought forward over the
sensor's delay (:mod:`redundancy.estimation.join`): on the moderate sea, heave forecast error
at 0.01 / 0.05 / 0.1 s 1.4 / 5.8 / 11.7 % of its RMS unjoined, 0.2 / 2.9 / 8.5 % joined."""


def platform_readings(
    sea: str, seed: int, dt: float, n: int, warmup: float
) -> tuple[np.ndarray, np.ndarray]:
    """The platform sensor's pose and rate ``(N, 6)`` at an episode's control instants.

    Args:
        sea: Sea-state name (a moving sea).
        seed: The scenario's seed.
        dt: Control period [s].
        n: Control steps.
        warmup: Warm-up [s] (episode time 0 is motion time ``warmup``).
    """
    return _readings(sea, int(seed), float(dt), int(n), float(warmup))[:2]


def platform_sensing(truth: BaseTruth, scenario: Scenario, horizon: int) -> SensedBase:
    """The leg encoders through forward kinematics (module docstring)."""
    if truth.still:
        return still_sensing(truth, scenario.sensing, horizon)
    return _sensed(
        truth.state.name,
        scenario.seed,
        truth.dt,
        truth.pose.shape[0],
        float(scenario.warmup),
        int(horizon),
    )


@functools.lru_cache(maxsize=4)
def _readings(
    sea: str, seed: int, dt: float, n: int, warmup: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Poses, rates and ages ``(N,)`` [s] of the readings at the control instants."""
    truth = true_base_motion(sea, seed, dt, n, warmup)
    sensor = PlatformSensor(truth.motion_source.platform, seed=seed + PLATFORM_SEED_OFFSET)
    data = sensor.measure(truth.motion_source, truth.offset + np.arange(n) * dt)
    age = data.time - data.sample_time
    for array in (data.pose, data.velocity, age):
        array.flags.writeable = False
    return data.pose, data.velocity, age


def sensed_now(
    pose: np.ndarray, rate: np.ndarray, age: np.ndarray, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """Readings brought forward over their age: the pose and rate ``(N, 6)`` now.

    With ``a_k`` the rate's backward difference between the ticks two successive readings
    describe (``(rate_k - rate_{k-1}) / (dt - age_k + age_{k-1})``; causal; zero at the first
    instant and where two readings hold the same tick), the pose is
    ``pose + rate age + a age^2 / 2`` and the rate ``rate + a age``: exact for motion
    quadratic in time. Over the default sensor's 2 ms the pose's error is of the order of the
    jerk times ``age^3`` plus the rate's noise times ``age`` (microns).

    Args:
        pose: ``(N, 6)`` readings [m, rad].
        rate: ``(N, 6)`` their rates [m/s, rad/s].
        age: ``(N,)`` time since the tick each reading describes [s].
        dt: Control period between the readings [s].
    """
    pose = np.asarray(pose, dtype=float)
    rate = np.asarray(rate, dtype=float)
    age = np.asarray(age, dtype=float)
    accel = np.zeros_like(rate)
    spacing = dt - np.diff(age)  # time between the ticks of successive readings
    apart = spacing > 1e-12 * dt
    accel[1:][apart] = np.diff(rate, axis=0)[apart] / spacing[apart, None]
    age = age[:, None]
    return pose + rate * age + 0.5 * accel * age**2, rate + accel * age


@functools.lru_cache(maxsize=4)
def _sensed(sea: str, seed: int, dt: float, n: int, warmup: float, horizon: int) -> SensedBase:
    truth = true_base_motion(sea, seed, dt, n, warmup)
    reading, reading_rate, age = _readings(sea, seed, dt, n, warmup)
    pose, rate = sensed_now(reading, reading_rate, age, dt)
    ahead, _ = held_forecast(pose, horizon)
    if horizon:
        motion = truth.motion_source
        # the poses of each tick are the full sensor's (same noise stream), whatever the window
        early = PlatformSensor(motion.platform, window=3, seed=seed + PLATFORM_SEED_OFFSET)
        n_warm = int(round(min(PREDICTOR_WARMUP, truth.offset) / dt))
        start = truth.offset - n_warm * dt
        past = early.measure(motion, start + np.arange(n_warm) * dt).pose
        neutral = truth.neutral
        position, velocity = join_profiles(horizon, dt, JOIN_TIME)
        for axis in FORECAST_AXES:
            predictor = HeavePredictor(dt, horizon)
            for value in (past[:, axis] - neutral[axis]).tolist():
                predictor.update(value)
            path = neutral[axis] + predictor.run(reading[:, axis] - neutral[axis])
            # the predictor's path starts from its last grid sample, up to one grid step old:
            # join it to the reading brought forward over its age, with its rate
            own_now = 2.0 * path[:, 0] - path[:, 1]
            own_rate = (path[:, 1] - path[:, 0]) / dt
            offset = pose[:, axis] - own_now
            path += position * offset[:, None] + velocity * (rate[:, axis] - own_rate)[:, None]
            ahead[:, :, axis] = path
    return freeze(NAME, pose, rate, ahead, forecast_rates(pose, ahead, dt))
