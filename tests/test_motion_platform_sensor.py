"""Tests of the platform's leg-length sensing: resolution through the FK Jacobian, latency."""

import numpy as np
import pytest

from redundancy.errors import InvalidInputError, OutsideWorkspaceError
from redundancy.motion import (
    PlatformSensor,
    PlatformSensorData,
    StewartPlatform,
    platform_motion,
)

MOTION = platform_motion("moderate", seed=1, duration=60.0)


def test_quantisation_alone_stays_within_the_resolution_through_the_jacobian():
    sensor = PlatformSensor(noise=0.0, resolution=10e-6, latency=0)
    t = np.arange(5.0, 25.0, 0.01)
    data = sensor.measure(MOTION, t)
    assert isinstance(data, PlatformSensorData) and len(data) == t.size
    true = MOTION.sample(data.sample_time).pose
    error = np.abs(data.pose - true)
    # |e_c| <= sum_i |J^-1_ci| q / 2, the bound at each pose (hand-checked at neutral below)
    bound = np.stack([sensor.error_bound(p) for p in true])
    assert np.all(error <= bound * (1 + 1e-6) + 1e-12)
    assert np.all(error.max(axis=0) > 0.3 * bound.max(axis=0))  # and it is reached
    # lengths are multiples of the quantum
    np.testing.assert_allclose(data.lengths / 10e-6, np.round(data.lengths / 10e-6), atol=1e-6)
    # at the neutral pose: heave error <= sum_i |J^-1_zi| q / 2 = 6 q / 2 / (1 / cos(psi))...
    jac = StewartPlatform.thesis().jacobian(StewartPlatform.thesis().neutral_pose)
    # every leg has dL/dz = cos(inclination) = 1 / 1.268 at neutral: pure heave moves all six
    np.testing.assert_allclose(jac[:, 2], 1.0 / 1.268, atol=2e-4)
    z_bound = sensor.error_bound(StewartPlatform.thesis().neutral_pose)[2]
    assert z_bound == pytest.approx(1.268 * 10e-6 / 2, rel=2e-3)  # J^-1 row z: 1.268 / 6 each


def test_noise_gives_the_covariance_of_the_jacobian():
    sensor = PlatformSensor(seed=3)
    t = np.arange(1.0, 41.0, 0.01)
    data = sensor.measure(MOTION, t)
    error = data.pose - MOTION.sample(data.sample_time).pose
    want = np.sqrt(np.diag(sensor.pose_covariance(MOTION.platform.neutral_pose)))
    # 4000 nearly independent readings: the sample std is within about 2 % (5 sigma: 6 %)
    np.testing.assert_allclose(error.std(axis=0), want, rtol=0.06)
    assert np.all(np.abs(error.mean(axis=0)) < 5 * want / np.sqrt(t.size))
    assert want[2] < 2e-6 and want[4] < 5e-6  # microns and microradians


def test_latency_is_what_it_says():
    sensor = PlatformSensor(noise=0.0, resolution=0.0, latency=3, rate=500.0)
    assert sensor.delay == pytest.approx(3 / 500)
    ticks = np.arange(1000, 1100) / 500.0
    data = sensor.measure(MOTION, ticks)
    np.testing.assert_allclose(data.sample_time, ticks - 3 / 500, atol=1e-12)
    np.testing.assert_allclose(data.pose, MOTION.sample(ticks - 3 / 500).pose, atol=1e-11)
    # between ticks the reading is held: at t the pose of the latest tick <= t, minus the latency
    between = ticks + 0.7 / 500
    held = sensor.measure(MOTION, between)
    np.testing.assert_array_equal(held.pose, data.pose)
    # and the delay shows in the data: the true motion matches the readings best 6 ms earlier
    lags = np.arange(0, 7) / 500.0
    misfit = [np.abs(data.pose - MOTION.sample(ticks - lag).pose).max() for lag in lags]
    assert int(np.argmin(misfit)) == 3


def test_velocity_is_causal_and_accurate():
    sensor = PlatformSensor(seed=5)
    t = np.arange(2.0, 42.0, 0.01)
    data = sensor.measure(MOTION, t)
    true = MOTION.sample(data.sample_time)
    error = data.velocity - true.velocity
    rms = np.sqrt(np.mean(true.velocity**2, axis=0))
    # the error is the encoders' noise through the differentiator (the velocity gain times the
    # pose noise) plus the quadratic fit's error over its 20 ms window, small against both
    noise = sensor.velocity_gain * np.sqrt(
        np.diag(sensor.pose_covariance(MOTION.platform.neutral_pose))
    )
    got = np.sqrt(np.mean(error**2, axis=0))
    assert np.all(got < 1.2 * noise + 4e-3 * rms), (got, noise, rms)
    assert np.all(got[[0, 2, 4]] < 0.006 * rms[[0, 2, 4]])  # in plane: 0.3-0.5 % of the rate
    # exact for a quadratic: a platform moving with constant acceleration in heave
    class Quadratic:
        def sample(self, times):
            pose = np.tile(StewartPlatform.thesis().neutral_pose, (times.size, 1))
            pose[:, 2] += 0.01 * times + 0.02 * times**2
            return type("S", (), {"pose": pose})

    exact = PlatformSensor(noise=0.0, resolution=0.0).measure(Quadratic(), np.array([1.0]))
    assert exact.velocity[0, 2] == pytest.approx(0.01 + 0.04 * exact.sample_time[0], rel=1e-8)


def test_streaming_equals_batch():
    sensor = PlatformSensor(seed=2, latency=1, window=8)
    ticks = np.arange(600) * sensor.dt
    readings = [sensor.update(pose) for pose in MOTION.sample(ticks).pose]
    batch = PlatformSensor(seed=2, latency=1, window=8).measure(MOTION, ticks)
    np.testing.assert_allclose([r.pose for r in readings], batch.pose, atol=1e-12)
    np.testing.assert_allclose([r.velocity for r in readings], batch.velocity, atol=1e-9)
    np.testing.assert_array_equal([r.lengths for r in readings], batch.lengths)
    assert [r.tick for r in readings[:3]] == [0, 0, 1]
    # a later window alone gives the same readings (the noise stream is drawn from tick 0)
    late = PlatformSensor(seed=2, latency=1, window=8).measure(MOTION, ticks[400:])
    np.testing.assert_allclose(late.pose, batch.pose[400:], atol=1e-12)
    sensor.reset()
    np.testing.assert_array_equal(sensor.update(MOTION.sample(0.0).pose[0]).pose, readings[0].pose)


def test_bad_arguments():
    for kwargs in (
        dict(rate=0.0),
        dict(latency=-1),
        dict(latency=1.5),
        dict(window=2),
        dict(resolution=-1e-6),
        dict(noise=np.nan),
        dict(seed=-1),
        dict(platform="thesis"),
    ):
        with pytest.raises(InvalidInputError):
            PlatformSensor(**kwargs)
    sensor = PlatformSensor()
    with pytest.raises(InvalidInputError, match="t"):
        sensor.measure(MOTION, [-0.1, 1.0])
    with pytest.raises(InvalidInputError, match="t"):
        sensor.measure(MOTION, [[0.0, 1.0]])
    with pytest.raises(InvalidInputError, match="motion"):
        sensor.measure(object(), [1.0])
    with pytest.raises(InvalidInputError, match="pose"):
        sensor.update(np.zeros(5))
    with pytest.raises(OutsideWorkspaceError):
        sensor.update(np.array([0.0, 0.0, 2.0, 0.0, 0.0, 0.0]))
    assert len(sensor.measure(MOTION, [])) == 0
